#pragma once
// ZSWEEP over one part of a mesh that is split across ranks (distributed/ data mode): the part's
// cells are every cell that touches its box, and each pixel's ray counts only the stretch inside
// the box, [depth entering, depth leaving), so that the parts' images composited in the boxes'
// visibility order integrate the same segments as the whole mesh on one node.
#include <memory>

#include <glm/vec3.hpp>

#include "engine/bounds.h"
#include "engine/renderer.h"

namespace vf {

// A half-open axis-aligned box: x in [lo.x, hi.x), and so on; bounds may be infinite. Boxes of a
// k-d split that share a plane compute the ray's depth at it alike, so the stretches of a ray in
// the boxes tile it exactly.
struct PartBox {
  glm::dvec3 lo{0.0};
  glm::dvec3 hi{0.0};
};

struct MeshPart {
  PartBox box;
  // The whole mesh's bounds: the diagonal the transparent-cell test scales by, so that every part
  // leaves out the cells the whole mesh would.
  Bounds3 wholeBounds;
};

std::unique_ptr<Renderer> makeZSweepPartRenderer(const SceneData& data,
                                                 const RenderOptions& options, const MeshPart& part,
                                                 RunStats& setupStats);

}  // namespace vf
