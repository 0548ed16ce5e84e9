#include "engine/error.h"
#include "engine/index/indexes.h"

namespace vf {

std::unique_ptr<SpatialIndex> makeOctreeIndex(const TetMesh&, const MeshTopology&, const OctreeOptions&) {
  throw UsageError("index 'octree' is not built yet");
}

}  // namespace vf
