// The `bvh` index: Embree's rtcBuildBVH over the faces' bounding boxes (engine/embree.cpp), then
// per tile a traversal that keeps a node when its box may reach the tile's shaft.
//
// The shaft of a tile is the set of points at view depth >= nearDepth that project into the
// tile: the intersection of five half-spaces (four through the tile's edge rays, one for the near
// plane). A box is dropped only when it lies wholly outside one of them, so no point of it can
// project into the tile; boxes crossing the near plane or the eye plane need no special case.
// Every point of a face lies in some leaf box listing the face, hence the superset.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>

#include <glm/geometric.hpp>

#include "engine/embree.h"
#include "engine/index/face_set.h"
#include "engine/index/indexes.h"
#include "engine/stats.h"
#include "engine/threads.h"

namespace vf {
namespace {

using detail::FaceSet;

// The tile is widened by this many pixels before its shaft is formed, to absorb rounding in the
// projection of the faces (as the octree's rectangle margin).
constexpr double kTileMarginPx = 1.0;
// A box counts as inside a plane when it misses it by less than this fraction of the magnitude
// of the terms summed, so that rounding in the plane test never drops a box touching the shaft.
constexpr double kPlaneSlack = 1e-12;

struct Plane {
  glm::dvec3 normal;
  double offset;  // inside: dot(normal, p) + offset >= 0
};

// The five half-spaces of a tile's shaft.
struct Shaft {
  std::array<Plane, 5> planes;

  Shaft(const View& view, const ScreenRect& tile) {
    const double x0 = tile.x0 - kTileMarginPx, x1 = tile.x1 + kTileMarginPx;
    const double y0 = tile.y0 - kTileMarginPx, y1 = tile.y1 + kTileMarginPx;
    const Ray centre = view.rayAt(0.5 * (x0 + x1), 0.5 * (y0 + y1));
    const glm::dvec3 inside = centre.origin + centre.direction;
    const Ray r00 = view.rayAt(x0, y0), r10 = view.rayAt(x1, y0);
    const Ray r01 = view.rayAt(x0, y1), r11 = view.rayAt(x1, y1);
    planes[0] = sidePlane(r00, r01, inside);
    planes[1] = sidePlane(r10, r11, inside);
    planes[2] = sidePlane(r00, r10, inside);
    planes[3] = sidePlane(r01, r11, inside);
    planes[4] = Plane{view.forward(), -glm::dot(view.forward(), view.eye()) - view.nearDepth()};
  }

  // The plane holding two rays of one tile edge (coplanar: they share the eye, or their
  // direction), facing the shaft's inside. A plane too degenerate to orient keeps everything.
  static Plane sidePlane(const Ray& a, const Ray& b, const glm::dvec3& inside) {
    Plane p{glm::cross(a.direction, b.origin + b.direction - a.origin), 0.0};
    p.offset = -glm::dot(p.normal, a.origin);
    const double side = glm::dot(p.normal, inside) + p.offset;
    if (side < 0.0) {
      p.normal = -p.normal;
      p.offset = -p.offset;
    } else if (!(side > 0.0)) {
      p = Plane{glm::dvec3(0.0), 0.0};
    }
    return p;
  }

  bool mayMeet(const FaceBvh::Node& node) const {
    for (const Plane& p : planes) {
      // The box corner farthest along the normal.
      const double x = p.normal.x >= 0.0 ? node.hi.x : node.lo.x;
      const double y = p.normal.y >= 0.0 ? node.hi.y : node.lo.y;
      const double z = p.normal.z >= 0.0 ? node.hi.z : node.lo.z;
      const double tx = p.normal.x * x, ty = p.normal.y * y, tz = p.normal.z * z;
      const double value = tx + ty + tz + p.offset;
      if (value < 0.0 && -value > kPlaneSlack * (std::fabs(tx) + std::fabs(ty) + std::fabs(tz) +
                                                 std::fabs(p.offset))) {
        return false;
      }
    }
    return true;
  }
};

struct Scratch {
  FaceSet faces;  // empty between queries
  std::vector<int32_t> stack;
};

class BvhIndex final : public SpatialIndex {
 public:
  BvhIndex(const TetMesh& mesh, const MeshTopology& topology, BvhQuality quality)
      : faceCount_(topology.faces.size()) {
    const Stopwatch watch;
    const EmbreeDevice device;
    FaceBvhOptions options;
    options.quality = quality;
    bvh_ = buildFaceBvh(device, mesh, topology, options);
    buildSeconds_ = watch.seconds();
  }

  void query(const ShaftQuery& q, std::vector<int32_t>& faces) const override {
    faces.clear();
    if (bvh_.nodes.empty()) return;
    const Shaft shaft(q.view, q.tile);
    Scratch& scratch = scratch_.local();
    FaceSet& found = scratch.faces;
    found.prepare(faceCount_);
    std::vector<int32_t>& stack = scratch.stack;
    stack.clear();
    stack.push_back(0);
    while (!stack.empty()) {
      const FaceBvh::Node& node = bvh_.nodes[stack.back()];
      stack.pop_back();
      if (!shaft.mayMeet(node)) continue;
      if (!node.leaf) {
        for (int32_t c = 0; c < int32_t{node.count}; ++c) stack.push_back(node.first + c);
        continue;
      }
      for (int32_t k = node.first; k < node.first + node.count; ++k) found.insert(bvh_.faces[k]);
    }
    found.drainInto(faces);
  }

  IndexStats stats() const override {
    IndexStats s;
    s.kind = "bvh";
    s.buildSeconds = buildSeconds_;
    s.bytes =
        bvh_.nodes.capacity() * sizeof(FaceBvh::Node) + bvh_.faces.capacity() * sizeof(int32_t);
    s.depth = bvh_.depth;
    s.nodes = bvh_.nodes.size();
    s.leaves = bvh_.leaves;
    s.facesPerLeaf = s.leaves == 0
                         ? 0.0
                         : static_cast<double>(bvh_.faces.size()) / static_cast<double>(s.leaves);
    return s;
  }

 private:
  std::size_t faceCount_;
  FaceBvh bvh_;
  double buildSeconds_ = 0;
  mutable PerThread<Scratch> scratch_;
};

}  // namespace

std::unique_ptr<SpatialIndex> makeBvhIndex(const TetMesh& mesh, const MeshTopology& topology,
                                           BvhQuality quality) {
  return std::make_unique<BvhIndex>(mesh, topology, quality);
}

}  // namespace vf
