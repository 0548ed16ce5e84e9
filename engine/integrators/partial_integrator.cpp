// Partial pre-integration (Moreland and Angel 2004): Psi depends only on the optical depths
// a = D tau_f and b = D tau_b of a piece, so it is tabulated once, independent of the transfer
// function, over the bounded parameters gamma = a / (1 + a) in [0, 1] and looked up bilinearly.
// zeta and alpha stay exact; only the split of the emitted light between C_f and C_b comes from the
// table, so |I - I_exact| <= |C_b - C_f| |Psi_table - Psi| per piece. Measured for an N x N table
// (tests/unit/integrator_test.cpp): |dPsi| <= 1.5 / (N - 1)^2 while both optical depths are
// <= 10, and <= 0.35 / sqrt(N - 1) for any depth (near gamma = 1 Psi behaves like sqrt(1 - gamma),
// which bilinear interpolation follows only to O(sqrt h)).
#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/integrators/integrator_kinds.h"
#include "engine/integrators/piece_rules.h"

namespace vf::detail {
namespace {

class PsiTable {
 public:
  explicit PsiTable(int size) : size_(size), values_(static_cast<std::size_t>(size) * size) {
    const double scale = 1.0 / (size - 1);
    for (int i = 0; i < size; ++i) {
      for (int j = 0; j < size; ++j) {
        values_[static_cast<std::size_t>(i) * size + j] = psiAt(i * scale, j * scale);
      }
    }
  }

  // Psi for optical depths a, b >= 0.
  double lookup(double a, double b) const {
    const double gf = a / (1.0 + a);
    const double gb = b / (1.0 + b);
    const double maxIndex = size_ - 1;
    const double x = std::isfinite(gf) ? gf * maxIndex : maxIndex;
    const double y = std::isfinite(gb) ? gb * maxIndex : maxIndex;
    const int i = std::min(static_cast<int>(x), size_ - 2);
    const int j = std::min(static_cast<int>(y), size_ - 2);
    const double fx = x - i;
    const double fy = y - j;
    const double* row0 = &values_[static_cast<std::size_t>(i) * size_ + j];
    const double* row1 = row0 + size_;
    return (1.0 - fx) * ((1.0 - fy) * row0[0] + fy * row0[1]) +
           fx * ((1.0 - fy) * row1[0] + fy * row1[1]);
  }

  std::size_t bytes() const { return values_.size() * sizeof(double); }

 private:
  // gamma = 1 is infinite depth, where Psi vanishes (the integrand dies at once).
  static double psiAt(double gf, double gb) {
    if (gf >= 1.0 || gb >= 1.0) return 0.0;
    const PsiTerms p = psiTerms(gf / (1.0 - gf), gb / (1.0 - gb));
    return 1.0 - p.oneMinusPsi;
  }

  int size_;
  std::vector<double> values_;
};

struct PartialPieceRule {
  const PsiTable* table;
  glm::dvec4 operator()(const TfSample& f, const TfSample& b, double length) const {
    const double a = f.tau * length;
    const double bb = b.tau * length;
    const double total = 0.5 * (a + bb);
    if (!(total > 0.0)) return glm::dvec4(0.0);
    const double alpha = -std::expm1(-total);
    const double zeta = 1.0 - alpha;
    const double psi = std::clamp(table->lookup(a, bb), zeta, 1.0);
    return {f.color * (1.0 - psi) + b.color * (psi - zeta), alpha};
  }
};

class PartialIntegrator final : public Integrator {
 public:
  PartialIntegrator(const TransferFunction& tf, int tableSize) : pieces_(tf), table_(tableSize) {}
  glm::dvec4 integrate(double scalarFront, double scalarBack, double lengthWorld) const override {
    return integrateSplit(pieces_, scalarFront, scalarBack, lengthWorld, PartialPieceRule{&table_});
  }
  void integrateBatch(std::span<const SegmentRequest> requests, glm::vec4* results) const override {
    integrateSplitBatch(pieces_, requests, results, PartialPieceRule{&table_});
  }
  double contributionBound(double lo, double hi) const override {
    return pieces_.contributionBound(lo, hi);
  }
  std::size_t bytes() const override { return pieces_.bytes() + table_.bytes(); }

 private:
  TfPieces pieces_;
  PsiTable table_;
};

}  // namespace

std::unique_ptr<Integrator> makePartialIntegrator(const TransferFunction& tf, int tableSize) {
  return std::make_unique<PartialIntegrator>(tf, tableSize);
}

}  // namespace vf::detail
