#include "datasets/scene_overrides.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <vector>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "datasets/volume_io.h"
#include "engine/ascii_case.h"
#include "engine/error.h"
#include "engine/json_text.h"

namespace vf {
namespace {

// The whole text as a finite double, or nullopt.
std::optional<double> parseNumber(std::string_view text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front()))) {
    text.remove_prefix(1);
  }
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) {
    text.remove_suffix(1);
  }
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size() ||
      !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t at = text.find(separator, start);
    parts.push_back(
        text.substr(start, at == std::string_view::npos ? text.size() - start : at - start));
    if (at == std::string_view::npos) return parts;
    start = at + 1;
  }
}

// v turned by angleDeg about the unit axis (Rodrigues' rotation).
glm::dvec3 rotate(const glm::dvec3& v, const glm::dvec3& axis, double angleDeg) {
  const double a = angleDeg * std::numbers::pi / 180.0;
  return v * std::cos(a) + glm::cross(axis, v) * std::sin(a) +
         axis * glm::dot(axis, v) * (1.0 - std::cos(a));
}

struct ViewDirection {
  const char* name;
  glm::dvec3 look;
  glm::dvec3 up;
};

// ParaView's "Set view direction to" buttons: the direction the camera looks, and its view-up.
constexpr ViewDirection kViewDirections[] = {
    {"+x", {1, 0, 0}, {0, 0, 1}},  {"-x", {-1, 0, 0}, {0, 0, 1}}, {"+y", {0, 1, 0}, {0, 0, 1}},
    {"-y", {0, -1, 0}, {0, 0, 1}}, {"+z", {0, 0, 1}, {0, 1, 0}},  {"-z", {0, 0, -1}, {0, 1, 0}},
};

}  // namespace

bool isSceneFile(const std::filesystem::path& path) {
  if (lowerExtension(path) != ".json") return false;
  std::ifstream in(path, std::ios::binary);
  if (!in) return true;  // the scene reader reports it
  std::ostringstream text;
  text << in.rdbuf();
  try {
    const nlohmann::json root = parseJsonText(text.str(), path.string(), true);
    return !(root.is_object() && root.contains("dims") && !root.contains("mesh") &&
             !root.contains("volume"));
  } catch (const DataError&) {
    return true;  // the scene reader reports the bad JSON
  }
}

Scene dataFileScene(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw DataError(path.string() + ": no such file");
  if (std::filesystem::is_directory(path)) {
    throw DataError(path.string() + ": is a folder, not a data or scene file");
  }
  Scene scene;
  scene.sourceName = path.string();
  if (isVolumeFile(path)) {
    scene.volumePath = path;
    scene.render.method = MethodKind::Bricks;
  } else {
    scene.meshPath = path;
  }
  return scene;
}

void applyTransferFunctionOverrides(Scene& scene, const SceneOverrides& overrides) {
  if (!overrides.field.empty()) scene.field = overrides.field;
  TransferFunctionRecipe& recipe = scene.transferFunctionRecipe;
  if (!overrides.colorMap.empty()) {
    const std::string& name = overrides.colorMap;
    try {
      recipe.colorMap =
          lowerExtension(name) == ".json" ? readColorMapFile(name) : builtInColorMap(name);
    } catch (const DataError& e) {
      // A file names itself in its errors; an unknown preset name is a command-line mistake.
      if (lowerExtension(name) == ".json") throw;
      throw UsageError("--colormap: " + std::string(e.what()));
    }
  }
  if (!overrides.opacity.empty()) {
    const std::string& text = overrides.opacity;
    recipe.opacityNodes.clear();
    recipe.opacityRamp = false;
    if (text == "ramp") {
      recipe.opacityRamp = true;
      return;
    }
    const auto bad = [&](const std::string& why) {
      throw UsageError("--opacity '" + text + "': " + why +
                       " (expected ramp, or s:a,s:a,... with s increasing in the field's units)");
    };
    for (std::string_view node : split(text, ',')) {
      const std::vector<std::string_view> parts = split(node, ':');
      if (parts.size() != 2) bad("'" + std::string(node) + "' is not s:a");
      const auto s = parseNumber(parts[0]);
      const auto a = parseNumber(parts[1]);
      if (!s || !a) bad("'" + std::string(node) + "' is not two numbers s:a");
      if (*a < 0.0) bad("negative opacity " + std::string(parts[1]));
      if (!recipe.opacityNodes.empty() && !(*s > recipe.opacityNodes.back().scalar)) {
        bad("scalars must be strictly increasing");
      }
      recipe.opacityNodes.push_back({*s, *a});
    }
  }
}

Camera applyCameraOverrides(Camera camera, const SceneOverrides& overrides, const Bounds3& bounds) {
  if (!overrides.view.empty()) {
    const auto* direction =
        std::find_if(std::begin(kViewDirections), std::end(kViewDirections),
                     [&](const ViewDirection& d) { return overrides.view == d.name; });
    if (direction == std::end(kViewDirections)) {
      throw UsageError("--view '" + overrides.view + "': expected +x, -x, +y, -y, +z or -z");
    }
    const Camera framed = frameBounds(bounds, camera.viewAngleDeg);
    const double distance = glm::length(framed.position - framed.focalPoint);
    camera.focalPoint = framed.focalPoint;
    camera.position = framed.focalPoint - distance * direction->look;
    camera.viewUp = direction->up;
    camera.parallelScale = framed.parallelScale;
  }
  const auto finiteFlag = [](const std::optional<double>& v, const char* flag) {
    if (v && !std::isfinite(*v)) {
      throw UsageError(std::string(flag) + " must be a finite number");
    }
  };
  finiteFlag(overrides.azimuthDeg, "--azimuth");
  finiteFlag(overrides.elevationDeg, "--elevation");
  finiteFlag(overrides.zoom, "--zoom");
  if (overrides.azimuthDeg) {
    const glm::dvec3 axis = glm::normalize(camera.viewUp);
    camera.position = camera.focalPoint +
                      rotate(camera.position - camera.focalPoint, axis, *overrides.azimuthDeg);
  }
  if (overrides.elevationDeg) {
    // Turning about offset x view-up moves the camera towards its view-up.
    const glm::dvec3 offset = camera.position - camera.focalPoint;
    const glm::dvec3 side = glm::cross(offset, camera.viewUp);
    if (!(glm::length(side) > 0.0)) {
      throw UsageError("--elevation: the camera's view-up is parallel to its view direction");
    }
    const glm::dvec3 axis = glm::normalize(side);
    camera.position = camera.focalPoint + rotate(offset, axis, *overrides.elevationDeg);
    const glm::dvec3 forward = glm::normalize(camera.focalPoint - camera.position);
    const glm::dvec3 up = rotate(camera.viewUp, axis, *overrides.elevationDeg);
    camera.viewUp = glm::normalize(up - glm::dot(up, forward) * forward);
  }
  if (overrides.zoom) {
    if (!(*overrides.zoom > 0.0)) throw UsageError("--zoom must be positive");
    if (camera.parallelProjection) {
      camera.parallelScale /= *overrides.zoom;
    } else {
      camera.viewAngleDeg /= *overrides.zoom;
    }
  }
  return camera;
}

glm::dvec3 parseBackgroundColor(const std::string& text) {
  const auto bad = [&]() -> glm::dvec3 {
    throw UsageError("--background '" + text +
                     "': expected white, black, #rrggbb or r,g,b with components in [0, 1]");
  };
  if (text == "white") return glm::dvec3(1.0);
  if (text == "black") return glm::dvec3(0.0);
  if (text.size() == 7 && text[0] == '#') {
    glm::dvec3 rgb;
    for (int c = 0; c < 3; ++c) {
      unsigned value = 0;
      const char* first = text.data() + 1 + 2 * c;
      const auto [end, error] = std::from_chars(first, first + 2, value, 16);
      if (error != std::errc() || end != first + 2) return bad();
      rgb[c] = value / 255.0;
    }
    return rgb;
  }
  const std::vector<std::string_view> parts = split(text, ',');
  if (parts.size() != 3) return bad();
  glm::dvec3 rgb;
  for (int c = 0; c < 3; ++c) {
    const auto v = parseNumber(parts[c]);
    if (!v || *v < 0.0 || *v > 1.0) return bad();
    rgb[c] = *v;
  }
  return rgb;
}

Image overBackground(const Image& image, const glm::dvec3& background) {
  Image out = image;
  const glm::vec3 bg(background);
  for (glm::vec4& p : out.pixels) {
    p = glm::vec4(glm::vec3(p) + (1.0f - p.a) * bg, 1.0f);
  }
  return out;
}

}  // namespace vf
