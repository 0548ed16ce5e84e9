#pragma once
// The Moreland-Angel integral Psi and the special functions it needs, in double precision.
//
// A piece of length D with extinction linear from tau_f to tau_b has optical depths a = D tau_f and
// b = D tau_b at its ends (in units of D). Then zeta = exp(-(a + b) / 2) and
// Psi = int_0^1 exp(-(a x + (b - a) x^2 / 2)) dx (Moreland and Angel 2004, eq. 5).

namespace vf::detail {

// The four quantities the emission-absorption integral of a piece needs. Each one is computed
// directly, so the small ones (1 - zeta, 1 - Psi, Psi - zeta for thin pieces) keep their relative
// accuracy instead of being differences of numbers near 1.
struct PsiTerms {
  double zeta = 1.0;          // transmittance exp(-(a + b) / 2)
  double alpha = 0.0;         // 1 - zeta
  double oneMinusPsi = 0.0;   // weight of the front color
  double psiMinusZeta = 0.0;  // weight of the back color
};

// a, b >= 0 (optical depths at the front and back end). Relative accuracy about 1e-12 for every
// input; +inf is treated as "opaque" and never produces NaN.
PsiTerms psiTerms(double a, double b);

// Scaled complementary error function exp(x^2) erfc(x) for x >= 0.
double erfcx(double x);
// Dawson's integral F(x) = exp(-x^2) int_0^x exp(t^2) dt for x >= 0.
double dawson(double x);

}  // namespace vf::detail
