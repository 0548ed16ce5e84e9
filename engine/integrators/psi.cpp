#include "engine/integrators/psi.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "engine/integrators/psi_thin.h"

namespace vf::detail {
namespace {

constexpr double kSqrtPiOver2 = 0.886226925452758014;  // sqrt(pi) / 2
constexpr double kInvSqrtPi = 0.564189583547756287;    // 1 / sqrt(pi)
// Optical depths beyond this are opaque to double precision; clamping keeps every product finite.
constexpr double kMaxDepth = 1e150;
// Up to this total depth Psi is exp(c/4 - T/2) times the polynomial Q (see psiPolynomial).
constexpr double kPolynomialDepth = 0.5;
// |c| below this fraction of T: first order in c (the neglected c^2 term is < 1e-16 relative).
constexpr double kNearlyConstant = 1e-8;

// Q(T, c) = 2 int_0^{1/2} cosh(T y) exp(-c y^2) dy
//         = sum_{m,k} (T/2)^{2m} (-c/4)^k / ((2m)! k! (2m + 2k + 1)).
// For T <= 1/2 and |c| <= T every dropped term is below 3e-17 and Q >= exp(-1/8), so the sum is
// accurate to a few ulp. kMaxM[k] is the largest m kept for each power k of (-c/4).
constexpr int kQTermsK = 10;
constexpr std::array<int, kQTermsK> kMaxM = {5, 5, 4, 4, 3, 3, 2, 1, 1, 0};

constexpr double factorial(int n) {
  double f = 1.0;
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}

struct QCoefficients {
  std::array<std::array<double, 6>, kQTermsK> q{};
};

constexpr QCoefficients makeQCoefficients() {
  QCoefficients c;
  for (int k = 0; k < kQTermsK; ++k) {
    for (int m = 0; m <= kMaxM[k]; ++m) {
      c.q[k][m] = 1.0 / (factorial(2 * m) * factorial(k) * (2 * m + 2 * k + 1));
    }
  }
  return c;
}

constexpr QCoefficients kQ = makeQCoefficients();

double psiPolynomial(double total, double c) {
  const double u = 0.25 * total * total;
  const double v = -0.25 * c;
  // The ten inner polynomials are independent; combining them by Estrin's scheme instead of
  // Horner's keeps the dependency chain short (this is the common case of every renderer).
  std::array<double, kQTermsK> p{};
  // Fully unrolled (the trip counts are constants): a loop here costs more than its arithmetic.
#pragma GCC unroll 10
  for (int k = 0; k < kQTermsK; ++k) {
    double inner = 0.0;
#pragma GCC unroll 6
    for (int m = kMaxM[k]; m >= 0; --m) inner = inner * u + kQ.q[k][m];
    p[k] = inner;
  }
  const double v2 = v * v;
  const double v4 = v2 * v2;
  const double v8 = v4 * v4;
  const double low = (p[0] + v * p[1]) + v2 * (p[2] + v * p[3]) +
                     v4 * ((p[4] + v * p[5]) + v2 * (p[6] + v * p[7]));
  const double sum = low + v8 * (p[8] + v * p[9]);
  return std::exp(0.25 * c - 0.5 * total) * sum;
}

// exp(-((2i + 1) h)^2) for h = 1/4: the sampling weights of Rybicki's method.
constexpr std::array<double, 13> kRybickiWeights = {
    0.93941306281347581,    0.56978282473092301,    0.20961138715109781,    0.04677062238395898,
    0.006329715427485747,   0.00051957468215483844, 2.586810022265412e-05,  7.811489408304491e-07,
    1.4307241918567688e-08, 1.5893910094516368e-10, 1.0709232382508077e-12, 4.3766185028708502e-15,
    1.0848552640429378e-17};

}  // namespace

double erfcx(double x) {
  // exp(x^2) carries the relative error of x^2 (x^2 eps <= 8e-14 here); erfc is accurate to an ulp.
  if (x < 26.0) return std::exp(x * x) * std::erfc(x);
  // Asymptotic series; at x >= 26 the first dropped term is below 1e-16.
  const double z = 0.5 / (x * x);
  const double series =
      1.0 + z * (-1.0 + z * (3.0 + z * (-15.0 + z * (105.0 + z * (-945.0 + z * 10395.0)))));
  return kInvSqrtPi / x * series;
}

double dawson(double x) {
  if (x < 0.2) {
    // Maclaurin series x sum (-2x^2)^k / (2k+1)!!; the first dropped term is below 1e-19.
    const double t = -2.0 * x * x;
    double term = x;
    double sum = x;
    for (int k = 1; k <= 8; ++k) {
      term *= t / (2 * k + 1);
      sum += term;
    }
    return sum;
  }
  if (x > 50.0) {
    const double z = 0.5 / (x * x);
    return 0.5 / x * (1.0 + z * (1.0 + z * (3.0 + z * (15.0 + z * 105.0))));
  }
  // Rybicki (1989), "Dawson's integral and the sampling theorem": F(x) is a sum of Gaussians
  // sampled at odd multiples of h around the even multiple of h nearest to x. With h = 1/4 the
  // sampling error is exp(-(pi / 2h)^2) ~ 1e-17 and the 13 kept pairs drop terms below 1e-18.
  constexpr double h = 0.25;
  const double n0 = 2.0 * std::nearbyint(0.5 * x / h);
  const double xp = x - n0 * h;
  double e1 = std::exp(2.0 * xp * h);
  const double e2 = e1 * e1;
  double d1 = n0 + 1.0;
  double d2 = n0 - 1.0;
  double sum = 0.0;
  for (double w : kRybickiWeights) {
    sum += w * (e1 / d1 + 1.0 / (d2 * e1));
    d1 += 2.0;
    d2 -= 2.0;
    e1 *= e2;
  }
  return kInvSqrtPi * std::exp(-xp * xp) * sum;
}

namespace {

// thinTerms compiled twice, the copy with FMA instructions taken where the CPU has them (elsewhere
// std::fma is a library call, slower, with the same bits). Chosen per call rather than through
// target_clones: an ifunc resolver runs before the sanitizer runtimes are ready.
__attribute__((target("fma"))) ThinTerms<double> thinTermsFma(double total, double c) {
  return thinTerms(total, c);
}

ThinTerms<double> thinTermsBaseline(double total, double c) {
  return thinTerms(total, c);
}

}  // namespace

PsiTerms psiTerms(double a, double b) {
  PsiTerms r;
  a = std::min(std::max(a, 0.0), kMaxDepth);
  b = std::min(std::max(b, 0.0), kMaxDepth);
  const double total = 0.5 * (a + b);  // T: the optical depth of the piece
  if (!(total > 0.0)) return r;
  // Written as p(x) = a x + c x^2 = T x - c x (1 - x), the exponent of Psi.
  const double c = 0.5 * (b - a);
  if (total < kMediumSeriesDepth) {
    // Thin pieces, most of every image: polynomials only (psi_thin.h), shared with the batch.
    const ThinTerms<double> thin =
        __builtin_cpu_supports("fma") ? thinTermsFma(total, c) : thinTermsBaseline(total, c);
    r.alpha = thin.alpha;
    r.zeta = 1.0 - r.alpha;
    r.oneMinusPsi = thin.oneMinusPsi;
    r.psiMinusZeta = thin.psiMinusZeta;
    return r;
  }
  if (total <= kPolynomialDepth) {
    // One expm1 gives both: zeta near 1 has absolute error eps, alpha keeps relative accuracy.
    const double em1 = std::expm1(-total);
    r.alpha = -em1;
    r.zeta = 1.0 + em1;
  } else {
    r.zeta = std::exp(-total);
    r.alpha = 1.0 - r.zeta;
  }

  double psi = 0.0;
  if (total <= kPolynomialDepth) {
    psi = psiPolynomial(total, c);
  } else if (std::abs(c) <= kNearlyConstant * total) {
    // Psi = int e^{-T x} (1 + c x (1 - x)) dx + O(c^2): the constant-extinction value plus the
    // first-order correction c (M1 - M2) with the moments M_n = int x^n e^{-T x} dx.
    const double m1 = (1.0 - r.zeta * (1.0 + total)) / (total * total);
    const double m2 =
        (2.0 - r.zeta * (total * total + 2.0 * total + 2.0)) / (total * total * total);
    psi = r.alpha / total + c * (m1 - m2);
  } else if (c > 0.0) {
    // Increasing extinction: completing the square gives erfc differences,
    // Psi = sqrt(pi) / (2 sqrt c) (erfcx(u0) - zeta erfcx(u1)), u0 = a / (2 sqrt c),
    // u1 = u0 + sqrt c (u1^2 - u0^2 = T). Since zeta <= e^-1/2 here the difference never cancels.
    const double s = std::sqrt(c);
    const double u0 = a / (2.0 * s);
    const double u1 = u0 + s;
    if (u0 < 5.0) {
      psi = kSqrtPiOver2 / s * std::exp(u0 * u0) * (std::erfc(u0) - std::erfc(u1));
    } else {
      psi = kSqrtPiOver2 / s * (erfcx(u0) - r.zeta * erfcx(u1));
    }
  } else {
    // Decreasing extinction: the square has the other sign and Dawson's integral appears,
    // Psi = (F(w1) - zeta F(w0)) / sqrt(-c), w1 = a / (2 sqrt(-c)), w0 = b / (2 sqrt(-c)).
    const double s = std::sqrt(-c);
    psi = (dawson(a / (2.0 * s)) - r.zeta * dawson(b / (2.0 * s))) / s;
  }
  psi = std::clamp(psi, r.zeta, 1.0);
  r.oneMinusPsi = 1.0 - psi;
  r.psiMinusZeta = psi - r.zeta;
  return r;
}

}  // namespace vf::detail
