#include <algorithm>
#include <limits>

#include <glm/geometric.hpp>

#include "engine/error.h"
#include "engine/stats.h"
#include "passes/raycast/raycast_passes.h"

namespace vf::detail {

std::unique_ptr<RaycastScene> setupRaycastScene(const SceneData& data, BvhQuality bvhQuality,
                                                const IntegratorOptions& integrator,
                                                RunStats& setupStats) {
  if (data.mesh == nullptr || data.topology == nullptr || data.scalars == nullptr) {
    throw UsageError("method 'raycast' needs a mesh with its topology and a scalar field");
  }
  if (data.scalars->values.size() != data.mesh->vertexCount()) {
    throw DataError("field '" + data.scalars->name + "' has " +
                    std::to_string(data.scalars->values.size()) + " values for " +
                    std::to_string(data.mesh->vertexCount()) + " vertices");
  }
  const Stopwatch watch;
  auto scene = std::make_unique<RaycastScene>();
  scene->mesh = data.mesh;
  scene->topology = data.topology;
  scene->scalars = data.scalars->values.data();

  constexpr double kInf = std::numeric_limits<double>::infinity();
  Bounds3 bounds{glm::dvec3(kInf), glm::dvec3(-kInf)};
  for (const glm::vec3& p : data.mesh->positions) {
    bounds.lo = glm::min(bounds.lo, glm::dvec3(p));
    bounds.hi = glm::max(bounds.hi, glm::dvec3(p));
  }
  if (data.mesh->positions.empty()) bounds = Bounds3{};
  scene->bounds = bounds;
  scene->extent = glm::length(bounds.hi - bounds.lo);

  const MeshTopology& topology = *data.topology;
  const std::vector<float>& scalars = data.scalars->values;
  scene->faceRecords.resize(topology.faces.size());
  for (std::size_t f = 0; f < topology.faces.size(); ++f) {
    const TriFace& face = topology.faces[f];
    scene->faceRecords[f] =
        FaceRecord{topology.faceCells[f], {scalars[face[0]], scalars[face[1]], scalars[face[2]]}};
  }

  scene->faces =
      std::make_unique<EmbreeFaceScene>(scene->device, *data.mesh, *data.topology, bvhQuality);
  scene->integrator = makeIntegrator(data.transferFunction, integrator);

  setupStats.add("raycast_setup", watch.seconds());
  setupStats.add("embree_build", scene->faces->buildSeconds());
  setupStats.count("embree_scene_bytes", static_cast<int64_t>(scene->faces->bytes()));
  setupStats.count("faces", static_cast<int64_t>(scene->faces->faceCount()));
  return scene;
}

}  // namespace vf::detail
