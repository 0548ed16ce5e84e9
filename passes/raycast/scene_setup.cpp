#include <algorithm>
#include <limits>

#include <glm/geometric.hpp>

#include "engine/error.h"
#include "engine/mesh_quality.h"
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
  // The walk follows one cell at a time from face to face, so where cells overlap it integrates
  // the overlap once or drops it, while the defined result (README "Overlapping cells") counts
  // every cell's chord. `volflow info`'s overlap measure decides, on a coarser lattice (64 x 64
  // rays instead of 512 x 512: the cost is rays x boundary faces crossed, and a refusal only has
  // to see an overlap some lattice ray crosses; smaller ones pass unnoticed).
  constexpr int kOverlapRays = 1 << 12;
  MeshQualityOptions qualityOptions;
  qualityOptions.overlapRays = kOverlapRays;
  const Stopwatch overlapWatch;
  const MeshQuality quality = analyzeMeshQuality(*data.mesh, *data.topology, qualityOptions);
  setupStats.add("overlap_check", overlapWatch.seconds());
  if (quality.overlapVolume > quality.overlapTolerance) {
    throw DataError("method 'raycast': cells overlap (a volume of " +
                    std::to_string(quality.overlapVolume) +
                    " is covered more than once; `volflow info` measures it), and the ray caster "
                    "walks one cell at a time; render this mesh with --method zsweep or "
                    "--method reference, which count every cell's chord");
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
