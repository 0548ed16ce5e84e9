// GCC notes that 32-byte vectors travel differently with and without AVX; here no function takes
// or returns one across that boundary (every vector function is always inlined, or takes its
// vector by reference: Avx2Masks).
#pragma GCC diagnostic ignored "-Wpsabi"

#include <immintrin.h>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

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

// Whether any or every lane of a mask is set: lane by lane in the baseline kernel, one movemask
// in the AVX2 kernel (the lane-by-lane form becomes four extractions there). The AVX2 ones are
// inlined once the kernel's always-inline templates are inlined into integrateAvx2.
struct LaneByLaneMasks {
  static __attribute__((always_inline)) bool any(LaneMask m) {
    return (m[0] | m[1] | m[2] | m[3]) != 0;
  }
  static __attribute__((always_inline)) bool all(LaneMask m) {
    return (m[0] & m[1] & m[2] & m[3]) != 0;
  }
};

struct Avx2Masks {
  static __attribute__((target("avx2"))) bool any(const LaneMask& m) {
    return _mm256_movemask_pd(reinterpret_cast<__m256d>(m)) != 0;
  }
  static __attribute__((target("avx2"))) bool all(const LaneMask& m) {
    return _mm256_movemask_pd(reinterpret_cast<__m256d>(m)) == 0xf;
  }
};

// Whether a lane's value is finite (x - x is 0 only then), as a lane mask.
inline __attribute__((always_inline)) LaneMask finiteLanes(Lanes x) {
  return (x - x) == splat(0.0);
}

inline __attribute__((always_inline)) Lanes gatherLanes(const std::vector<double>& v,
                                                        const LaneMask& index) {
  return Lanes{v[index[0]], v[index[1]], v[index[2]], v[index[3]]};
}

// The sample table's coefficients of the piece each of four lanes is in (TfPieces::sampleTable).
// Consecutive segments of a ray mostly lie in one piece, so when every lane has the same piece the
// coefficients are one load and a broadcast each instead of a four-load gather.
struct PieceLanes {
  Lanes base, inverseWidth;
  Lanes low[4], delta[4];  // red, green, blue, extinction
};

inline __attribute__((always_inline)) PieceLanes broadcastPiece(const TfPieces::SampleTable& table,
                                                                std::size_t k) {
  PieceLanes p;
  p.base = splat(table.base[k]);
  p.inverseWidth = splat(table.inverseWidth[k]);
  for (int c = 0; c < 4; ++c) {
    p.low[c] = splat(table.low[c][k]);
    p.delta[c] = splat(table.delta[c][k]);
  }
  return p;
}

template <class Masks>
inline __attribute__((always_inline)) PieceLanes pieceLanes(const TfPieces::SampleTable& table,
                                                            const LaneMask& upper) {
  if (Masks::all(upper == LaneMask{upper[0], upper[0], upper[0], upper[0]})) {
    return broadcastPiece(table, static_cast<std::size_t>(upper[0]));
  }
  PieceLanes p;
  p.base = gatherLanes(table.base, upper);
  p.inverseWidth = gatherLanes(table.inverseWidth, upper);
  for (int c = 0; c < 4; ++c) {
    p.low[c] = gatherLanes(table.low[c], upper);
    p.delta[c] = gatherLanes(table.delta[c], upper);
  }
  return p;
}

// The fused multiply-add of four lanes (psi_thin.h `madd`), lane by lane: in the AVX2 + FMA
// kernel one FMA instruction for all four, elsewhere std::fma (the same bits, slowly).
struct LanesFma {
  __attribute__((always_inline)) Lanes operator()(Lanes x, Lanes y, Lanes z) const {
    Lanes r{};
    for (std::size_t lane = 0; lane < kLanes; ++lane) r[lane] = std::fma(x[lane], y[lane], z[lane]);
    return r;
  }
};

// TfPieces::sample at four finite scalars from their pieces' coefficients: the position within
// the piece once, then any channel (0-2 color, 3 extinction) from it.
struct SampleLanes {
  __attribute__((always_inline)) SampleLanes(const PieceLanes& pieces, Lanes s)
      : pieces_(pieces), t_((s - pieces.base) * pieces.inverseWidth) {}
  __attribute__((always_inline)) Lanes channel(int c) const {
    return pieces_.low[c] + t_ * pieces_.delta[c];
  }
  const PieceLanes& pieces_;
  Lanes t_;
};

// ExactPieceRule's colors from a thin piece's alpha and 1 - Psi: Psi - zeta = max(0, alpha -
// (1 - Psi)) weighs the back color, 1 - Psi the front one.
inline __attribute__((always_inline)) void thinColors(const SampleLanes& front,
                                                      const SampleLanes& back, Lanes alpha,
                                                      Lanes oneMinusPsi, Lanes (&rgb)[3]) {
  const Lanes d = alpha - oneMinusPsi;
  const Lanes psiMinusZeta = selectLanes(splat(0.0) < d, d, splat(0.0));  // std::max(0, d)
  for (int channel = 0; channel < 3; ++channel) {
    rgb[channel] = front.channel(channel) * oneMinusPsi + back.channel(channel) * psiMinusZeta;
  }
}

// Four lanes' results, rounded to float (as glm::vec4's conversion rounds each), written as four
// RGBA values: a 4 x 4 transposition in registers instead of sixteen scalar stores.
using FloatLanes = float __attribute__((vector_size(16)));
static_assert(sizeof(glm::vec4) == sizeof(FloatLanes));

inline __attribute__((always_inline)) void storeTransposed(Lanes r, Lanes g, Lanes b, Lanes a,
                                                           glm::vec4* out) {
  const FloatLanes rf = __builtin_convertvector(r, FloatLanes);
  const FloatLanes gf = __builtin_convertvector(g, FloatLanes);
  const FloatLanes bf = __builtin_convertvector(b, FloatLanes);
  const FloatLanes af = __builtin_convertvector(a, FloatLanes);
  const FloatLanes rg01 = __builtin_shufflevector(rf, gf, 0, 4, 1, 5);
  const FloatLanes ba01 = __builtin_shufflevector(bf, af, 0, 4, 1, 5);
  const FloatLanes rg23 = __builtin_shufflevector(rf, gf, 2, 6, 3, 7);
  const FloatLanes ba23 = __builtin_shufflevector(bf, af, 2, 6, 3, 7);
  const FloatLanes lanes[4] = {__builtin_shufflevector(rg01, ba01, 0, 1, 4, 5),
                               __builtin_shufflevector(rg01, ba01, 2, 3, 6, 7),
                               __builtin_shufflevector(rg23, ba23, 0, 1, 4, 5),
                               __builtin_shufflevector(rg23, ba23, 2, 3, 6, 7)};
  std::memcpy(static_cast<void*>(out), lanes, sizeof lanes);
}

// The batch kernel: four segments at a time, each end's breakpoint counts and sample computed in
// lanes (TfPieces::sampleTable), then, for the segments integrateSplit would take as one thin
// piece, psiTerms' thin series and ExactPieceRule's combination, operation for operation, so
// every lane has the bits integrate() gives. Other segments (breakpoints inside, thick pieces,
// zero or negative lengths, non-finite scalars) and the last n % 4 go through integrateSplit.
template <class Masks, class Madd>
inline __attribute__((always_inline)) void integrateLanes(const TfPieces& tf,
                                                          std::span<const SegmentRequest> requests,
                                                          glm::vec4* results, Madd madd) {
  const TfPieces::SampleTable& table = tf.sampleTable();
  const int breakpoints = tf.count();
  const std::size_t n = requests.size();
  const std::size_t whole = n / kLanes * kLanes;
  // The piece (breakpoints below it) that every end of the last counted group lay strictly
  // inside, and its open bounds: consecutive segments of a ray mostly stay in one piece, and when
  // all eight ends of a group lie strictly inside it their breakpoint counts are all `piece`, so
  // the group needs no counting (a non-finite end fails the bounds and is counted).
  constexpr double kUnbounded = std::numeric_limits<double>::infinity();
  int piece = 0;
  Lanes pieceLower = splat(kUnbounded), pieceUpper = splat(-kUnbounded);  // none yet
  for (std::size_t i = 0; i < whole; i += kLanes) {
    const SegmentRequest* r = requests.data() + i;
    const Lanes sf{r[0].scalarFront, r[1].scalarFront, r[2].scalarFront, r[3].scalarFront};
    const Lanes sb{r[0].scalarBack, r[1].scalarBack, r[2].scalarBack, r[3].scalarBack};
    const Lanes length{r[0].lengthWorld, r[1].lengthWorld, r[2].lengthWorld, r[3].lengthWorld};
    LaneMask onePiece;
    PieceLanes frontPieces, otherBackPieces;
    const PieceLanes* backPieces = &frontPieces;
    if (Masks::all((pieceLower < sf) & (sf < pieceUpper) & (pieceLower < sb) & (sb < pieceUpper))) {
      onePiece = ~LaneMask{};
      frontPieces = broadcastPiece(table, static_cast<std::size_t>(piece));
    } else {
      // Breakpoint counts as TfPieces::counts: each true compare is -1 in its lane.
      LaneMask frontBelow{}, frontAtOrBelow{}, backBelow{}, backAtOrBelow{};
      for (int k = 0; k < breakpoints; ++k) {
        const Lanes b = splat(tf.scalar(k));
        frontBelow -= b < sf;
        frontAtOrBelow -= b <= sf;
        backBelow -= b < sb;
        backAtOrBelow -= b <= sb;
      }
      // ExactIntegrator::onePiece.
      onePiece = ((sf < sb) & (frontAtOrBelow == backBelow)) |
                 ((sb < sf) & (frontBelow == backAtOrBelow)) | (sf == sb);
      // Both ends in one piece (the common case): the same coefficients, gathered once.
      frontPieces = pieceLanes<Masks>(table, frontAtOrBelow);
      if (!Masks::all(frontAtOrBelow == backAtOrBelow)) {
        otherBackPieces = pieceLanes<Masks>(table, backAtOrBelow);
        backPieces = &otherBackPieces;
      }
      piece = static_cast<int>(frontBelow[0]);
      pieceLower = splat(piece > 0 ? tf.scalar(piece - 1) : -kUnbounded);
      pieceUpper = splat(piece < breakpoints ? tf.scalar(piece) : kUnbounded);
    }
    // psiTerms' arguments; within the thin regime its clamping changes nothing.
    const SampleLanes front(frontPieces, sf), back(*backPieces, sb);
    const Lanes a = front.channel(3) * length;
    const Lanes b = back.channel(3) * length;
    const Lanes total = 0.5 * (a + b);
    const LaneMask thin = onePiece & finiteLanes(sf) & finiteLanes(sb) & (length > splat(0.0)) &
                          (a >= splat(0.0)) & (b >= splat(0.0)) & (total > splat(0.0)) &
                          (total < splat(kMediumSeriesDepth));
    // Every lane thin and below kLowSeriesDepth (most groups): one series, one store.
    if (Masks::all(thin & (total < splat(kLowSeriesDepth)))) {
      const Lanes alpha = alphaSeries(total, madd, kLowSeries);
      const Lanes oneMinusPsi = oneMinusPsiSeries(total, 0.5 * (b - a), madd, kLowSeries);
      Lanes rgb[3];
      thinColors(front, back, alpha, oneMinusPsi, rgb);
      storeTransposed(rgb[0], rgb[1], rgb[2], alpha, results + i);
      continue;
    }
    if (Masks::any(thin)) {
      // Lanes that are not thin get harmless arguments; their results are not used.
      const Lanes t = selectLanes(thin, total, splat(0.5 * kLowSeriesDepth));
      const Lanes c = selectLanes(thin, 0.5 * (b - a), splat(0.0));
      // thinTerms' three regimes, each evaluated only when a thin lane is in it.
      const LaneMask isLow = t < splat(kLowSeriesDepth);
      const LaneMask isMedium = ~(t < splat(kSeriesDepth));
      Lanes alpha{}, oneMinusPsi{};
      if (Masks::any(isLow)) {
        alpha = alphaSeries(t, madd, kLowSeries);
        oneMinusPsi = oneMinusPsiSeries(t, c, madd, kLowSeries);
      }
      if (!Masks::all(isLow)) {
        if (Masks::any(thin & ~isLow & ~isMedium)) {
          const LaneMask isMiddle = ~isLow & ~isMedium;
          alpha = selectLanes(isMiddle, alphaSeries(t, madd), alpha);
          oneMinusPsi = selectLanes(isMiddle, oneMinusPsiSeries(t, c, madd), oneMinusPsi);
        }
        if (Masks::any(thin & isMedium)) {
          alpha = selectLanes(isMedium, alphaSeries(t, madd, kMediumSeries), alpha);
          oneMinusPsi =
              selectLanes(isMedium, oneMinusPsiSeries(t, c, madd, kMediumSeries), oneMinusPsi);
        }
      }
      Lanes rgb[3];
      thinColors(front, back, alpha, oneMinusPsi, rgb);
      if (Masks::all(thin)) {
        storeTransposed(rgb[0], rgb[1], rgb[2], alpha, results + i);
        continue;
      }
      for (std::size_t lane = 0; lane < kLanes; ++lane) {
        if (!thin[lane]) continue;
        results[i + lane] =
            glm::vec4(static_cast<float>(rgb[0][lane]), static_cast<float>(rgb[1][lane]),
                      static_cast<float>(rgb[2][lane]), static_cast<float>(alpha[lane]));
      }
    }
    if (Masks::all(thin)) continue;
    for (std::size_t lane = 0; lane < kLanes; ++lane) {
      if (thin[lane]) continue;
      results[i + lane] = glm::vec4(integrateSplit(tf, r[lane].scalarFront, r[lane].scalarBack,
                                                   r[lane].lengthWorld, ExactPieceRule{}));
    }
  }
  for (std::size_t i = whole; i < n; ++i) {
    const SegmentRequest& r = requests[i];
    results[i] =
        glm::vec4(integrateSplit(tf, r.scalarFront, r.scalarBack, r.lengthWorld, ExactPieceRule{}));
  }
}

// The same instructions compiled for AVX2 with FMA (four lanes per instruction) and for the
// baseline (two SSE2 halves, the series' fused multiply-adds by std::fma); both round every
// operation as psiTerms does.
__attribute__((target("avx2,fma"))) void integrateAvx2(const TfPieces& tf,
                                                       std::span<const SegmentRequest> requests,
                                                       glm::vec4* results) {
  integrateLanes<Avx2Masks>(tf, requests, results, LanesFma{});
}

void integrateBaseline(const TfPieces& tf, std::span<const SegmentRequest> requests,
                       glm::vec4* results) {
  integrateLanes<LaneByLaneMasks>(tf, requests, results, LanesFma{});
}

// The reference integrator: every piece integrated in closed form (psi.cpp), ~1e-12 relative.
class ExactIntegrator final : public Integrator {
 public:
  explicit ExactIntegrator(const TransferFunction& tf)
      : pieces_(tf), avx2Fma_(__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {}
  glm::dvec4 integrate(double scalarFront, double scalarBack, double lengthWorld) const override {
    return integrateSplit(pieces_, scalarFront, scalarBack, lengthWorld, ExactPieceRule{});
  }

  void integrateBatch(std::span<const SegmentRequest> requests, glm::vec4* results) const override {
    (avx2Fma_ ? integrateAvx2 : integrateBaseline)(pieces_, requests, results);
  }
  double contributionBound(double lo, double hi) const override {
    return pieces_.contributionBound(lo, hi);
  }
  std::size_t bytes() const override { return pieces_.bytes(); }

 private:
  TfPieces pieces_;
  bool avx2Fma_;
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
  double contributionBound(double lo, double hi) const override {
    return pieces_.contributionBound(lo, hi);
  }
  std::size_t bytes() const override { return pieces_.bytes(); }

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
