#pragma once
// View-independent spatial indexes over mesh faces, queried per tile with the tile's shaft.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "engine/camera.h"
#include "engine/mesh.h"
#include "engine/render_options.h"

namespace vf {

// A screen rectangle in pixels, half open: [x0, x1) x [y0, y1).
struct ScreenRect {
  float x0, y0, x1, y1;
  bool empty() const { return !(x0 < x1 && y0 < y1); }
};

// What a query may use: the frame's view and each face's screen bounds from face setup (an
// empty rect marks a face culled for this frame).
struct ShaftQuery {
  const View& view;
  ScreenRect tile;
  std::span<const ScreenRect> faceScreenBounds;
};

struct IndexStats {
  std::string kind;
  double buildSeconds = 0;
  std::size_t bytes = 0;
  int depth = 0;
  std::size_t nodes = 0;
  std::size_t leaves = 0;
  double facesPerLeaf = 0;
};

// Returns, for a tile, a superset of the faces whose projection touches the tile, without
// duplicates, in ascending face id. Immutable after build; query is thread safe given
// per-thread scratch.
class SpatialIndex {
 public:
  virtual ~SpatialIndex() = default;
  virtual void query(const ShaftQuery& query, std::vector<int32_t>& faces) const = 0;
  virtual IndexStats stats() const = 0;
};

// The one factory for spatial indexes (octree, bvh, none).
std::unique_ptr<SpatialIndex> makeSpatialIndex(const TetMesh& mesh, const MeshTopology& topology,
                                               const IndexOptions& options);

}  // namespace vf
