#pragma once
// The thin-piece regime of psiTerms (optical depth T below kSeriesDepth, most pieces of every
// image): polynomials only. Written once over the number type, so that psiTerms (double) and the
// exact integrator's batch (vectors of doubles, lane by lane the same operations) give the same
// bits. Every function is always inlined: the batch's AVX2 instance must not call one compiled for
// the baseline, whose vector arguments would travel another way (GCC's -Wpsabi).
#include <algorithm>
#include <array>
#include <cmath>

namespace vf::detail {

// Below kMediumSeriesDepth 1 - Psi is its series in T and c with a few moments, and alpha its
// Taylor polynomial: no transcendental function, for the thin pieces that most segments are.
// Since 0 <= p <= T < 1 the moments are below T^n and the series alternates with decreasing
// terms, and 1 - Psi >= T / 4 (T <= 1/2), so the relative error of N moments is below
// 4 T^N / (N + 1)!: with 6 moments below kLowSeriesDepth under 5.1e-14, with 8 moments below
// kSeriesDepth under 1.2e-13, with 14 moments below kMediumSeriesDepth under 2e-16. The thinnest
// regime holds nearly every piece of fine meshes (98% of SPX subdivided twice: half below 1e-3,
// half in [1e-3, 0.02)), so four lanes rarely need two regimes.
inline constexpr double kLowSeriesDepth = 0.02;
inline constexpr int kLowSeriesOrder = 6;
inline constexpr double kSeriesDepth = 0.1;
inline constexpr int kSeriesOrder = 8;
inline constexpr double kMediumSeriesDepth = 0.5;
inline constexpr int kMediumSeriesOrder = 14;
// Taylor terms of alpha = 1 - e^-T kept: the first dropped one, T^8 / 8!, is below 4e-17 T
// (T < 0.02); T^11 / 11! below 3e-18 T (T < 0.1); T^17 / 17! below 2e-20 T (T < 0.5).
inline constexpr int kLowAlphaOrder = 7;
inline constexpr int kAlphaOrder = 10;
inline constexpr int kMediumAlphaOrder = 16;

constexpr double factorialOf(int n) {
  double f = 1.0;
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}

// 1 - Psi = sum_{n>=1} (-1)^(n+1) M_n / n! with the moments M_n = int_0^1 p^n of
// p = T x - c x (1 - x), which the Beta integrals give as
// M_n = sum_k C(n, k) (-c)^k T^(n-k) n! k! / (n + k + 1)!. s[k][j] is the coefficient of
// c^k T^j in 1 - Psi (n = j + k).
template <int Order, int AlphaOrder>
struct SeriesCoefficients {
  static constexpr int kOrder = Order;
  static constexpr int kAlpha = AlphaOrder;
  std::array<std::array<double, Order + 1>, Order + 1> s{};
  std::array<double, AlphaOrder + 1> alpha{};
};

template <int Order, int AlphaOrder>
constexpr SeriesCoefficients<Order, AlphaOrder> makeSeriesCoefficients() {
  SeriesCoefficients<Order, AlphaOrder> c;
  for (int n = 1; n <= Order; ++n) {
    for (int k = 0; k <= n; ++k) {
      const double sign = (n + 1 + k) % 2 == 0 ? 1.0 : -1.0;
      c.s[k][n - k] = sign * factorialOf(n) / (factorialOf(n - k) * factorialOf(n + k + 1));
    }
  }
  for (int n = 1; n <= AlphaOrder; ++n) c.alpha[n] = (n % 2 == 1 ? 1.0 : -1.0) / factorialOf(n);
  return c;
}

inline constexpr auto kLowSeries = makeSeriesCoefficients<kLowSeriesOrder, kLowAlphaOrder>();
inline constexpr auto kSeries = makeSeriesCoefficients<kSeriesOrder, kAlphaOrder>();
inline constexpr auto kMediumSeries =
    makeSeriesCoefficients<kMediumSeriesOrder, kMediumAlphaOrder>();

template <class T>
struct ThinTerms {
  T alpha;
  T oneMinusPsi;
  T psiMinusZeta;
};

// The Horner steps of the series are fused multiply-adds (x * y + z rounded once), through
// `madd`, so that the scalar and the batch code give the same bits: the scalar's std::fma and the
// lanes' FMA instructions are both the correctly rounded value.
struct ScalarFma {
  [[gnu::always_inline]] double operator()(double x, double y, double z) const {
    return std::fma(x, y, z);
  }
};

template <class T, class Madd, class Coefficients = decltype(kSeries)>
[[gnu::always_inline]] inline T alphaSeries(T total, Madd madd, const Coefficients& k = kSeries) {
  // Horner from the highest coefficient itself (fma(0, T, x) would be x again).
  T sum = T{} + k.alpha[Coefficients::kAlpha];
#pragma GCC unroll 16
  for (int n = Coefficients::kAlpha - 1; n >= 1; --n) sum = madd(sum, total, T{} + k.alpha[n]);
  return sum * total;
}

template <class T, class Madd, class Coefficients = decltype(kSeries)>
[[gnu::always_inline]] inline T oneMinusPsiSeries(T total, T c, Madd madd,
                                                  const Coefficients& coefficients = kSeries) {
  // Inner Horner in T per power of c (independent chains), outer Horner in c.
  constexpr int order = Coefficients::kOrder;
  std::array<T, order + 1> q{};
#pragma GCC unroll 16
  for (int k = 0; k <= order; ++k) {
    T inner = T{} + coefficients.s[k][order - k];
#pragma GCC unroll 16
    for (int j = order - k - 1; j >= 0; --j) inner = madd(inner, total, T{} + coefficients.s[k][j]);
    q[k] = inner;
  }
  T sum = q[order];
#pragma GCC unroll 16
  for (int k = order - 1; k >= 0; --k) sum = madd(sum, c, q[k]);
  return sum;
}

// alpha, 1 - Psi and Psi - zeta of a piece with 0 < total < kMediumSeriesDepth and
// c = (b - a) / 2.
[[gnu::always_inline]] inline ThinTerms<double> thinTerms(double total, double c) {
  ThinTerms<double> r{};
  if (total < kLowSeriesDepth) {
    r.alpha = alphaSeries(total, ScalarFma{}, kLowSeries);
    r.oneMinusPsi = oneMinusPsiSeries(total, c, ScalarFma{}, kLowSeries);
  } else if (total < kSeriesDepth) {
    r.alpha = alphaSeries(total, ScalarFma{});
    r.oneMinusPsi = oneMinusPsiSeries(total, c, ScalarFma{});
  } else {
    r.alpha = alphaSeries(total, ScalarFma{}, kMediumSeries);
    r.oneMinusPsi = oneMinusPsiSeries(total, c, ScalarFma{}, kMediumSeries);
  }
  // Psi - zeta = (1 - zeta) - (1 - Psi): both are about T and T/2, so nothing cancels.
  r.psiMinusZeta = std::max(0.0, r.alpha - r.oneMinusPsi);
  return r;
}

}  // namespace vf::detail
