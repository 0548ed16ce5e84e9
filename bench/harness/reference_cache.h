#pragma once
// Reference images for the accuracy columns: the exact reference renderer's image of a scene,
// camera and size, rendered once and cached on disk (DIR/<key>.exr with a .json beside it naming
// what it shows) under a key hashed from the scene definition, its data file's size and time,
// the camera and the size.
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "bench/harness/config.h"
#include "bench/harness/scene_setup.h"
#include "engine/image.h"

namespace vf::bench {

struct ReferenceResult {
  std::optional<Image> image;  // empty when the reference failed (error says why)
  std::string key;
  std::string error;
  double seconds = 0.0;  // rendering time when not cached
  bool cached = false;
};

class ReferenceCache {
 public:
  explicit ReferenceCache(std::filesystem::path dir) : dir_(std::move(dir)) {}

  // A reference that failed once in this run is not rendered again.
  ReferenceResult get(const SceneSpec& spec, const LoadedScene& scene, int widthPx, int heightPx);

 private:
  std::filesystem::path dir_;
  std::map<std::string, std::string> failures_;  // key -> error
};

}  // namespace vf::bench
