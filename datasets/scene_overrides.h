#pragma once
// What the command line changes in a scene the way ParaView users name it: a data file in place
// of a scene, the field, a colour map, opacity, camera turns and the PNG background.
#include <filesystem>
#include <optional>
#include <string>

#include <glm/vec3.hpp>

#include "engine/camera.h"
#include "engine/image.h"
#include "engine/scene.h"

namespace vf {

// True when `path` is a scene file rather than data: a .json file that is not a raw volume's
// sidecar (a sidecar has "dims" and neither "mesh" nor "volume").
bool isSceneFile(const std::filesystem::path& path);

// The scene for a data file alone, as the loader builds a default: the mesh or volume (by its
// format), the first field, a camera framing the data, the default transfer function.
Scene dataFileScene(const std::filesystem::path& path);

struct SceneOverrides {
  std::string field;     // --field NAME
  std::string colorMap;  // --colormap NAME|FILE.json
  std::string opacity;   // --opacity ramp | s:a,s:a,...
  std::string view;      // --view +x|-x|+y|-y|+z|-z
  std::optional<double> azimuthDeg;
  std::optional<double> elevationDeg;
  std::optional<double> zoom;
};

// --field, --colormap and --opacity into the scene (its transfer function recipe). Throws
// UsageError naming the flag for a bad value, DataError for an unreadable colour map file.
void applyTransferFunctionOverrides(Scene& scene, const SceneOverrides& overrides);

// --view (ParaView's "set view direction": the camera looks along the axis, framing the bounds),
// then --azimuth and --elevation (vtkCamera's, about the focal point; the view-up turns along with
// the elevation), then --zoom (the view angle, or the parallel scale, divided by the factor).
Camera applyCameraOverrides(Camera camera, const SceneOverrides& overrides, const Bounds3& bounds);

// --background: "white", "black", "#rrggbb" or "r,g,b" in [0, 1]. Throws UsageError.
glm::dvec3 parseBackgroundColor(const std::string& text);

// The premultiplied image composited over an opaque background colour (alpha becomes 1).
Image overBackground(const Image& image, const glm::dvec3& background);

}  // namespace vf
