#include "engine/index/indexes.h"
#include "engine/spatial_index.h"

namespace vf {

std::unique_ptr<SpatialIndex> makeSpatialIndex(const TetMesh& mesh, const MeshTopology& topology,
                                               const IndexOptions& options) {
  switch (options.kind) {
    case IndexKind::Octree:
      return makeOctreeIndex(mesh, topology, options.octree);
    case IndexKind::Bvh:
      return makeBvhIndex(mesh, topology, options.bvhQuality);
    case IndexKind::None:
      return makeBruteForceIndex(mesh, topology);
  }
  return makeBruteForceIndex(mesh, topology);
}

}  // namespace vf
