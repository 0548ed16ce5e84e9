// The rare paths of the ray walk (ray_walk.h): growing the request buffers, and the cell a stuck
// walk goes on from.
#include "passes/zsweep/ray_walk.h"

#include <algorithm>

#include <glm/geometric.hpp>

namespace vf::detail {

void growRequests(SweepScratch& s) {
  const std::size_t size = std::max<std::size_t>(2 * kBatchSegments, 2 * s.requests.size());
  s.requests.resize(size);
  s.requestPixels.resize(size);
}

// The cell of the face of sweep item `item` that the pixel's ray crosses it from (the one on
// the eye's side of its plane), or -1 (outside) when that is no cell, the face is a
// pseudo-face, or the ray runs in its plane.
int32_t nearSideCell(const TileContext& ctx, const TileRect& tile, std::span<const SweepItem> order,
                     const SweepScratch& s, int32_t pixel, int32_t item) {
  if (item < 0) return -1;
  const auto& cells = s.itemCells[item];
  const int32_t face = order[item].face;
  if (cells[0] < 0 || static_cast<std::size_t>(face) >= ctx.setup.faceCount) return -1;
  const TriFace& tri = ctx.topology.faces[face];
  const glm::dvec3 p0(ctx.mesh.positions[tri[0]]);
  const glm::dvec3 normal = glm::cross(glm::dvec3(ctx.mesh.positions[tri[1]]) - p0,
                                       glm::dvec3(ctx.mesh.positions[tri[2]]) - p0);
  const int w = tile.width();
  const Ray ray = ctx.view.pixelRay(tile.x0 + pixel % w, tile.y0 + pixel / w);
  const double along = glm::dot(normal, ray.direction);
  if (along == 0.0) return -1;
  for (const int32_t cell : cells) {
    if (cell < 0) continue;
    for (const int32_t v : ctx.mesh.tets[cell]) {
      if (v == tri[0] || v == tri[1] || v == tri[2]) continue;
      const double side = glm::dot(normal, glm::dvec3(ctx.mesh.positions[v]) - p0);
      // The ray leaves the cell lying against its direction.
      if (side * along < 0.0) return cell;
    }
  }
  return -1;
}

}  // namespace vf::detail
