// Scene files: JSON (comments allowed) into the typed Scene. Every key is checked; an unknown key,
// a wrong type or a bad value is a DataError naming the file and the full key path.
#include "engine/scene.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "engine/error.h"
#include "engine/json_text.h"

namespace vf {
namespace {

using Json = nlohmann::json;

class SceneParser {
 public:
  SceneParser(std::string source, std::filesystem::path baseDir)
      : source_(std::move(source)), baseDir_(std::move(baseDir)) {}

  Scene parse(const Json& root) {
    Scene scene;
    scene.sourceName = source_;
    if (!root.is_object()) bad("", "the scene must be a JSON object");
    allowOnly(root, "",
              {"mesh", "volume", "field", "transfer_function", "camera", "image", "render"});
    const bool hasMesh = root.contains("mesh");
    const bool hasVolume = root.contains("volume");
    if (hasMesh == hasVolume) {
      bad(hasMesh ? "volume" : "mesh", hasMesh ? "give either 'mesh' or 'volume', not both"
                                               : "missing: a scene needs 'mesh' or 'volume'");
    }
    if (hasMesh) scene.meshPath = dataPath(root.at("mesh"), "mesh");
    if (hasVolume) scene.volumePath = dataPath(root.at("volume"), "volume");
    if (root.contains("field")) scene.field = string(root.at("field"), "field");
    if (root.contains("transfer_function")) {
      const Json& tf = root.at("transfer_function");
      if (tf.is_object() && (tf.contains("preset") || tf.contains("file"))) {
        scene.transferFunctionRecipe = transferFunctionRecipe(tf);
      } else {
        scene.transferFunction = transferFunction(tf);
      }
    }
    if (root.contains("camera")) scene.camera = camera(root.at("camera"));
    if (root.contains("image")) image(root.at("image"), scene);
    if (hasVolume) scene.render.method = MethodKind::Bricks;
    if (root.contains("render")) render(root.at("render"), scene.render);
    return scene;
  }

 private:
  [[noreturn]] void bad(const std::string& key, const std::string& message) const {
    if (key.empty()) throw DataError(source_ + ": " + message);
    throwAtKey(source_, key, message);
  }

  static std::string join(const std::string& parent, const std::string& key) {
    return parent.empty() ? key : parent + "." + key;
  }

  static std::string typeName(const Json& j) {
    if (j.is_number_integer()) return "an integer";
    if (j.is_number()) return "a number";
    if (j.is_string()) return "a string";
    if (j.is_boolean()) return "a boolean";
    if (j.is_array()) return "an array";
    if (j.is_object()) return "an object";
    return "null";
  }

  void object(const Json& j, const std::string& key) const {
    if (!j.is_object()) bad(key, "expected an object, got " + typeName(j));
  }

  void allowOnly(const Json& j, const std::string& parent,
                 std::initializer_list<const char*> allowed) const {
    for (const auto& item : j.items()) {
      const bool known = std::any_of(allowed.begin(), allowed.end(),
                                     [&](const char* name) { return item.key() == name; });
      if (!known) {
        std::string names;
        for (const char* name : allowed) names += (names.empty() ? "" : ", ") + std::string(name);
        bad(join(parent, item.key()), "unknown key (expected one of: " + names + ")");
      }
    }
  }

  std::string string(const Json& j, const std::string& key) const {
    if (!j.is_string()) bad(key, "expected a string, got " + typeName(j));
    return j.get<std::string>();
  }

  double number(const Json& j, const std::string& key) const {
    if (!j.is_number()) bad(key, "expected a number, got " + typeName(j));
    return j.get<double>();
  }

  bool boolean(const Json& j, const std::string& key) const {
    if (!j.is_boolean()) bad(key, "expected true or false, got " + typeName(j));
    return j.get<bool>();
  }

  int integer(const Json& j, const std::string& key) const {
    if (!j.is_number_integer()) bad(key, "expected an integer, got " + typeName(j));
    const auto v = j.get<long long>();
    if (v < -(1LL << 30) || v > (1LL << 30)) bad(key, std::to_string(v) + " is out of range");
    return static_cast<int>(v);
  }

  std::vector<double> numbers(const Json& j, const std::string& key, std::size_t count) const {
    if (!j.is_array() || j.size() != count) {
      bad(key, "expected an array of " + std::to_string(count) + " numbers, got " +
                   (j.is_array() ? "an array of " + std::to_string(j.size()) : typeName(j)));
    }
    std::vector<double> out;
    for (std::size_t i = 0; i < count; ++i) {
      out.push_back(number(j[i], key + "[" + std::to_string(i) + "]"));
    }
    return out;
  }

  glm::dvec3 vec3(const Json& j, const std::string& key) const {
    const auto v = numbers(j, key, 3);
    return {v[0], v[1], v[2]};
  }

  std::filesystem::path dataPath(const Json& j, const std::string& key) const {
    const std::string text = string(j, key);
    if (text.empty()) bad(key, "must not be empty");
    const std::filesystem::path path(text);
    return path.is_absolute() ? path : baseDir_ / path;
  }

  TransferFunction transferFunction(const Json& j) const {
    const std::string key = "transfer_function";
    object(j, key);
    allowOnly(j, key, {"color", "opacity", "unit_distance"});
    for (const char* required : {"color", "opacity"}) {
      if (!j.contains(required)) bad(join(key, required), "missing");
    }
    auto nodes = [&](const char* name, std::size_t width) {
      const std::string k = join(key, name);
      const Json& list = j.at(name);
      if (!list.is_array()) bad(k, "expected an array of nodes, got " + typeName(list));
      std::vector<std::vector<double>> out;
      for (std::size_t i = 0; i < list.size(); ++i) {
        out.push_back(numbers(list[i], k + "[" + std::to_string(i) + "]", width));
      }
      return out;
    };
    std::vector<ColorNode> color;
    for (const auto& n : nodes("color", 4)) color.push_back({n[0], {n[1], n[2], n[3]}});
    std::vector<OpacityNode> opacity;
    for (const auto& n : nodes("opacity", 2)) opacity.push_back({n[0], n[1]});
    // VTK's default ScalarOpacityUnitDistance.
    const double unitDistance = j.contains("unit_distance")
                                    ? number(j.at("unit_distance"), join(key, "unit_distance"))
                                    : 1.0;
    return TransferFunction(std::move(color), std::move(opacity), unitDistance, source_);
  }

  // {"preset": NAME} or {"file": PATH, "name": NAME} with optional "range", "opacity" (nodes in
  // field units, or "ramp") and "unit_distance".
  TransferFunctionRecipe transferFunctionRecipe(const Json& j) const {
    const std::string key = "transfer_function";
    allowOnly(j, key, {"preset", "file", "name", "range", "opacity", "unit_distance"});
    if (j.contains("preset") && j.contains("file")) {
      bad(join(key, "file"), "give either 'preset' or 'file', not both");
    }
    TransferFunctionRecipe recipe;
    if (j.contains("preset")) {
      if (j.contains("name")) bad(join(key, "name"), "only with 'file' (names a preset in it)");
      const std::string name = string(j.at("preset"), join(key, "preset"));
      try {
        recipe.colorMap = builtInColorMap(name);
      } catch (const DataError& e) {
        bad(join(key, "preset"), e.what());
      }
    } else {
      const std::filesystem::path path = dataPath(j.at("file"), join(key, "file"));
      const std::string name = j.contains("name") ? string(j.at("name"), join(key, "name")) : "";
      recipe.colorMap = readColorMapFile(path, name);
    }
    if (j.contains("range")) {
      const auto range = numbers(j.at("range"), join(key, "range"), 2);
      if (!(range[0] < range[1])) bad(join(key, "range"), "expected [low, high] with low < high");
      recipe.range = std::make_pair(range[0], range[1]);
    }
    if (j.contains("opacity")) {
      const std::string k = join(key, "opacity");
      const Json& opacity = j.at("opacity");
      if (opacity.is_string()) {
        if (opacity.get<std::string>() != "ramp")
          bad(k, "expected \"ramp\" or nodes [[s, a], ...]");
        recipe.opacityRamp = true;
      } else {
        if (!opacity.is_array() || opacity.empty()) {
          bad(k, "expected \"ramp\" or nodes [[s, a], ...], got " + typeName(opacity));
        }
        for (std::size_t i = 0; i < opacity.size(); ++i) {
          const auto n = numbers(opacity[i], k + "[" + std::to_string(i) + "]", 2);
          recipe.opacityNodes.push_back({n[0], n[1]});
        }
      }
    }
    if (j.contains("unit_distance")) {
      recipe.unitDistance = number(j.at("unit_distance"), join(key, "unit_distance"));
      if (!(*recipe.unitDistance > 0.0)) {
        bad(join(key, "unit_distance"), "must be positive and finite");
      }
    }
    return recipe;
  }

  Camera camera(const Json& j) const {
    const std::string key = "camera";
    object(j, key);
    allowOnly(j, key,
              {"position", "focal_point", "view_up", "view_angle", "parallel_projection",
               "parallel_scale", "near_depth"});
    for (const char* required : {"position", "focal_point"}) {
      if (!j.contains(required)) {
        bad(join(key, required),
            "missing (required when 'camera' is given; omit 'camera' to frame the data)");
      }
    }
    Camera c;
    c.position = vec3(j.at("position"), join(key, "position"));
    c.focalPoint = vec3(j.at("focal_point"), join(key, "focal_point"));
    if (j.contains("view_up")) c.viewUp = vec3(j.at("view_up"), join(key, "view_up"));
    if (j.contains("view_angle"))
      c.viewAngleDeg = number(j.at("view_angle"), join(key, "view_angle"));
    if (j.contains("parallel_projection")) {
      c.parallelProjection = boolean(j.at("parallel_projection"), join(key, "parallel_projection"));
    }
    if (j.contains("parallel_scale")) {
      c.parallelScale = number(j.at("parallel_scale"), join(key, "parallel_scale"));
    }
    if (j.contains("near_depth")) c.nearDepth = number(j.at("near_depth"), join(key, "near_depth"));
    validateCamera(c, source_.c_str());
    return c;
  }

  void image(const Json& j, Scene& scene) const {
    object(j, "image");
    allowOnly(j, "image", {"width", "height"});
    if (j.contains("width")) scene.widthPx = integer(j.at("width"), "image.width");
    if (j.contains("height")) scene.heightPx = integer(j.at("height"), "image.height");
    validateImageSize(scene.widthPx, scene.heightPx, source_);
  }

  void render(const Json& j, RenderOptions& options) const {
    object(j, "render");
    for (const auto& item : j.items()) {
      const std::string key = join("render", item.key());
      const Json& v = item.value();
      std::string text;
      if (v.is_string()) {
        text = v.get<std::string>();
      } else if (v.is_boolean()) {
        text = v.get<bool>() ? "true" : "false";
      } else if (v.is_number()) {
        text = v.dump();  // integers stay integers; doubles in their shortest round-trip form
      } else {
        bad(key, "expected a string, number or boolean, got " + typeName(v));
      }
      setRenderOption(options, item.key(), text, source_, key);
    }
  }

  std::string source_;
  std::filesystem::path baseDir_;
};

}  // namespace

void validateImageSize(int widthPx, int heightPx, const std::string& sourceName) {
  auto check = [&](int v, const char* key) {
    if (v <= 0 || v > kMaxImageSidePx) {
      throwAtKey(
          sourceName, key,
          std::to_string(v) + " is outside [1, " + std::to_string(kMaxImageSidePx) + "] pixels");
    }
  };
  check(widthPx, "image.width");
  check(heightPx, "image.height");
}

Scene parseSceneText(std::string_view json, const std::string& sourceName,
                     const std::filesystem::path& baseDir) {
  const Json root = parseJsonText(json, sourceName, /*allowComments=*/true);
  return SceneParser(sourceName, baseDir).parse(root);
}

Scene parseSceneFile(const std::filesystem::path& path) {
  return parseSceneText(readJsonFileText(path, "scene"), path.string(), path.parent_path());
}

}  // namespace vf
