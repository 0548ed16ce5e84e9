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

// Below this total depth 1 - Psi is its series in T and c with kSeriesOrder moments, and alpha
// its Taylor polynomial: no transcendental function, for the thin pieces that most segments are.
// Since 0 <= p <= T < 1 the moments are below T^n and the series alternates with decreasing
// terms, and 1 - Psi >= T / 4 (T <= 1/2), so the relative error of N moments is below
// 4 T^N / (N + 1)!: with 8 moments below kSeriesDepth under 1.2e-13, with 14 moments below
// kMediumSeriesDepth under 2e-16.
inline constexpr double kSeriesDepth = 0.1;
inline constexpr int kSeriesOrder = 8;
inline constexpr double kMediumSeriesDepth = 0.5;
inline constexpr int kMediumSeriesOrder = 14;
// Below this total depth four moments suffice (relative error <= T^4 / 40 < 3e-14).
inline constexpr double kShortSeriesDepth = 1e-3;
inline constexpr double kInv3 = 1.0 / 3.0;
inline constexpr double kInv6 = 1.0 / 6.0;
inline constexpr double kInv15 = 1.0 / 15.0;
inline constexpr double kInv24 = 1.0 / 24.0;
inline constexpr double kInv30 = 1.0 / 30.0;
inline constexpr double kInv35 = 1.0 / 35.0;
inline constexpr double kInv70 = 1.0 / 70.0;
inline constexpr double kInv140 = 1.0 / 140.0;
inline constexpr double kInv630 = 1.0 / 630.0;
// Taylor terms of alpha = 1 - e^-T kept: the first dropped one, T^11 / 11!, is below 3e-18 T
// (T < 0.1); T^17 / 17! below 2e-20 T (T < 0.5).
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

inline constexpr auto kSeries = makeSeriesCoefficients<kSeriesOrder, kAlphaOrder>();
inline constexpr auto kMediumSeries =
    makeSeriesCoefficients<kMediumSeriesOrder, kMediumAlphaOrder>();

template <class T>
struct ThinTerms {
  T alpha;
  T oneMinusPsi;
  T psiMinusZeta;
};

// Five Taylor terms of 1 - e^-T (T < kShortSeriesDepth): the first dropped one is below 2e-18 T.
template <class T>
[[gnu::always_inline]] inline T alphaShort(T total) {
  return total * (1.0 - total * (0.5 - total * (kInv6 - total * (kInv24 - total / 120.0))));
}

// The Horner steps of the long series are fused multiply-adds (x * y + z rounded once), through
// `madd`, so that the scalar and the batch code give the same bits: the scalar's std::fma and the
// lanes' FMA instructions are both the correctly rounded value.
struct ScalarFma {
  [[gnu::always_inline]] double operator()(double x, double y, double z) const {
    return std::fma(x, y, z);
  }
};

template <class T, class Madd, class Coefficients = decltype(kSeries)>
[[gnu::always_inline]] inline T alphaSeries(T total, Madd madd, const Coefficients& k = kSeries) {
  T sum{};
#pragma GCC unroll 16
  for (int n = Coefficients::kAlpha; n >= 1; --n) sum = madd(sum, total, T{} + k.alpha[n]);
  return sum * total;
}

// The first four moments of the series (relative error <= T^4 / 40 < 3e-14), with products
// by rounded reciprocals instead of divisions (one rounding more per term).
template <class T>
[[gnu::always_inline]] inline T oneMinusPsiShort(T total, T c) {
  const T t2 = total * total;
  const T c2 = c * c;
  const T p1 = 0.5 * total - kInv6 * c;
  const T p2 = kInv3 * t2 - kInv6 * total * c + kInv30 * c2;
  const T p3 = 0.25 * t2 * total - 0.15 * t2 * c + 0.05 * total * c2 - kInv140 * c2 * c;
  const T p4 = 0.2 * t2 * t2 - 2.0 * kInv15 * t2 * total * c + 2.0 * kInv35 * t2 * c2 -
               kInv70 * total * c2 * c + kInv630 * c2 * c2;
  return p1 - 0.5 * p2 + kInv6 * p3 - kInv24 * p4;
}

template <class T, class Madd, class Coefficients = decltype(kSeries)>
[[gnu::always_inline]] inline T oneMinusPsiSeries(T total, T c, Madd madd,
                                                  const Coefficients& coefficients = kSeries) {
  // Inner Horner in T per power of c (independent chains), outer Horner in c.
  constexpr int order = Coefficients::kOrder;
  std::array<T, order + 1> q{};
#pragma GCC unroll 16
  for (int k = 0; k <= order; ++k) {
    T inner{};
#pragma GCC unroll 16
    for (int j = order - k; j >= 0; --j) inner = madd(inner, total, T{} + coefficients.s[k][j]);
    q[k] = inner;
  }
  T sum{};
#pragma GCC unroll 16
  for (int k = order; k >= 0; --k) sum = madd(sum, c, q[k]);
  return sum;
}

// alpha, 1 - Psi and Psi - zeta of a piece with 0 < total < kMediumSeriesDepth and
// c = (b - a) / 2.
[[gnu::always_inline]] inline ThinTerms<double> thinTerms(double total, double c) {
  ThinTerms<double> r{};
  if (total < kShortSeriesDepth) {
    r.alpha = alphaShort(total);
    r.oneMinusPsi = oneMinusPsiShort(total, c);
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
