// The reference's transfer-function evaluation and its integral over one interval of polynomial
// extinction and emission (optics.h).
#include "passes/reference/optics.h"

#include <algorithm>
#include <cmath>

namespace vf::detail {
namespace {

// Linear interpolation between the nodes around scalar, the end values outside them.
template <class Value>
Value interpolate(const std::vector<double>& scalars, const std::vector<Value>& values,
                  double scalar) {
  if (!(scalar > scalars.front())) return values.front();
  if (!(scalar < scalars.back())) return values.back();
  const auto above = std::upper_bound(scalars.begin(), scalars.end(), scalar);
  const std::size_t i = static_cast<std::size_t>(above - scalars.begin());
  const double w = (scalar - scalars[i - 1]) / (scalars[i] - scalars[i - 1]);
  return values[i - 1] + w * (values[i] - values[i - 1]);
}

// Tolerance of an interval's light, against the light entering it: far below float resolution.
constexpr long double kIntervalTolerance = 1e-14L;

}  // namespace

ReferenceTransfer::ReferenceTransfer(const TransferFunction& tf)
    : unitDistance_(tf.unitDistance()) {
  for (const ColorNode& n : tf.colorNodes()) {
    colorScalars_.push_back(n.scalar);
    colors_.push_back(n.rgb);
    breakpoints_.push_back(n.scalar);
  }
  for (const OpacityNode& n : tf.opacityNodes()) {
    opacityScalars_.push_back(n.scalar);
    opacities_.push_back(n.opacity);
    breakpoints_.push_back(n.scalar);
  }
  std::sort(breakpoints_.begin(), breakpoints_.end());
  breakpoints_.erase(std::unique(breakpoints_.begin(), breakpoints_.end()), breakpoints_.end());
}

glm::dvec3 ReferenceTransfer::color(double scalar) const {
  return interpolate(colorScalars_, colors_, scalar);
}

double ReferenceTransfer::opacity(double scalar) const {
  return interpolate(opacityScalars_, opacities_, scalar);
}

double ReferenceTransfer::maxOpacity(double lo, double hi) const {
  double best = std::max(opacity(lo), opacity(hi));
  for (std::size_t i = 0; i < opacityScalars_.size(); ++i) {
    if (opacityScalars_[i] > lo && opacityScalars_[i] < hi) best = std::max(best, opacities_[i]);
  }
  return best;
}

std::vector<double> ReferenceTransfer::opacityCrossings(double level) const {
  std::vector<double> out;
  for (std::size_t i = 1; i < opacityScalars_.size(); ++i) {
    const double a = opacities_[i - 1] - level;
    const double b = opacities_[i] - level;
    if ((a < 0.0 && b > 0.0) || (a > 0.0 && b < 0.0)) {
      out.push_back(opacityScalars_[i - 1] +
                    (opacityScalars_[i] - opacityScalars_[i - 1]) * (a / (a - b)));
    }
  }
  return out;
}

void addPolynomialInterval(double lengthWorld, double tau0, double tau1,
                           const glm::dvec3& emitFront, const glm::dvec3& emitMiddle,
                           const glm::dvec3& emitBack, RayLight& light) {
  if (!(lengthWorld > 0.0) || light.transmittance <= 0) return;
  const long double length = lengthWorld;
  const long double a = tau0;
  const long double slope = (static_cast<long double>(tau1) - tau0) / length;
  // Optical depth from the front: a u + slope u^2 / 2, exact for the linear extinction.
  const auto depth = [&](long double u) { return u * (a + 0.5L * slope * u); };
  const long double total = depth(length);
  // Only the stretch before the optical depth reaches kOpaqueDepth carries light (the stable root
  // of slope u^2 / 2 + a u = kOpaqueDepth).
  long double end = length;
  if (total > kOpaqueDepth) {
    const long double c = kOpaqueDepth;
    end = 2.0L * c / (a + std::sqrt(std::max(0.0L, a * a + 2.0L * slope * c)));
    end = std::min(end, length);
  }
  const bool emits =
      emitFront != glm::dvec3(0.0) || emitMiddle != glm::dvec3(0.0) || emitBack != glm::dvec3(0.0);
  if (emits && end > 0) {
    // The quadratic emission through its three values (Lagrange basis in x = u / length).
    const long double e0[3] = {emitFront.r, emitFront.g, emitFront.b};
    const long double em[3] = {emitMiddle.r, emitMiddle.g, emitMiddle.b};
    const long double e1[3] = {emitBack.r, emitBack.g, emitBack.b};
    const auto integrand = [&](long double u, long double* value) {
      const long double x = u / length;
      const long double l0 = (2.0L * x - 1.0L) * (x - 1.0L);
      const long double lm = 4.0L * x * (1.0L - x);
      const long double l1 = x * (2.0L * x - 1.0L);
      const long double transmitted = std::exp(-depth(u));
      for (int c = 0; c < 3; ++c) value[c] = (l0 * e0[c] + lm * em[c] + l1 * e1[c]) * transmitted;
    };
    long double sum[3] = {0, 0, 0};
    integrateAdaptive<3>(integrand, 0.0L, end, kIntervalTolerance, sum);
    light.r += light.transmittance * sum[0];
    light.g += light.transmittance * sum[1];
    light.b += light.transmittance * sum[2];
  }
  light.transmittance *= std::exp(-total);
}

}  // namespace vf::detail
