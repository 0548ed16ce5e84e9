#pragma once
// A config's scene turned into render data: read or generated through datasets/scene_loader (the
// transfer function, bounds and topology `volflow render` would use), optionally subdivided, its
// unit distance overridden, and the camera turned as the config says.
#include <cstddef>
#include <string>

#include "bench/harness/config.h"
#include "bench/harness/results.h"
#include "engine/camera.h"
#include "engine/renderer.h"
#include "engine/scene.h"

namespace vf::bench {

struct LoadedScene {
  std::size_t index = static_cast<std::size_t>(-1);  // into BenchConfig::scenes
  Scene scene;
  SceneData data;
  Camera camera;
  Record info;          // source, kind, sizes, bytes, field, load_seconds
  std::string error;    // loading failed: every point of the scene fails with this
  bool absent = false;  // real data absent: points are recorded as skipped
};

// Never throws: a scene that cannot be loaded comes back with `error` set.
LoadedScene loadScene(const SceneSpec& spec, std::size_t index);

}  // namespace vf::bench
