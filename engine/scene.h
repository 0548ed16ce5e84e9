#pragma once
// Scene files (docs/design.md "Scene file"): JSON parsed into typed config. Unknown keys are
// errors.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "engine/camera.h"
#include "engine/render_options.h"
#include "engine/transfer_function.h"

namespace vf {

struct Scene {
  std::string sourceName;                            // the scene file, or "<built-in>"
  std::filesystem::path meshPath;                    // resolved against the scene file's folder
  std::filesystem::path volumePath;                  // exactly one of meshPath / volumePath is set
  std::string field;                                 // empty: the first field
  std::optional<TransferFunction> transferFunction;  // missing: a default over the data range
  std::optional<Camera> camera;                      // missing: frame the data
  int widthPx = 512;
  int heightPx = 512;
  RenderOptions render;
};

// Largest accepted image side; bigger sizes are refused as a likely typo.
inline constexpr int kMaxImageSidePx = 16384;

Scene parseSceneFile(const std::filesystem::path& path);
// baseDir resolves relative data paths; sourceName names the scene in errors.
Scene parseSceneText(std::string_view json, const std::string& sourceName,
                     const std::filesystem::path& baseDir);
// Throws DataError naming the key for sizes <= 0 or > kMaxImageSidePx.
void validateImageSize(int widthPx, int heightPx, const std::string& sourceName);

}  // namespace vf
