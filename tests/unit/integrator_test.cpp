// Integrators against closed forms and an independent quadrature (docs/design.md "Optical model").
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "engine/integrator.h"
#include "engine/integrators/psi.h"

namespace vf {
namespace {

// The exact integrator promises ~1e-12 relative; the issue asks for 1e-9.
constexpr double kExactRelative = 1e-9;

IntegratorOptions kind(IntegratorKind k) {
  IntegratorOptions o;
  o.kind = k;
  return o;
}

double relativeError(double got, double want) {
  if (want == 0.0) return std::abs(got);
  return std::abs(got - want) / std::abs(want);
}

// Composite Gauss-Legendre in long double with nodes found by Newton's method: an integrator
// independent of everything in engine/integrators, accurate far beyond 1e-12 for the smooth
// integrands used here.
class Quadrature {
 public:
  explicit Quadrature(int points = 16) {
    for (int i = 1; i <= points; ++i) {
      long double x = std::cos(3.14159265358979323846L * (i - 0.25L) / (points + 0.5L));
      long double dp = 0;
      for (int iter = 0; iter < 100; ++iter) {
        long double p0 = 1, p1 = x;
        for (int k = 2; k <= points; ++k) {
          const long double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = points * (x * p1 - p0) / (x * x - 1);
        const long double dx = p1 / dp;
        x -= dx;
        if (std::abs(dx) < 1e-19L) break;
      }
      nodes_.push_back(x);
      weights_.push_back(2 / ((1 - x * x) * dp * dp));
    }
  }
  template <class F>
  long double integrate(F f, long double lo, long double hi, int panels = 64) const {
    long double sum = 0;
    const long double h = (hi - lo) / panels;
    for (int p = 0; p < panels; ++p) {
      const long double mid = lo + (p + 0.5L) * h;
      for (std::size_t i = 0; i < nodes_.size(); ++i) {
        sum += weights_[i] * f(mid + 0.5L * h * nodes_[i]);
      }
    }
    return sum * 0.5L * h;
  }

 private:
  std::vector<long double> nodes_, weights_;
};

long double psiByQuadrature(const Quadrature& q, double a, double b) {
  return q.integrate([&](long double x) { return std::exp(-(a * x + 0.5L * (b - a) * x * x)); }, 0,
                     1, 256);
}

TEST(IntegratorExact, ConstantExtinctionAndColorMatchClosedForm) {
  // A constant transfer function: alpha = 1 - exp(-tau D) and I = C (1 - exp(-tau D)).
  const glm::dvec3 color(0.9, 0.5, 0.2);
  for (double tau : {1e-9, 1e-4, 0.01, 0.3, 1.0, 2.5, 10.0, 80.0}) {
    const TransferFunction tf({{0.0, color}, {1.0, color}}, {{0.0, tau}, {1.0, tau}}, 1.0);
    const auto integrator = makeIntegrator(tf, kind(IntegratorKind::Exact));
    for (double length : {1e-6, 0.05, 1.0, 3.0}) {
      const glm::dvec4 r = integrator->integrate(0.2, 0.7, length);
      const double alpha = -std::expm1(-tau * length);
      EXPECT_LE(relativeError(r.a, alpha), kExactRelative) << tau << " " << length;
      for (int c = 0; c < 3; ++c) {
        EXPECT_LE(relativeError(r[c], color[c] * alpha), kExactRelative) << tau << " " << length;
      }
    }
  }
}

TEST(IntegratorExact, UnitDistanceScalesExtinction) {
  // tau = a / unit_distance: opacity 0.5 per 0.25 units is extinction 2 per unit.
  const TransferFunction tf({{0.0, {1, 1, 1}}}, {{0.0, 0.5}}, 0.25);
  const auto integrator = makeIntegrator(tf, kind(IntegratorKind::Exact));
  EXPECT_LE(relativeError(integrator->integrate(0, 0, 0.7).a, -std::expm1(-2.0 * 0.7)),
            kExactRelative);
}

TEST(IntegratorExact, ZeroFrontExtinctionMatchesErfClosedForm) {
  // tau from 0 to b/D: Psi = int_0^1 exp(-b x^2 / 2) dx = sqrt(pi / (2b)) erf(sqrt(b / 2)).
  const glm::dvec3 cf(1.0, 0.0, 0.25), cb(0.0, 1.0, 0.5);
  for (double b : {1e-6, 0.01, 0.4, 1.7, 6.0, 30.0, 300.0}) {
    const TransferFunction tf({{0.0, cf}, {1.0, cb}}, {{0.0, 0.0}, {1.0, b}}, 1.0);
    const auto integrator = makeIntegrator(tf, kind(IntegratorKind::Exact));
    const glm::dvec4 r = integrator->integrate(0.0, 1.0, 1.0);
    const double psi = std::sqrt(M_PI / (2 * b)) * std::erf(std::sqrt(b / 2));
    const double zeta = std::exp(-b / 2);
    EXPECT_LE(relativeError(r.a, 1 - zeta), kExactRelative) << b;
    EXPECT_LE(relativeError(r.r, cf.r * (1 - psi)), kExactRelative) << b;
    EXPECT_LE(relativeError(r.g, cb.g * (psi - zeta)), kExactRelative) << b;
    EXPECT_LE(relativeError(r.b, cf.b * (1 - psi) + cb.b * (psi - zeta)), kExactRelative) << b;
  }
}

TEST(IntegratorExact, LinearExtinctionMatchesQuadrature) {
  // Psi of linear extinction in both directions and over many magnitudes, against quadrature.
  const Quadrature q;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> exponent(-7.0, 1.7);
  for (int trial = 0; trial < 400; ++trial) {
    const double a = std::pow(10.0, exponent(rng));
    const double b = trial % 5 == 0 ? a * (1 + 1e-9) : std::pow(10.0, exponent(rng));
    const detail::PsiTerms p = detail::psiTerms(a, b);
    const long double psi = psiByQuadrature(q, a, b);
    const long double zeta = std::exp(-0.5L * (a + b));
    EXPECT_LE(relativeError(p.zeta, static_cast<double>(zeta)), kExactRelative);
    EXPECT_LE(relativeError(p.oneMinusPsi, static_cast<double>(1 - psi)), kExactRelative)
        << a << " " << b;
    EXPECT_LE(relativeError(p.psiMinusZeta, static_cast<double>(psi - zeta)), kExactRelative)
        << a << " " << b;
  }
}

TEST(IntegratorExact, SeriesRegimesMeetTheQuadratureAtTheirBounds) {
  // psiTerms switches from 6 moments to 8 at T = 0.02, to 14 at T = 0.1 and to the closed
  // form at T = 0.5: on both sides of each switch, for extinction rising, constant and falling
  // (c from -T to T), every term agrees with quadrature to the exact integrator's promise.
  const Quadrature q;
  for (const double bound : {0.02, 0.1, 0.5}) {
    for (const double total : {bound * (1 - 1e-12), bound, bound * (1 + 1e-12)}) {
      for (const double slope : {-1.0, -0.5, 0.0, 0.3, 1.0}) {
        const double c = slope * total;
        const double a = total - c, b = total + c;
        const detail::PsiTerms p = detail::psiTerms(a, b);
        const long double psi = psiByQuadrature(q, a, b);
        const long double zeta = std::exp(-0.5L * (a + b));
        EXPECT_LE(relativeError(p.alpha, static_cast<double>(1 - zeta)), kExactRelative) << total;
        EXPECT_LE(relativeError(p.oneMinusPsi, static_cast<double>(1 - psi)), kExactRelative)
            << total << " " << slope;
        EXPECT_LE(relativeError(p.psiMinusZeta, static_cast<double>(psi - zeta)), kExactRelative)
            << total << " " << slope;
      }
    }
  }
}

TEST(IntegratorExact, ExtremeDepthsStayFinite) {
  for (double a : {0.0, 1e-300, 1e-30, 1.0, 1e30, 1e300, HUGE_VAL}) {
    for (double b : {0.0, 1e-300, 1e-30, 1.0, 1e30, 1e300, HUGE_VAL}) {
      const detail::PsiTerms p = detail::psiTerms(a, b);
      for (double v : {p.zeta, p.alpha, p.oneMinusPsi, p.psiMinusZeta}) {
        EXPECT_TRUE(std::isfinite(v) && v >= 0.0 && v <= 1.0) << a << " " << b << " " << v;
      }
      EXPECT_NEAR(p.oneMinusPsi + p.psiMinusZeta, p.alpha, 1e-15);
    }
  }
  // Opaque at once: everything emitted comes from the front color.
  const TransferFunction tf({{0.0, {1, 0, 0}}, {1.0, {0, 0, 1}}}, {{0.0, 1.0}, {1.0, 1.0}}, 1e-200);
  const glm::dvec4 r = makeIntegrator(tf, kind(IntegratorKind::Exact))->integrate(0, 1, 1e10);
  EXPECT_DOUBLE_EQ(r.a, 1.0);
  EXPECT_NEAR(r.r, 1.0, 1e-12);
  EXPECT_NEAR(r.b, 0.0, 1e-12);
}

TEST(IntegratorExact, ZeroLengthAndTransparentGiveNothing) {
  const TransferFunction tf({{0.0, {1, 1, 1}}}, {{0.0, 0.0}, {1.0, 0.0}}, 1.0);
  for (IntegratorKind k : {IntegratorKind::Exact, IntegratorKind::Partial,
                           IntegratorKind::Preintegrated, IntegratorKind::Midpoint}) {
    const auto integrator = makeIntegrator(tf, kind(k));
    EXPECT_EQ(integrator->integrate(0.0, 1.0, 5.0), glm::dvec4(0.0));
    const TransferFunction dense({{0.0, {1, 1, 1}}}, {{0.0, 3.0}}, 1.0);
    EXPECT_EQ(makeIntegrator(dense, kind(k))->integrate(0.0, 1.0, 0.0), glm::dvec4(0.0));
  }
}

// The volume rendering integral of a segment computed independently: the transfer function is
// evaluated directly (TransferFunction::color/extinction), the optical depth and the emission
// integrated by quadrature on each interval between breakpoints.
glm::dvec4 emissionByQuadrature(const TransferFunction& tf, double sf, double sb, double length) {
  const Quadrature q;
  std::vector<double> cuts = {0.0};
  for (double s : tf.breakpoints()) {
    const double x = (s - sf) / (sb - sf);
    if (x > 0 && x < 1) cuts.push_back(x);
  }
  cuts.push_back(1.0);
  std::sort(cuts.begin(), cuts.end());
  auto scalarAt = [&](long double x) { return static_cast<double>(sf + (sb - sf) * x); };
  long double depth = 0;  // optical depth accumulated up to the current interval
  long double rgb[3] = {0, 0, 0};
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    const long double x0 = cuts[i], x1 = cuts[i + 1];
    // Optical depth from x0 to x: extinction is linear on the interval, so trapezoid is exact.
    auto depthTo = [&](long double x) {
      return 0.5L * (tf.extinction(scalarAt(x0)) + tf.extinction(scalarAt(x))) * (x - x0) * length;
    };
    for (int c = 0; c < 3; ++c) {
      rgb[c] += q.integrate(
          [&](long double x) {
            const double s = scalarAt(x);
            return tf.color(s)[c] * tf.extinction(s) * length * std::exp(-(depth + depthTo(x)));
          },
          x0, x1);
    }
    depth += depthTo(x1);
  }
  return {static_cast<double>(rgb[0]), static_cast<double>(rgb[1]), static_cast<double>(rgb[2]),
          static_cast<double>(-std::expm1(-depth))};
}

TransferFunction peakBetweenColorNodes() {
  // An opacity peak at 0.5 with no color node there: VTK 9.1 drops it when it splits segments.
  return TransferFunction({{0.0, {1.0, 0.1, 0.0}}, {1.0, {0.0, 0.3, 1.0}}},
                          {{0.0, 0.0}, {0.4, 0.0}, {0.5, 6.0}, {0.6, 0.0}, {1.0, 0.0}}, 1.0);
}

TEST(IntegratorExact, BreakpointInsideSegmentIsRendered) {
  const TransferFunction tf = peakBetweenColorNodes();
  const auto integrator = makeIntegrator(tf, kind(IntegratorKind::Exact));
  for (auto [sf, sb] : {std::pair{0.0, 1.0}, {1.0, 0.0}, {0.3, 0.55}, {0.45, 0.52}, {0.9, 0.1}}) {
    const double length = 0.8;
    const glm::dvec4 got = integrator->integrate(sf, sb, length);
    const glm::dvec4 want = emissionByQuadrature(tf, sf, sb, length);
    for (int c = 0; c < 4; ++c) EXPECT_LE(relativeError(got[c], want[c]), kExactRelative) << sf;
  }
  // The peak's triangle has area 0.6 in scalar units; along 0..1 over length 0.8 the optical
  // depth is 0.48, although both end scalars are transparent.
  EXPECT_LE(relativeError(integrator->integrate(0, 1, 0.8).a, -std::expm1(-0.48)), kExactRelative);
}

// The other kinds against exact, on random segments through a transfer function with several
// color and opacity breakpoints.
TransferFunction rainbow() {
  return TransferFunction({{0.0, {0.1, 0.2, 0.9}},
                           {0.3, {0.1, 0.9, 0.3}},
                           {0.7, {0.9, 0.8, 0.1}},
                           {1.0, {0.9, 0.1, 0.1}}},
                          {{0.0, 0.05}, {0.2, 0.8}, {0.5, 0.1}, {0.8, 2.0}, {1.0, 0.3}}, 0.5);
}

struct Segment {
  double sf, sb, length;
};

// Lengths up to 2.5 keep every piece's optical depth at most 10 (max extinction 2 / 0.5 = 4).
std::vector<Segment> randomSegments(int count, double maxLength = 2.5) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> scalar(-0.1, 1.1), exponent(-3.0, std::log10(maxLength));
  std::vector<Segment> out;
  for (int i = 0; i < count; ++i) {
    out.push_back({scalar(rng), scalar(rng), std::pow(10.0, exponent(rng))});
  }
  return out;
}

// The rainbow has 7 breakpoints, so a segment over [-0.1, 1.1] has at most 8 pieces.
constexpr int kMaxPieces = 8;

TEST(IntegratorMidpoint, AlphaExactAndColorWithinHalfColorJumpTimesAlpha) {
  // Per piece the midpoint rule keeps alpha exact (the midpoint extinction is the mean) and
  // I - I_exact = (C_f - C_b) / 2 (1 + zeta - 2 Psi) with zeta <= Psi <= 1, so
  // |dI| <= |C_f - C_b| alpha / 2. Summed over the pieces of a segment (each behind the
  // transmittance of those before it) |dI| <= max |C_f - C_b| alpha / 2, and no piece of the
  // rainbow spans a color change larger than 0.8 in any channel (the largest node-to-node jump).
  const TransferFunction tf = rainbow();
  const auto exact = makeIntegrator(tf, kind(IntegratorKind::Exact));
  const auto midpoint = makeIntegrator(tf, kind(IntegratorKind::Midpoint));
  for (const Segment& s : randomSegments(2000)) {
    const glm::dvec4 e = exact->integrate(s.sf, s.sb, s.length);
    const glm::dvec4 m = midpoint->integrate(s.sf, s.sb, s.length);
    EXPECT_NEAR(m.a, e.a, 1e-12);
    for (int c = 0; c < 3; ++c) EXPECT_LE(std::abs(m[c] - e[c]), 0.5 * 0.8 * e.a + 1e-12);
  }
}

TEST(IntegratorPartial, ErrorWithinTableBounds) {
  // alpha and zeta are exact; per piece I - I_exact = (C_b - C_f) (Psi_table - Psi), so each
  // channel errs by at most |dPsi| per piece (colors in [0, 1]) and by kMaxPieces |dPsi| per
  // segment. Bilinear interpolation in gamma = D tau / (1 + D tau) on an N x N table, measured
  // against the exact Psi on 3e5 random points (N = 16 ... 1024):
  //   optical depths <= 10:   |dPsi| <= 1.45 / (N - 1)^2  (second order; bound used: 1.5)
  //   any optical depth:      |dPsi| <= 0.32 / sqrt(N - 1)  (Psi ~ sqrt(1 - gamma) near gamma = 1,
  //                           the opaque edge of the table; bound used: 0.35)
  const TransferFunction tf = rainbow();
  const auto exact = makeIntegrator(tf, kind(IntegratorKind::Exact));
  for (int size : {16, 64, 256}) {
    IntegratorOptions options = kind(IntegratorKind::Partial);
    options.partialTableSize = size;
    const auto partial = makeIntegrator(tf, options);
    const double thinBound = kMaxPieces * 1.5 / ((size - 1.0) * (size - 1.0));
    const double thickBound = kMaxPieces * 0.35 / std::sqrt(size - 1.0);
    for (auto [maxLength, bound] : {std::pair{2.5, thinBound}, {2000.0, thickBound}}) {
      double worst = 0;
      for (const Segment& s : randomSegments(3000, maxLength)) {
        const glm::dvec4 e = exact->integrate(s.sf, s.sb, s.length);
        const glm::dvec4 p = partial->integrate(s.sf, s.sb, s.length);
        EXPECT_NEAR(p.a, e.a, 1e-12);
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(p[c] - e[c]));
      }
      EXPECT_LE(worst, bound) << "N = " << size << ", lengths up to " << maxLength;
    }
  }
}

TEST(IntegratorPreintegrated, ErrorWithinStatedBoundAndShrinksWithTableSize) {
  // Trilinear lookup of a tabulated integral: O(h_s) error where a breakpoint (a kink of the
  // transfer function) falls inside a table cell, O(h^2) elsewhere, h_s = (s1 - s0) / (N - 1).
  // For this transfer function the worst channel error measured on these segments is 1.29 h_s
  // (N = 16), 0.74 h_s (32), 0.40 h_s (64), 0.15 h_s (128); the bound is set at 1.0 h_s for
  // N >= 32, and the error must shrink as N doubles.
  const TransferFunction tf = rainbow();
  const auto exact = makeIntegrator(tf, kind(IntegratorKind::Exact));
  double previous = 1.0;
  for (int size : {32, 64}) {
    IntegratorOptions options = kind(IntegratorKind::Preintegrated);
    options.preintegratedTableSize = size;
    const auto pre = makeIntegrator(tf, options);
    const double hs = 1.0 / (size - 1);
    double worst = 0;
    for (const Segment& s : randomSegments(2000)) {
      const glm::dvec4 e = exact->integrate(s.sf, s.sb, s.length);
      const glm::dvec4 p = pre->integrate(s.sf, s.sb, s.length);
      for (int c = 0; c < 4; ++c) worst = std::max(worst, std::abs(p[c] - e[c]));
    }
    EXPECT_LE(worst, 1.0 * hs) << size;
    EXPECT_LT(worst, previous) << size;
    previous = worst;
  }
}

TEST(IntegratorPreintegrated, LongSegmentsAndOutOfRangeScalarsAreHandled) {
  // Beyond the table's length the segment is cut; outside the breakpoints the transfer function
  // is constant: a segment from -3 to -1 sees only the first node, in closed form.
  const TransferFunction tf = rainbow();
  IntegratorOptions options = kind(IntegratorKind::Preintegrated);
  options.preintegratedTableSize = 64;
  const auto pre = makeIntegrator(tf, options);
  const auto exact = makeIntegrator(tf, kind(IntegratorKind::Exact));
  const glm::dvec4 outside = pre->integrate(-3.0, -1.0, 2.0);
  const double alpha = -std::expm1(-0.05 / 0.5 * 2.0);
  EXPECT_NEAR(outside.a, alpha, 1e-12);
  EXPECT_NEAR(outside.b, 0.9 * alpha, 1e-12);
  const glm::dvec4 e = exact->integrate(0.1, 0.9, 40.0);
  const glm::dvec4 p = pre->integrate(0.1, 0.9, 40.0);
  // 40 units of length are cut into parts of at most 1 unit (4 / max tau); each part errs by
  // at most 1.0 h_s (the bound above) and sits behind the transmittance of the parts before it.
  for (int c = 0; c < 4; ++c) EXPECT_NEAR(p[c], e[c], 2.0 / 63) << c;
}

TEST(IntegratorPreintegrated, HugeAndUndefinedLengthsStayDefined) {
  // A segment far longer than the table is cut into at most 2^16 parts: it is opaque (every
  // extinction of rainbow() is well above 1e-4 of the largest), and the part count, once an
  // undefined int cast, stays finite. Infinite scalars at both ends (which the renderers never
  // pass: they clamp scalars to the face's range) make the cut positions NaN; the result may be
  // NaN, as for NaN scalars, but computing it must be defined behaviour (the sanitizer build
  // runs this).
  IntegratorOptions options = kind(IntegratorKind::Preintegrated);
  options.preintegratedTableSize = 16;
  const auto pre = makeIntegrator(rainbow(), options);
  const glm::dvec4 huge = pre->integrate(0.3, 0.6, 1e15);
  EXPECT_NEAR(huge.a, 1.0, 1e-9);
  const double inf = std::numeric_limits<double>::infinity();
  const glm::dvec4 undefinedCuts = pre->integrate(-inf, inf, 1.0);
  EXPECT_FALSE(undefinedCuts.a > 1.0) << "alpha may be NaN, never above 1";
}

TEST(IntegratorBatch, EveryKindGivesItsSegmentBySegmentResultsBitForBit) {
  // The renderers integrate in batches whose consecutive segments share an end (the ray's path
  // through consecutive cells); the batch must not change a single bit of any result. The
  // sequence mixes shared and unshared ends, breakpoint crossings both ways, zero and negative
  // lengths, scalars outside the range, repeated values and NaN.
  const TransferFunction tf = rainbow();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<SegmentRequest> requests = {
      {0.1, 0.3, 0.5},  {0.3, 0.35, 0.2}, {0.35, 0.9, 1.5}, {0.9, 0.9, 0.0},  {0.9, 0.2, -1.0},
      {0.2, -0.5, 2.0}, {-0.5, 1.7, 3.0}, {0.4, 0.4, 0.7},  {0.4, nan, 0.3},  {nan, 0.6, 0.3},
      {0.6, 0.5, 1e-9}, {0.5, 0.5, 1e3},  {0.0, 1.0, 0.25}, {1.0, 0.0, 0.25}, {0.25, 0.75, 4.0}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> scalar(-0.2, 1.2), length(0.0, 2.0);
  double previous = 0.5;
  for (int i = 0; i < 500; ++i) {
    const double next = scalar(rng);
    requests.push_back({i % 3 == 0 ? scalar(rng) : previous, next, length(rng)});
    previous = next;
  }
  // Thin pieces (optical depth below 0.1, most segments of a real frame), which the exact batch
  // computes four at a time, with breakpoint crossings, infinities and ties among them.
  const double inf = std::numeric_limits<double>::infinity();
  std::uniform_real_distribution<double> shortLength(0.0, 0.02);
  for (int i = 0; i < 500; ++i) {
    const double next = i % 97 == 0 ? inf : (i % 89 == 0 ? -inf : scalar(rng));
    requests.push_back({i % 7 == 0 ? next : previous, next, i % 53 == 0 ? 0.0 : shortLength(rng)});
    previous = next;
  }
  // A ray drifting slowly through the pieces, as through a fine mesh: most groups of four have
  // all their ends inside one piece (which the exact batch recognises without counting), and the
  // drift sometimes stops exactly on a breakpoint or jumps across one. Depths span every regime
  // of the thin series (below 0.02, below 0.1, below 0.5) and beyond.
  std::uniform_real_distribution<double> drift(-0.004, 0.006), lengthExponent(-7.0, 0.3);
  const std::array<double, 7> breakpoints = {0.0, 0.2, 0.3, 0.5, 0.7, 0.8, 1.0};
  for (int i = 0; i < 2000; ++i) {
    double next = std::clamp(previous + drift(rng), -0.1, 1.1);
    if (i % 41 == 0) next = breakpoints[static_cast<std::size_t>(i / 41) % breakpoints.size()];
    if (i % 67 == 0) next = scalar(rng);
    requests.push_back({previous, next, std::pow(10.0, lengthExponent(rng))});
    previous = next;
  }
  for (const IntegratorKind k : {IntegratorKind::Exact, IntegratorKind::Midpoint,
                                 IntegratorKind::Partial, IntegratorKind::Preintegrated}) {
    IntegratorOptions options = kind(k);
    options.partialTableSize = 64;
    options.preintegratedTableSize = 16;
    const auto integrator = makeIntegrator(tf, options);
    std::vector<glm::vec4> batch(requests.size());
    integrator->integrateBatch(requests, batch.data());
    for (std::size_t i = 0; i < requests.size(); ++i) {
      const SegmentRequest& r = requests[i];
      const glm::vec4 one(integrator->integrate(r.scalarFront, r.scalarBack, r.lengthWorld));
      for (int c = 0; c < 4; ++c) {
        // Compared as bits: NaN inputs must give the same output both ways too.
        uint32_t a = 0, b = 0;
        std::memcpy(&a, &batch[i][c], sizeof a);
        std::memcpy(&b, &one[c], sizeof b);
        EXPECT_EQ(a, b) << "kind " << static_cast<int>(k) << " segment " << i << " channel " << c;
      }
    }
  }
}

}  // namespace
}  // namespace vf

namespace vf {
namespace {

TEST(IntegratorContributionBound, BoundsEverySegmentAndIsZeroOnlyWhereSegmentsGiveExactZeros) {
  // Extinction zero on [0, 0.3] (the node at 0.3 ends it), a color node inside that range, a
  // faint ramp up to 0.45 and a dense part above: renderers leave out cells over ranges of small
  // bound, so every segment must stay within it, and within a zero bound give exact zeros.
  const TransferFunction tf({{0.0, {1.0, 0.5, 0.2}}, {0.15, {0.1, 0.9, 0.4}}, {1.0, {0, 0, 1}}},
                            {{0.0, 0.0}, {0.3, 0.0}, {0.45, 1e-6}, {0.6, 2.0}, {1.0, 0.5}}, 0.7);
  std::mt19937 rng(5);
  for (const IntegratorKind k : {IntegratorKind::Exact, IntegratorKind::Midpoint,
                                 IntegratorKind::Partial, IntegratorKind::Preintegrated}) {
    IntegratorOptions options = kind(k);
    options.preintegratedTableSize = 16;  // coarse: its lookups blend nodes well beyond the ends
    const auto integrator = makeIntegrator(tf, options);
    const std::string name = toString(k);
    EXPECT_EQ(integrator->contributionBound(-5.0, 0.1), 0.0) << name;
    EXPECT_EQ(integrator->contributionBound(0.12, 0.12), 0.0) << name;
    if (k != IntegratorKind::Preintegrated) {
      EXPECT_EQ(integrator->contributionBound(0.0, 0.3), 0.0) << name;
      EXPECT_NEAR(integrator->contributionBound(0.3, 0.45), 1e-6 / 0.7, 1e-15) << name;
    }
    EXPECT_GT(integrator->contributionBound(0.0, 0.35), 0.0) << name;
    EXPECT_GE(integrator->contributionBound(0.5, 0.7), 2.0 / 0.7) << name;
    const double inf = std::numeric_limits<double>::infinity();
    EXPECT_EQ(integrator->contributionBound(0.1, 0.0), inf) << name;  // not a range
    EXPECT_EQ(integrator->contributionBound(-inf, 0.1), inf) << name;
    EXPECT_EQ(integrator->contributionBound(std::nan(""), 0.1), inf) << name;
    // Ranges probed on a grid: each segment within its range's bound, exact zeros for bound 0.
    int zeroRanges = 0;
    for (double lo = -0.2; lo < 1.1; lo += 0.025) {
      for (double hi = lo; hi < 1.1; hi += 0.025) {
        const double bound = integrator->contributionBound(lo, hi);
        zeroRanges += bound == 0.0 ? 1 : 0;
        std::uniform_real_distribution<double> scalar(lo, hi), exponent(-8.0, 1.0);
        std::vector<SegmentRequest> requests;
        for (int i = 0; i < 8; ++i) {
          requests.push_back({i == 0 ? lo : scalar(rng), i == 1 ? hi : scalar(rng),
                              std::pow(10.0, exponent(rng))});
        }
        std::vector<glm::vec4> batch(requests.size());
        integrator->integrateBatch(requests, batch.data());
        for (std::size_t i = 0; i < requests.size(); ++i) {
          const SegmentRequest& r = requests[i];
          const glm::dvec4 rgba = integrator->integrate(r.scalarFront, r.scalarBack, r.lengthWorld);
          if (bound == 0.0) {
            EXPECT_EQ(rgba, glm::dvec4(0.0)) << name << " [" << lo << ", " << hi << "]";
            EXPECT_EQ(batch[i], glm::vec4(0.0f)) << name;
            continue;
          }
          for (int c = 0; c < 4; ++c) {
            EXPECT_LE(rgba[c], bound * r.lengthWorld * (1 + 1e-12))
                << name << " [" << lo << ", " << hi << "] channel " << c;
          }
        }
      }
    }
    EXPECT_GT(zeroRanges, 50) << name;
  }
}

}  // namespace
}  // namespace vf
