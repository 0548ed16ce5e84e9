#pragma once
// Piecewise-linear color and opacity transfer functions, clamped outside their end nodes.
#include <string>
#include <vector>

#include <glm/vec3.hpp>

namespace vf {

struct ColorNode {
  double scalar;
  glm::dvec3 rgb;
};

struct OpacityNode {
  double scalar;
  double opacity;
};

// For meshes the opacity is an extinction coefficient per unit_distance (tau = a / d); for volumes
// it is the opacity of a slab of thickness unit_distance (docs/design.md "Optical model").
class TransferFunction {
 public:
  TransferFunction() = default;
  // Throws DataError naming the key (in sourceName) when nodes are empty, unsorted, negative,
  // non-finite, or unit_distance <= 0.
  TransferFunction(std::vector<ColorNode> color, std::vector<OpacityNode> opacity,
                   double unitDistance, const std::string& sourceName = "transfer_function");

  glm::dvec3 color(double scalar) const;
  double opacity(double scalar) const;
  // Extinction per world unit for meshes: opacity(scalar) / unitDistance.
  double extinction(double scalar) const { return opacity(scalar) / unitDistance_; }
  double unitDistance() const { return unitDistance_; }
  const std::vector<ColorNode>& colorNodes() const { return color_; }
  const std::vector<OpacityNode>& opacityNodes() const { return opacity_; }
  // Sorted, unique scalars of every node of either function.
  const std::vector<double>& breakpoints() const { return breakpoints_; }
  // Largest opacity over [lo, hi] (0 means the range is invisible).
  double maxOpacity(double lo, double hi) const;

  // A grey-to-warm default over [lo, hi], used by the built-in scene and `frame` defaults.
  static TransferFunction makeDefault(double lo, double hi, double unitDistance);

 private:
  std::vector<ColorNode> color_;
  std::vector<OpacityNode> opacity_;
  double unitDistance_ = 1.0;
  std::vector<double> breakpoints_;
};

}  // namespace vf
