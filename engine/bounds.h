#pragma once
// An axis-aligned box in world units: what a mesh or volume spans and a camera frames.
#include <glm/vec3.hpp>

namespace vf {

struct Bounds3 {
  glm::dvec3 lo{0.0};
  glm::dvec3 hi{0.0};
};

}  // namespace vf
