#include "engine/error.h"
#include "engine/index/indexes.h"

namespace vf {

std::unique_ptr<SpatialIndex> makeBvhIndex(const TetMesh&, const MeshTopology&, BvhQuality) {
  throw UsageError("index 'bvh' is not built yet");
}

}  // namespace vf
