#include "bench/harness/scene_setup.h"

#include <exception>
#include <filesystem>
#include <memory>
#include <new>

#include "datasets/generators.h"
#include "datasets/scene_loader.h"
#include "engine/error.h"
#include "engine/stats.h"

namespace vf::bench {
namespace {

// Reads or generates the scene's data; returns the description recorded as "source".
std::string loadData(const SceneSpec& spec, LoadedScene& s) {
  switch (spec.source) {
    case SceneSource::SceneFile:
      s.scene = parseSceneFile(spec.path);
      s.data = loadSceneData(s.scene, s.scene.render.maxMemoryBytes);
      return spec.path.string();
    case SceneSource::MeshFile:
    case SceneSource::VolumeFile:
      s.scene.sourceName = spec.path.string();
      (spec.source == SceneSource::MeshFile ? s.scene.meshPath : s.scene.volumePath) = spec.path;
      s.scene.field = spec.field;
      s.data = loadSceneData(s.scene, s.scene.render.maxMemoryBytes);
      return spec.path.string();
    case SceneSource::SpxFile:
      if (std::filesystem::exists(spec.path)) {
        // As `volflow render` draws a scene that names only the mesh: default TF, framed.
        s.scene.sourceName = spec.path.string();
        s.scene.meshPath = spec.path;
        s.data = loadSceneData(s.scene, s.scene.render.maxMemoryBytes);
        return spec.path.string();
      }
      if (!spec.fallbackToBuiltIn) {
        s.absent = true;
        return "";
      }
      s.scene = builtInScene();
      s.data = loadBuiltInData(s.scene, s.scene.render.maxMemoryBytes);
      return "built-in SPX-style mesh (" + spec.path.string() + " absent)";
    case SceneSource::Spx:
      s.scene = builtInScene();
      s.data = loadBuiltInData(s.scene, s.scene.render.maxMemoryBytes);
      return "built-in SPX-style mesh";
    case SceneSource::MarschnerLobb:
    case SceneSource::Ramp: {
      const int n = spec.volumeSide;
      const bool ml = spec.source == SceneSource::MarschnerLobb;
      s.scene.sourceName =
          ml ? "<marschner-lobb " + std::to_string(n) + ">" : "<ramp " + std::to_string(n) + ">";
      s.data = volumeSceneData(ml ? makeMarschnerLobbVolume(n) : makeRampVolume(glm::ivec3(n)),
                               s.scene, s.scene.render.maxMemoryBytes);
      return s.scene.sourceName;
    }
  }
  throw UsageError(spec.name + ": unknown scene source");
}

Record sceneInfo(const SceneData& data, const std::string& source) {
  Record info;
  info["source"] = source;
  if (data.mesh) {
    info["kind"] = "mesh";
    info["vertices"] = data.mesh->vertexCount();
    info["tets"] = data.mesh->tetCount();
    info["faces"] = data.topology ? data.topology->faces.size() : 0;
    info["boundary_faces"] = data.topology ? data.topology->boundaryFaceCount : 0;
    info["bytes"] = data.mesh->bytes() + (data.topology ? data.topology->bytes() : 0);
    info["field"] = data.scalars != nullptr ? data.scalars->name : "";
  } else if (data.volume) {
    info["kind"] = "volume";
    const auto& v = *data.volume;
    info["dims"] = {v.dims.x, v.dims.y, v.dims.z};
    info["voxels"] = v.voxelCount();
    info["bytes"] = v.bytes();
    info["field"] = v.fieldName;
  }
  return info;
}

}  // namespace

LoadedScene loadScene(const SceneSpec& spec, std::size_t index) {
  LoadedScene s;
  s.index = index;
  const Stopwatch watch;
  std::string source;
  try {
    source = loadData(spec, s);
    if (s.absent) {
      s.error = "real data absent: " + spec.path.string();
      return s;
    }
    if (spec.subdivideLevels > 0) {
      if (!s.data.mesh) throw DataError(spec.name + ": only tetrahedral meshes are subdivided");
      // The coarse mesh's transfer function and field carry over to the fine one.
      Scene fine = s.scene;
      fine.transferFunction = s.data.transferFunction;
      fine.field = s.data.scalars != nullptr ? s.data.scalars->name : "";
      TetMesh mesh = subdivideMesh(*s.data.mesh, spec.subdivideLevels);
      s.data = {};  // free the coarse mesh and its topology first
      s.data = meshSceneData(std::move(mesh), fine, fine.render.maxMemoryBytes);
    }
    if (spec.unitDistance > 0.0) {
      const TransferFunction& tf = s.data.transferFunction;
      s.data.transferFunction =
          TransferFunction(tf.colorNodes(), tf.opacityNodes(), spec.unitDistance, spec.name);
    }
    s.camera = orbitCamera(sceneCamera(s.scene, s.data), spec.azimuthDeg, spec.elevationDeg);
    validateCamera(s.camera, spec.name.c_str());
  } catch (const std::bad_alloc&) {
    s.error = "loading the scene: out of memory";
    return s;
  } catch (const std::exception& e) {
    s.error = std::string("loading the scene: ") + e.what();
    return s;
  }
  s.info = sceneInfo(s.data, source);
  s.info["load_seconds"] = watch.seconds();
  return s;
}

}  // namespace vf::bench
