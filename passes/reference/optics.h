#pragma once
// The reference's own optics (passes/reference/README.md "Definition"): transfer-function
// evaluation from the nodes and the emission-absorption integral by adaptive Gauss-Kronrod in long
// double. Nothing here uses engine/integrators, so the reference can judge the integrators.
#include <array>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/transfer_function.h"

namespace vf::detail {

// Piecewise-linear color and opacity from the scene's nodes, clamped outside the end nodes.
class ReferenceTransfer {
 public:
  explicit ReferenceTransfer(const TransferFunction& tf);
  glm::dvec3 color(double scalar) const;
  double opacity(double scalar) const;
  double unitDistance() const { return unitDistance_; }
  // Every node scalar of either function, sorted and unique: color and opacity are linear in the
  // scalar between two consecutive ones.
  const std::vector<double>& breakpoints() const { return breakpoints_; }
  // Largest opacity over the scalar range [lo, hi].
  double maxOpacity(double lo, double hi) const;
  // The scalars strictly between two opacity nodes where the opacity crosses level, sorted.
  std::vector<double> opacityCrossings(double level) const;

 private:
  std::vector<double> colorScalars_, opacityScalars_, opacities_;
  std::vector<glm::dvec3> colors_;
  std::vector<double> breakpoints_;
  double unitDistance_ = 1.0;
};

// Light gathered along a ray front to back: rgb emitted so far and the transmittance left.
struct RayLight {
  long double r = 0, g = 0, b = 0;
  long double transmittance = 1;
};

// Optical depth beyond which the rest of an interval is not integrated: exp(-45) = 2.9e-20 of the
// light is left, far below float resolution.
inline constexpr double kOpaqueDepth = 45.0;

// One interval of lengthWorld > 0 on which the extinction is linear (tau0 at the front, tau1 at
// the back, per world unit) and the emission (color times extinction, summed over the media
// present) is quadratic, given at the front, the middle and the back. Adds its light behind what
// light already holds.
void addPolynomialInterval(double lengthWorld, double tau0, double tau1,
                           const glm::dvec3& emitFront, const glm::dvec3& emitMiddle,
                           const glm::dvec3& emitBack, RayLight& light);

// The 15-point Gauss-Kronrod rule.
struct KronrodRule {
  static constexpr int kPoints = 15;
  // Abscissae on [-1, 1] (the positive half and 0) and weights, QUADPACK's qk15.
  static constexpr std::array<long double, 8> kNodes = {
      0.991455371120812639206854697526329L, 0.949107912342758524526189684047851L,
      0.864864423359769072789712788640926L, 0.741531185599394439863864773280788L,
      0.586087235467691130294144845693013L, 0.405845151377397166906606412076961L,
      0.207784955007898467600689403773245L, 0.0L};
  static constexpr std::array<long double, 8> kKronrodWeights = {
      0.022935322010529224963732008058970L, 0.063092092629978553290700663189204L,
      0.104790010322250183839876322541518L, 0.140653259715525918745189590510238L,
      0.169004726639267902826583426598550L, 0.190350578064785409913256402421014L,
      0.204432940075298892414161999234649L, 0.209482141084727828012999174891714L};
  // The embedded 7-point Gauss rule at nodes 1, 3, 5 and 7.
  static constexpr std::array<long double, 4> kGaussWeights = {
      0.129484966168869693270611432679082L, 0.279705391489276667901467771423780L,
      0.381830050505118944950369775488975L, 0.417959183673469387755102040816327L};
};

// Adaptive Gauss-Kronrod over [a, b] of a vector integrand f(x, value[N]), bisecting until the
// Kronrod and Gauss estimates of every channel agree within tolerance (halved with each split);
// adds the integral to out.
template <int N, class F>
void integrateAdaptive(const F& f, long double a, long double b, long double tolerance,
                       long double* out, int depth = 0) {
  using Rule = KronrodRule;
  const long double half = 0.5L * (b - a);
  const long double centre = 0.5L * (a + b);
  long double kronrod[N] = {}, gauss[N] = {};
  long double value[N];
  f(centre, value);
  for (int c = 0; c < N; ++c) {
    kronrod[c] = Rule::kKronrodWeights[7] * value[c];
    gauss[c] = Rule::kGaussWeights[3] * value[c];
  }
  for (int k = 0; k < 7; ++k) {
    long double left[N], right[N];
    f(centre - half * Rule::kNodes[k], left);
    f(centre + half * Rule::kNodes[k], right);
    for (int c = 0; c < N; ++c) {
      kronrod[c] += Rule::kKronrodWeights[k] * (left[c] + right[c]);
      if (k % 2 == 1) gauss[c] += Rule::kGaussWeights[k / 2] * (left[c] + right[c]);
    }
  }
  long double error = 0;
  for (int c = 0; c < N; ++c) {
    const long double d = (kronrod[c] - gauss[c]) * half;
    error = d < 0 ? (error > -d ? error : -d) : (error > d ? error : d);
  }
  // Depth 40 halves the interval to 1e-12 of its length: far below any feature of a piecewise-
  // polynomial integrand that the caller has already split at its kinks.
  if (error <= tolerance || depth >= 40) {
    for (int c = 0; c < N; ++c) out[c] += kronrod[c] * half;
    return;
  }
  // Never below 1e-18: long double rounding would fail every split beyond and grow a full tree.
  const long double halfTolerance = 0.5L * tolerance > 1e-18L ? 0.5L * tolerance : 1e-18L;
  integrateAdaptive<N>(f, a, centre, halfTolerance, out, depth + 1);
  integrateAdaptive<N>(f, centre, b, halfTolerance, out, depth + 1);
}

}  // namespace vf::detail
