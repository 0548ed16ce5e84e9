// Full pre-integration: the RGBA of a segment is tabulated over (front scalar, back scalar,
// length), each entry integrated exactly (breakpoints included), and looked up trilinearly.
// The scalar axes span the transfer function's breakpoints [s0, s1]; outside them the transfer
// function is constant, so the parts of a segment beyond s0 or s1 are cut off and integrated in
// closed form. The length axis spans [0, Lmax] with Lmax = kMaxOpticalDepth / max(tau); longer
// segments are cut into equal parts that fit. Errors: O(h_s) where a breakpoint falls inside a
// table cell (the integral has a kink there), O(h^2) elsewhere, h_s = (s1 - s0) / (N - 1); along
// the length axis at most (kMaxOpticalDepth / (N - 1))^2 / 8 in alpha. The test transfer
// function in tests/unit/integrator_test.cpp measures 0.74 h_s at N = 32 and 0.15 h_s at N = 128
// (worst channel); the build costs N^3 exact integrations and 16 N^3 bytes (34 MB at N = 128).
#include <algorithm>
#include <cmath>
#include <vector>

#include <oneapi/tbb/parallel_for.h>

#include "engine/integrators/integrator_kinds.h"
#include "engine/integrators/piece_rules.h"

namespace vf::detail {
namespace {

constexpr double kMaxOpticalDepth = 4.0;
// Parts of a segment longer than the table: beyond this many, each part is longer than the table
// and is looked up at its longest entry, an optical depth of 4 at the largest extinction, so the
// segment is opaque (transmittance below e^-26) for every extinction above 1e-4 of the largest.
constexpr int kMaxParts = 1 << 16;

class PreintegratedIntegrator final : public Integrator {
 public:
  PreintegratedIntegrator(const TransferFunction& tf, int size)
      : pieces_(tf), size_(size), s0_(pieces_.scalar(0)), s1_(pieces_.scalar(pieces_.count() - 1)) {
    if (!(pieces_.maxTau() > 0.0) || !(s1_ > s0_)) return;  // transparent or constant: no table
    maxLength_ = kMaxOpticalDepth / pieces_.maxTau();
    scalarStep_ = (s1_ - s0_) / (size - 1);
    lengthStep_ = maxLength_ / (size - 1);
    const std::size_t n = static_cast<std::size_t>(size);
    table_.resize(n * n * n);
    oneapi::tbb::parallel_for(0, size, [&](int i) {
      const double sf = i == size - 1 ? s1_ : s0_ + i * scalarStep_;
      for (int j = 0; j < size; ++j) {
        const double sb = j == size - 1 ? s1_ : s0_ + j * scalarStep_;
        glm::vec4* out = &table_[(static_cast<std::size_t>(i) * n + j) * n];
        for (int k = 0; k < size; ++k) {
          out[k] = glm::vec4(integrateSplit(pieces_, sf, sb, k * lengthStep_, ExactPieceRule{}));
        }
      }
    });
  }

  glm::dvec4 integrate(double sf, double sb, double lengthWorld) const override {
    if (!(lengthWorld > 0.0)) return glm::dvec4(0.0);
    if (table_.empty()) return integrateSplit(pieces_, sf, sb, lengthWorld, ExactPieceRule{});
    // Cut at s0 and s1 where the segment crosses them (at most two cuts, in ray order).
    double cuts[2];
    int cutCount = 0;
    const double lo = std::min(sf, sb);
    const double hi = std::max(sf, sb);
    if (sf <= sb) {
      if (lo < s0_ && s0_ < hi) cuts[cutCount++] = s0_;
      if (lo < s1_ && s1_ < hi) cuts[cutCount++] = s1_;
    } else {
      if (lo < s1_ && s1_ < hi) cuts[cutCount++] = s1_;
      if (lo < s0_ && s0_ < hi) cuts[cutCount++] = s0_;
    }
    if (cutCount == 0) return part(sf, sb, lengthWorld);
    glm::dvec4 acc(0.0);
    double previousS = sf;
    double previousX = 0.0;
    for (int c = 0; c < cutCount; ++c) {
      const double x = (cuts[c] - sf) / (sb - sf);
      compositeUnder(acc, part(previousS, cuts[c], (x - previousX) * lengthWorld));
      previousS = cuts[c];
      previousX = x;
    }
    compositeUnder(acc, part(previousS, sb, (1.0 - previousX) * lengthWorld));
    return acc;
  }
  void integrateBatch(std::span<const SegmentRequest> requests, glm::vec4* results) const override {
    integrateEach(*this, requests, results);
  }
  // A lookup blends the entries of the two scalar nodes around each end (and of the two lengths
  // around its length, which keeps the bound linear in the length), so the range is widened to
  // those nodes, and one more step each way against rounding of the node positions.
  double contributionBound(double lo, double hi) const override {
    if (table_.empty() || !(std::isfinite(lo) && std::isfinite(hi) && lo <= hi)) {
      return pieces_.contributionBound(lo, hi);
    }
    const double nodeLo = s0_ + (std::floor((lo - s0_) / scalarStep_) - 1.0) * scalarStep_;
    const double nodeHi = s0_ + (std::floor((hi - s0_) / scalarStep_) + 2.0) * scalarStep_;
    return pieces_.contributionBound(nodeLo, nodeHi);
  }
  std::size_t bytes() const override { return pieces_.bytes() + table_.size() * sizeof(glm::vec4); }

 private:
  // A part that lies wholly on one side of s0, wholly on one side of s1.
  glm::dvec4 part(double sf, double sb, double length) const {
    const double mid = 0.5 * (sf + sb);
    if (mid < s0_) return constantPiece(pieces_.at(0), length);
    if (mid > s1_) return constantPiece(pieces_.at(pieces_.count() - 1), length);
    // A NaN length (infinite scalars at both ends make the cut positions NaN) is no length.
    if (!(length > 0.0)) return glm::dvec4(0.0);
    if (length <= maxLength_) return lookup(sf, sb, length);
    // Capped (kMaxParts): the cast stays defined and the loop bounded for any length.
    const int parts =
        static_cast<int>(std::min(std::ceil(length / maxLength_), static_cast<double>(kMaxParts)));
    const double partLength = length / parts;
    glm::dvec4 acc(0.0);
    for (int p = 0; p < parts; ++p) {
      const double a = sf + (sb - sf) * p / parts;
      const double b = sf + (sb - sf) * (p + 1) / parts;
      compositeUnder(acc, lookup(a, b, partLength));
    }
    return acc;
  }

  glm::dvec4 lookup(double sf, double sb, double length) const {
    const double maxIndex = size_ - 1;
    // NaN (a NaN scalar) becomes 0: std::clamp would keep it and the index cast would be undefined.
    auto toIndex = [maxIndex](double v) { return v > 0.0 ? std::min(v, maxIndex) : 0.0; };
    const double x = toIndex((sf - s0_) / scalarStep_);
    const double y = toIndex((sb - s0_) / scalarStep_);
    const double z = toIndex(length / lengthStep_);
    const int i = std::min(static_cast<int>(x), size_ - 2);
    const int j = std::min(static_cast<int>(y), size_ - 2);
    const int k = std::min(static_cast<int>(z), size_ - 2);
    const float fx = static_cast<float>(x - i);
    const float fy = static_cast<float>(y - j);
    const float fz = static_cast<float>(z - k);
    const std::size_t n = static_cast<std::size_t>(size_);
    const glm::vec4* c00 = &table_[(i * n + j) * n + k];
    const glm::vec4* c01 = c00 + n;      // j + 1
    const glm::vec4* c10 = c00 + n * n;  // i + 1
    const glm::vec4* c11 = c10 + n;
    auto alongZ = [fz](const glm::vec4* c) { return c[0] + fz * (c[1] - c[0]); };
    const glm::vec4 y0 = alongZ(c00) + fy * (alongZ(c01) - alongZ(c00));
    const glm::vec4 y1 = alongZ(c10) + fy * (alongZ(c11) - alongZ(c10));
    return glm::dvec4(y0 + fx * (y1 - y0));
  }

  TfPieces pieces_;
  int size_;
  double s0_, s1_;
  double maxLength_ = 0.0;
  double scalarStep_ = 1.0;
  double lengthStep_ = 1.0;
  std::vector<glm::vec4> table_;  // [front][back][length], length fastest
};

}  // namespace

std::unique_ptr<Integrator> makePreintegratedIntegrator(const TransferFunction& tf, int tableSize) {
  return std::make_unique<PreintegratedIntegrator>(tf, tableSize);
}

}  // namespace vf::detail
