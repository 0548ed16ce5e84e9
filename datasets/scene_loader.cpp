#include "datasets/scene_loader.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <tuple>
#include <vector>

#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "datasets/volume_io.h"
#include "engine/error.h"
#include "engine/memory_budget.h"

namespace vf {
namespace {

// The default transfer function's unit distance as a fraction of the bounding-box diagonal: a
// ray crossing the whole data set sees an optical depth of about 25 at the densest value and
// about 1 at the faintest, so high values read as nearly solid while the low and middle values
// stay translucent (chosen by eye on the built-in scene; a tenth of the diagonal looked washed
// out).
constexpr double kDefaultUnitDistanceFraction = 0.04;

double defaultUnitDistance(const Bounds3& bounds) {
  const double diagonal = glm::length(bounds.hi - bounds.lo);
  return diagonal > 0.0 && std::isfinite(diagonal) ? kDefaultUnitDistanceFraction * diagonal : 1.0;
}

// The range of the values that are not NaN (NaN does not order, so a minmax over it would depend
// on where it lies; a volume read in parts on several ranks must get the same range).
std::pair<double, double> valueRange(const std::vector<float>& values) {
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (const float v : values) {
    if (std::isnan(v)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (!(lo <= hi)) return {0.0, 1.0};
  return {lo, hi};
}

// A reader holds at least the file's bytes at some point (whole-file reads, or the data range
// before decoding), so a file larger than the limit is refused before it is read.
void checkFileFitsBudget(const std::filesystem::path& path, std::size_t maxBytes) {
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  if (!error) checkMemoryBudget(static_cast<std::size_t>(size), maxBytes, path.string());
}

}  // namespace

TransferFunction sceneTransferFunction(const Scene& scene, double lo, double hi,
                                       const Bounds3& bounds) {
  const TransferFunctionRecipe& recipe = scene.transferFunctionRecipe;
  TransferFunction base = scene.transferFunction
                              ? *scene.transferFunction
                              : TransferFunction::makeDefault(lo, hi, defaultUnitDistance(bounds));
  if (recipe.empty()) return base;
  if (recipe.range) std::tie(lo, hi) = *recipe.range;
  if (!(hi > lo)) hi = lo + 1.0;
  std::vector<ColorNode> color =
      recipe.colorMap ? recipe.colorMap->colorNodes(lo, hi) : base.colorNodes();
  std::vector<OpacityNode> opacity = base.opacityNodes();
  if (!recipe.opacityNodes.empty()) {
    opacity = recipe.opacityNodes;
  } else if (recipe.opacityRamp) {
    opacity = {{lo, 0.0}, {hi, 1.0}};
  } else if (recipe.colorMap && !recipe.colorMap->opacity.empty()) {
    opacity = recipe.colorMap->opacityNodes(lo, hi);
  }
  return TransferFunction(std::move(color), std::move(opacity),
                          recipe.unitDistance.value_or(base.unitDistance()), scene.sourceName);
}

SceneData meshSceneData(TetMesh mesh, const Scene& scene, std::size_t maxMemoryBytes) {
  return meshSceneData(std::make_shared<const TetMesh>(std::move(mesh)), scene, maxMemoryBytes);
}

SceneData meshSceneData(std::shared_ptr<const TetMesh> shared, const Scene& scene,
                        std::size_t maxMemoryBytes) {
  SceneData data;
  if (shared->tets.empty()) throw DataError(scene.sourceName + ": the mesh has no tetrahedra");
  try {
    data.scalars = &shared->field(scene.field);
  } catch (const DataError& e) {
    // TetMesh::field names the key; the scene names the file it came from.
    throw DataError(scene.sourceName + ": " + e.what());
  }
  checkMemoryBudget(
      shared->bytes() + estimatedTopologyBytes(shared->tetCount(), shared->vertexCount()),
      maxMemoryBytes,
      (scene.meshPath.empty() ? scene.sourceName : scene.meshPath.string()) +
          " (mesh and topology)");
  data.topology = std::make_shared<const MeshTopology>(buildTopology(*shared));
  data.bounds = meshBounds(*shared);
  data.mesh = std::move(shared);
  const auto [lo, hi] = valueRange(data.scalars->values);
  data.transferFunction = sceneTransferFunction(scene, lo, hi, data.bounds);
  return data;
}

SceneData loadSceneData(const Scene& scene, std::size_t maxMemoryBytes) {
  if (!scene.meshPath.empty()) {
    checkFileFitsBudget(scene.meshPath, maxMemoryBytes);
    MeshReadOptions options;
    if (!scene.field.empty()) options.plot3dField = scene.field;
    return meshSceneData(readMesh(scene.meshPath, options), scene, maxMemoryBytes);
  }
  if (scene.volumePath.empty()) {
    throw DataError(scene.sourceName + ": the scene names neither a mesh nor a volume");
  }
  checkFileFitsBudget(scene.volumePath, maxMemoryBytes);
  return volumeSceneData(std::make_shared<const Volume>(readVolume(scene.volumePath)), scene,
                         maxMemoryBytes);
}

SceneData volumeSceneData(Volume volume, const Scene& scene, std::size_t maxMemoryBytes) {
  return volumeSceneData(std::make_shared<const Volume>(std::move(volume)), scene, maxMemoryBytes);
}

SceneData volumeSceneData(std::shared_ptr<const Volume> volume, const Scene& scene,
                          std::size_t maxMemoryBytes) {
  const std::string name = scene.volumePath.empty() ? scene.sourceName : scene.volumePath.string();
  if (volume->voxels.empty()) throw DataError(name + ": the volume has no voxels");
  checkMemoryBudget(volume->bytes(), maxMemoryBytes, name + " (voxels)");
  if (!scene.field.empty() && scene.field != volume->fieldName) {
    throwAtKey(scene.sourceName, "field",
               "no field named '" + scene.field + "' (have: " + volume->fieldName + ")");
  }
  SceneData data;
  data.bounds = volumeBounds(*volume);
  const auto [lo, hi] = valueRange(volume->voxels);
  data.transferFunction = sceneTransferFunction(scene, lo, hi, data.bounds);
  data.volume = std::move(volume);
  return data;
}

SceneData volumeSceneLayout(const Volume& geometry, double lo, double hi, const Scene& scene) {
  if (!scene.field.empty() && scene.field != geometry.fieldName) {
    throwAtKey(scene.sourceName, "field",
               "no field named '" + scene.field + "' (have: " + geometry.fieldName + ")");
  }
  SceneData data;
  data.bounds = volumeBounds(geometry);
  if (!(lo <= hi)) lo = 0.0, hi = 1.0;
  data.transferFunction = sceneTransferFunction(scene, lo, hi, data.bounds);
  return data;
}

Scene builtInScene() {
  const TetMesh mesh = makeSpxStyleMesh();
  const Bounds3 bounds = meshBounds(mesh);
  const auto [lo, hi] = valueRange(mesh.fields.front().values);
  Scene scene;
  scene.sourceName = "<built-in>";
  scene.widthPx = 512;
  scene.heightPx = 512;
  scene.transferFunction = TransferFunction::makeDefault(lo, hi, defaultUnitDistance(bounds));
  // From outside the curved wall, about 30 degrees up, at 60 degrees around the axis: the slot
  // (which opens outwards and upwards at about 50 degrees) and the vertical hole behind it both
  // show, with z up.
  Camera camera = frameBounds(bounds, 30.0);
  const double azimuth = 60.0 * std::numbers::pi / 180.0;
  const glm::dvec3 direction =
      glm::normalize(glm::dvec3(std::cos(azimuth), std::sin(azimuth), 0.6));
  const double distance = glm::length(camera.position - camera.focalPoint);
  // The bounding sphere is loose for this shape: come in a little so that it fills the frame.
  camera.position = camera.focalPoint + 0.85 * distance * direction;
  camera.viewUp = {0.0, 0.0, 1.0};
  scene.camera = camera;
  return scene;
}

SceneData loadBuiltInData(const Scene& scene, std::size_t maxMemoryBytes) {
  return meshSceneData(makeSpxStyleMesh(), scene, maxMemoryBytes);
}

Camera sceneCamera(const Scene& scene, const SceneData& data) {
  if (scene.camera) return *scene.camera;
  return frameBounds(data.bounds, 30.0);
}

}  // namespace vf
