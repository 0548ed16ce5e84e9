#pragma once
// Scene files (docs/design.md "Scene file"): JSON parsed into typed config. Unknown keys are
// errors.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "engine/camera.h"
#include "engine/color_map.h"
#include "engine/render_options.h"
#include "engine/transfer_function.h"

namespace vf {

// The parts of a transfer function that are built once the field's range is known; what is left
// unset comes from Scene::transferFunction, or else from the default over the field's range.
struct TransferFunctionRecipe {
  std::optional<ColorMap> colorMap;  // stretched over `range`, as ParaView applies a preset
  // Where the colour map's ends go (field units); missing: the field's range.
  std::optional<std::pair<double, double>> range;
  bool opacityRamp = false;               // opacity 0 at the range's low end to 1 at its high end
  std::vector<OpacityNode> opacityNodes;  // field units; non-empty overrides the rest
  std::optional<double> unitDistance;

  bool empty() const {
    return !colorMap && !range && !opacityRamp && opacityNodes.empty() && !unitDistance;
  }
};

struct Scene {
  std::string sourceName;                            // the scene file, or "<built-in>"
  std::filesystem::path meshPath;                    // resolved against the scene file's folder
  std::filesystem::path volumePath;                  // exactly one of meshPath / volumePath is set
  std::string field;                                 // empty: the first field
  std::optional<TransferFunction> transferFunction;  // missing: a default over the data range
  TransferFunctionRecipe transferFunctionRecipe;     // presets, ramps: applied over the above
  std::optional<Camera> camera;                      // missing: frame the data
  int widthPx = 512;
  int heightPx = 512;
  RenderOptions render;  // the method follows the data unless given: bricks for a volume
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
