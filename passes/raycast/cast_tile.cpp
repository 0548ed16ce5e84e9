#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "passes/raycast/raycast_passes.h"

namespace vf::detail {
namespace {

// The float ray starts this far (relative to the mesh size) outside the mesh box, so that a face
// lying on the box (a box mesh's boundary) is never at or behind the rounded float origin.
constexpr double kBoxPadRelative = 1e-3;
// Rounding of t for hits computed in float against a mesh of this extent, with a wide margin:
// float carries 2^-24 ~ 6e-8 relative, and t is measured from a point near the mesh.
constexpr double kTieToleranceRelative = 1e-5;
// Spans of at most this length (relative to the mesh size) make a ray irregular (integrateSpans):
// a cell whose hits are all at one point (one side of a stretch along a face) has a span of zero
// length up to the rounding of t (a few 1e-8 of the mesh size here). Sliver cells and corners
// clipped near silhouettes give legitimately short spans (0.2% of the rays on SPX, 4% on SPX
// subdivided twice); those pay only for a look at their short cells' faces (mayRunInAFace).
constexpr double kIrregularRelative = 1e-6;

// The ray's depth interval inside the box, or false when it misses.
bool clipToBox(const Ray& ray, const Bounds3& box, double& tEnter, double& tExit) {
  for (int axis = 0; axis < 3; ++axis) {
    const double o = ray.origin[axis];
    const double d = ray.direction[axis];
    if (d == 0.0) {
      if (o < box.lo[axis] || o > box.hi[axis]) return false;
      continue;
    }
    double a = (box.lo[axis] - o) / d;
    double b = (box.hi[axis] - o) / d;
    if (a > b) std::swap(a, b);
    tEnter = std::max(tEnter, a);
    tExit = std::min(tExit, b);
  }
  return tEnter <= tExit;
}

bool insideBox(const glm::dvec3& p, const Bounds3& box) {
  return p.x >= box.lo.x && p.y >= box.lo.y && p.z >= box.lo.z && p.x <= box.hi.x &&
         p.y <= box.hi.y && p.z <= box.hi.z;
}

// Whether the face's plane is parallel to the ray within kCoplanarSine (a face of no area too).
bool edgeOnToRay(const TetMesh& mesh, const TriFace& face, const glm::dvec3& direction) {
  const glm::dvec3 a(mesh.positions[face[0]]);
  const glm::dvec3 n =
      glm::cross(glm::dvec3(mesh.positions[face[1]]) - a, glm::dvec3(mesh.positions[face[2]]) - a);
  return !(std::abs(glm::dot(n, direction)) >=
           kCoplanarSine * glm::length(n) * glm::length(direction));
}

// Whether spans overlap, or a span of at most irregularLength belongs to a cell with a face
// edge-on to the ray: only then can dropping edge-on hits and joining spans change the ray (the
// other short spans are sliver cells and corners clipped near silhouettes).
bool mayRunInAFace(const RaycastScene& scene, const std::vector<CellSpan>& spans,
                   const glm::dvec3& direction, double startT, double irregularLength) {
  double covered = startT;
  for (const CellSpan& span : spans) {
    if (span.tFront < covered - irregularLength) return true;
    covered = std::max(covered, span.tBack);
    if (span.tBack - span.tFront > irregularLength) continue;
    for (const int32_t face : scene.topology->cellFaces[span.cell]) {
      if (edgeOnToRay(*scene.mesh, scene.topology->faces[face], direction)) return true;
    }
  }
  return false;
}

struct PixelRay {
  int column, row;
  Ray ray;
  double tStart;  // depth of the float ray's origin
};

}  // namespace

void castTile(const RaycastScene& scene, const View& view, PixelRect tile, double stopAlpha,
              Image& image, RaycastScratch& scratch, RaycastCounts& counts) {
  const FaceRecord* faceRecords = scene.faceRecords.data();
  const double pad = kBoxPadRelative * scene.extent;
  const Bounds3 padded{scene.bounds.lo - pad, scene.bounds.hi + pad};
  const double tieTolerance = kTieToleranceRelative * scene.extent;
  const double planeTolerance = kCoplanarSine * scene.extent;
  const double irregularLength = kIrregularRelative * scene.extent;
  const double nearDepth = view.nearDepth();
  scratch.faceHits.resize(EmbreeFaceScene::kMaxPacketRays);

  std::array<PixelRay, EmbreeFaceScene::kMaxPacketRays> pixels;
  std::array<FaceRay, EmbreeFaceScene::kMaxPacketRays> rays;
  for (int by = tile.y0; by < tile.y1; by += kBlockSidePx) {
    for (int bx = tile.x0; bx < tile.x1; bx += kBlockSidePx) {
      std::size_t count = 0;
      for (int row = by; row < std::min(by + kBlockSidePx, tile.y1); ++row) {
        for (int column = bx; column < std::min(bx + kBlockSidePx, tile.x1); ++column) {
          image.at(column, row) = glm::vec4(0.0f);
          const Ray ray = view.pixelRay(column, row);
          double tEnter = nearDepth;
          double tExit = std::numeric_limits<double>::infinity();
          if (scene.extent <= 0.0 || !clipToBox(ray, padded, tEnter, tExit)) continue;
          pixels[count] = PixelRay{column, row, ray, tEnter};
          rays[count] = FaceRay{glm::vec3(ray.origin + tEnter * ray.direction),
                                glm::vec3(ray.direction), 0.0f, static_cast<float>(tExit - tEnter)};
          ++count;
        }
      }
      if (count == 0) continue;
      scene.faces->allHits(std::span<const FaceRay>(rays.data(), count),
                           std::span<std::vector<FaceHit>>(scratch.faceHits.data(), count));
      counts.rays += static_cast<int64_t>(count);

      for (std::size_t k = 0; k < count; ++k) {
        const PixelRay& pixel = pixels[k];
        const std::vector<FaceHit>& faceHits = scratch.faceHits[k];
        counts.intersections += static_cast<int64_t>(faceHits.size());
        if (faceHits.empty()) continue;
        // Hits in depth order as HitPoints, optionally without the faces edge-on to the ray.
        const auto gatherHits = [&](bool dropEdgeOn) {
          scratch.hits.clear();
          for (const FaceHit& h : faceHits) {
            if (dropEdgeOn &&
                edgeOnToRay(*scene.mesh, scene.topology->faces[h.face], pixel.ray.direction)) {
              continue;
            }
            const FaceRecord& face = faceRecords[h.face];
            const double scalar =
                (1.0 - h.u - h.v) * face.scalars[0] + h.u * face.scalars[1] + h.v * face.scalars[2];
            scratch.hits.push_back(HitPoint{pixel.tStart + h.t, scalar, face.cells});
          }
        };
        gatherHits(false);
        buildCellSpans(scratch.hits, scratch.spanIndex, scratch.spans);
        const glm::dvec3 start = pixel.ray.origin + nearDepth * pixel.ray.direction;
        const bool startsInside = pixel.tStart == nearDepth && insideBox(start, scene.bounds);
        if (startsInside) {
          extendStartSpan(start, nearDepth, *scene.mesh, scene.scalars, tieTolerance,
                          scratch.spans);
        }
        const double lengthPerDepth = glm::length(pixel.ray.direction);
        glm::dvec4 rgba(0.0);
        bool irregular = false;
        int segments = integrateSpans(scratch.spans, nearDepth, lengthPerDepth, *scene.integrator,
                                      stopAlpha, rgba, irregularLength, &irregular);
        // Ties or a ray in a face's plane (see integrateSpans): rare, so only then are hits on
        // edge-on faces dropped and spans joined across faces holding the ray.
        if (irregular &&
            mayRunInAFace(scene, scratch.spans, pixel.ray.direction, nearDepth, irregularLength)) {
          gatherHits(true);
          buildCellSpans(scratch.hits, scratch.spanIndex, scratch.spans);
          joinCoplanarSpans(pixel.ray.origin, pixel.ray.direction, *scene.mesh, *scene.topology,
                            tieTolerance, planeTolerance, scene.extent, scratch.spanIndex,
                            scratch.coplanarCells, scratch.spans);
          if (startsInside) {
            extendStartSpan(start, nearDepth, *scene.mesh, scene.scalars, tieTolerance,
                            scratch.spans);
          }
          rgba = glm::dvec4(0.0);
          segments = integrateSpans(scratch.spans, nearDepth, lengthPerDepth, *scene.integrator,
                                    stopAlpha, rgba);
        }
        counts.segments += segments;
        image.at(pixel.column, pixel.row) = glm::vec4(rgba);
      }
    }
  }
}

}  // namespace vf::detail
