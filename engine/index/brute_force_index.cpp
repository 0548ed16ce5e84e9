// The `none` index: every face whose screen bounds (from face setup) overlap the tile. The
// brute-force baseline and the correctness oracle of the other indexes.
#include <algorithm>

#include "engine/index/indexes.h"

namespace vf {
namespace {

class BruteForceIndex final : public SpatialIndex {
 public:
  explicit BruteForceIndex(std::size_t faceCount) : faceCount_(faceCount) {}

  void query(const ShaftQuery& q, std::vector<int32_t>& faces) const override {
    faces.clear();
    const std::size_t n = std::min(faceCount_, q.faceScreenBounds.size());
    for (std::size_t f = 0; f < n; ++f) {
      const ScreenRect& r = q.faceScreenBounds[f];
      if (r.x0 < q.tile.x1 && q.tile.x0 < r.x1 && r.y0 < q.tile.y1 && q.tile.y0 < r.y1) {
        faces.push_back(static_cast<int32_t>(f));
      }
    }
  }

  IndexStats stats() const override {
    IndexStats s;
    s.kind = "none";
    return s;
  }

 private:
  std::size_t faceCount_;
};

}  // namespace

std::unique_ptr<SpatialIndex> makeBruteForceIndex(const TetMesh&, const MeshTopology& topology) {
  return std::make_unique<BruteForceIndex>(topology.faces.size());
}

}  // namespace vf
