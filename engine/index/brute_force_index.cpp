#include "engine/error.h"
#include "engine/index/indexes.h"

namespace vf {

std::unique_ptr<SpatialIndex> makeBruteForceIndex(const TetMesh&, const MeshTopology&) {
  throw UsageError("index 'brute_force' is not built yet");
}

}  // namespace vf
