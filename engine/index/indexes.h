#pragma once
// Constructors of the spatial index kinds; only index_factory.cpp calls them.
#include <memory>

#include "engine/spatial_index.h"

namespace vf {

std::unique_ptr<SpatialIndex> makeOctreeIndex(const TetMesh& mesh, const MeshTopology& topology,
                                              const OctreeOptions& options);
std::unique_ptr<SpatialIndex> makeBvhIndex(const TetMesh& mesh, const MeshTopology& topology,
                                           BvhQuality quality);
std::unique_ptr<SpatialIndex> makeBruteForceIndex(const TetMesh& mesh,
                                                  const MeshTopology& topology);

}  // namespace vf
