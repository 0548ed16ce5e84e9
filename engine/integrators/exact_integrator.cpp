// GCC notes that 32-byte vectors travel differently with and without AVX; here no function takes
// or returns one across that boundary (every vector function is always inlined).
#pragma GCC diagnostic ignored "-Wpsabi"

#include <array>
#include <cstdint>
#include <cstring>

#include "engine/integrators/integrator_kinds.h"
#include "engine/integrators/piece_rules.h"
#include "engine/integrators/psi_thin.h"

namespace vf::detail {
namespace {

// Four doubles and a per-lane mask (all ones or zeros), as GCC and clang vector extensions.
using Lanes = double __attribute__((vector_size(32)));
using LaneMask = int64_t __attribute__((vector_size(32)));
constexpr std::size_t kLanes = 4;

inline __attribute__((always_inline)) Lanes selectLanes(LaneMask mask, Lanes x, Lanes y) {
  return (Lanes)(((LaneMask)x & mask) | ((LaneMask)y & ~mask));
}

inline __attribute__((always_inline)) Lanes splat(double v) {
  return Lanes{v, v, v, v};
}

// thinTerms lane by lane over n pieces (n a multiple of kLanes): both series are evaluated and
// the one psiTerms would take is kept, so every lane has psiTerms' bits.
inline __attribute__((always_inline)) void thinTermsLanes(const double* total, const double* c,
                                                          double* alpha, double* oneMinusPsi,
                                                          double* psiMinusZeta, std::size_t n) {
  for (std::size_t i = 0; i < n; i += kLanes) {
    Lanes t, cc;
    std::memcpy(&t, total + i, sizeof t);
    std::memcpy(&cc, c + i, sizeof cc);
    const LaneMask isShort = t < splat(kShortSeriesDepth);
    const Lanes a = selectLanes(isShort, alphaShort(t), alphaSeries(t));
    const Lanes w = selectLanes(isShort, oneMinusPsiShort(t, cc), oneMinusPsiSeries(t, cc));
    const Lanes d = a - w;
    const Lanes clamped = selectLanes(splat(0.0) < d, d, splat(0.0));  // std::max(0.0, d)
    std::memcpy(alpha + i, &a, sizeof a);
    std::memcpy(oneMinusPsi + i, &w, sizeof w);
    std::memcpy(psiMinusZeta + i, &clamped, sizeof clamped);
  }
}

// The same instructions compiled for AVX2 (four lanes per instruction) and for the baseline (two
// SSE2 halves); no FMA in either, so both round every operation as psiTerms does.
__attribute__((target("avx2"))) void thinTermsAvx2(const double* total, const double* c,
                                                   double* alpha, double* oneMinusPsi,
                                                   double* psiMinusZeta, std::size_t n) {
  thinTermsLanes(total, c, alpha, oneMinusPsi, psiMinusZeta, n);
}

void thinTermsBaseline(const double* total, const double* c, double* alpha, double* oneMinusPsi,
                       double* psiMinusZeta, std::size_t n) {
  thinTermsLanes(total, c, alpha, oneMinusPsi, psiMinusZeta, n);
}

// The reference integrator: every piece integrated in closed form (psi.cpp), ~1e-12 relative.
class ExactIntegrator final : public Integrator {
 public:
  explicit ExactIntegrator(const TransferFunction& tf)
      : pieces_(tf), avx2_(__builtin_cpu_supports("avx2")) {}
  glm::dvec4 integrate(double scalarFront, double scalarBack, double lengthWorld) const override {
    return integrateSplit(pieces_, scalarFront, scalarBack, lengthWorld, ExactPieceRule{});
  }

  // As integrateSplitBatch, but the thin one-piece segments (most of them) are queued and their
  // Psi terms computed kLanes at a time; the rest go through integrateSplit one by one.
  void integrateBatch(std::span<const SegmentRequest> requests, glm::vec4* results) const override {
    constexpr std::size_t kChunk = 64;
    std::array<double, kChunk> total{}, c{}, alpha{}, oneMinusPsi{}, psiMinusZeta{};
    std::array<glm::dvec3, kChunk> frontColor, backColor;
    std::array<std::size_t, kChunk> index{};
    TfPoint back;
    bool haveBack = false;
    for (std::size_t begin = 0; begin < requests.size(); begin += kChunk) {
      const std::size_t end = std::min(requests.size(), begin + kChunk);
      std::size_t queued = 0;
      for (std::size_t i = begin; i < end; ++i) {
        const SegmentRequest& r = requests[i];
        const TfPoint front =
            haveBack && r.scalarFront == back.scalar ? back : pieces_.point(r.scalarFront);
        back = pieces_.point(r.scalarBack);
        haveBack = true;
        if (r.lengthWorld > 0.0 && onePiece(front, back)) {
          // psiTerms' arguments; within the thin regime its clamping changes nothing.
          const double a = front.sample.tau * r.lengthWorld;
          const double b = back.sample.tau * r.lengthWorld;
          const double t = 0.5 * (a + b);
          if (a >= 0.0 && b >= 0.0 && t > 0.0 && t < kSeriesDepth) {
            total[queued] = t;
            c[queued] = 0.5 * (b - a);
            frontColor[queued] = front.sample.color;
            backColor[queued] = back.sample.color;
            index[queued++] = i;
            continue;
          }
        }
        results[i] =
            glm::vec4(integrateSplit(pieces_, front, back, r.lengthWorld, ExactPieceRule{}));
      }
      if (queued == 0) continue;
      const std::size_t padded = (queued + kLanes - 1) / kLanes * kLanes;
      for (std::size_t k = queued; k < padded; ++k) {
        total[k] = kShortSeriesDepth;
        c[k] = 0.0;
      }
      (avx2_ ? thinTermsAvx2 : thinTermsBaseline)(total.data(), c.data(), alpha.data(),
                                                  oneMinusPsi.data(), psiMinusZeta.data(), padded);
      for (std::size_t k = 0; k < queued; ++k) {
        // ExactPieceRule's combination, operation for operation.
        results[index[k]] = glm::vec4(
            glm::dvec4(frontColor[k] * oneMinusPsi[k] + backColor[k] * psiMinusZeta[k], alpha[k]));
      }
    }
  }

 private:
  // Whether integrateSplit would integrate the segment as one piece (no breakpoint inside).
  static bool onePiece(const TfPoint& front, const TfPoint& back) {
    if (front.scalar < back.scalar) return front.atOrBelow == back.below;
    if (back.scalar < front.scalar) return front.below == back.atOrBelow;
    return true;
  }

  TfPieces pieces_;
  bool avx2_;
};

// Constant color and extinction per piece, evaluated at the piece's midpoint. Error per piece
// (derived in piece_rules.h and tested): alpha exact, |I - I_exact| <= |C_f - C_b| alpha / 2.
class MidpointIntegrator final : public Integrator {
 public:
  explicit MidpointIntegrator(const TransferFunction& tf) : pieces_(tf) {}
  glm::dvec4 integrate(double scalarFront, double scalarBack, double lengthWorld) const override {
    return integrateSplit(pieces_, scalarFront, scalarBack, lengthWorld, MidpointPieceRule{});
  }
  void integrateBatch(std::span<const SegmentRequest> requests, glm::vec4* results) const override {
    integrateSplitBatch(pieces_, requests, results, MidpointPieceRule{});
  }

 private:
  TfPieces pieces_;
};

}  // namespace

std::unique_ptr<Integrator> makeExactIntegrator(const TransferFunction& tf) {
  return std::make_unique<ExactIntegrator>(tf);
}

std::unique_ptr<Integrator> makeMidpointIntegrator(const TransferFunction& tf) {
  return std::make_unique<MidpointIntegrator>(tf);
}

}  // namespace vf::detail
