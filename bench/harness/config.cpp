#include "bench/harness/config.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "datasets/scene_loader.h"
#include "engine/error.h"
#include "engine/json_text.h"
#include "engine/render_options.h"
#include "engine/scene.h"

namespace vf::bench {
namespace {

using Json = nlohmann::ordered_json;

constexpr int kMaxSubdivideLevels = 4;  // SPX subdivided 4 times is 53M tets: beyond any run here
constexpr int kMaxVolumeSide = 1024;

struct Context {
  std::string file;  // for messages
  std::filesystem::path baseDir;
  int hardwareThreads = 1;
};

// Defaults an experiment inherits from the top level.
struct ExperimentDefaults {
  int warmup = 1;
  int repeats = 5;
  double maxSecondsPerPoint = 0.0;
  bool accuracy = true;
  bool saveImages = false;
  std::vector<Setting> options;
};

[[noreturn]] void bad(const Context& ctx, const std::string& key, const std::string& why) {
  throwAtKey(ctx.file, key, why);
}

void checkKeys(const Context& ctx, const Json& object, const std::string& where,
               std::initializer_list<const char*> allowed) {
  for (const auto& item : object.items()) {
    const bool known = std::any_of(allowed.begin(), allowed.end(),
                                   [&](const char* name) { return item.key() == name; });
    if (!known) bad(ctx, where.empty() ? item.key() : where + "." + item.key(), "unknown key");
  }
}

std::string keyPath(const std::string& where, const std::string& key) {
  return where.empty() ? key : where + "." + key;
}

int intAt(const Context& ctx, const Json& object, const std::string& where, const char* key,
          int fallback, int lo, int hi) {
  if (!object.contains(key)) return fallback;
  const Json& v = object.at(key);
  if (!v.is_number_integer()) bad(ctx, keyPath(where, key), "must be an integer");
  const auto n = v.get<long long>();
  if (n < lo || n > hi) {
    bad(ctx, keyPath(where, key),
        std::to_string(n) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return static_cast<int>(n);
}

// object[key] when it has the JSON type `isType` checks, fallback when absent.
template <class T>
T typedAt(const Context& ctx, const Json& object, const std::string& where, const char* key,
          T fallback, bool (Json::*isType)() const noexcept, const char* expected) {
  if (!object.contains(key)) return fallback;
  const Json& v = object.at(key);
  if (!(v.*isType)()) bad(ctx, keyPath(where, key), expected);
  return v.get<T>();
}

double numberAt(const Context& ctx, const Json& object, const std::string& where, const char* key,
                double fallback) {
  return typedAt(ctx, object, where, key, fallback, &Json::is_number, "must be a number");
}

bool boolAt(const Context& ctx, const Json& object, const std::string& where, const char* key,
            bool fallback) {
  return typedAt(ctx, object, where, key, fallback, &Json::is_boolean, "must be true or false");
}

std::string stringAt(const Context& ctx, const Json& object, const std::string& where,
                     const char* key, const std::string& fallback) {
  if (!object.contains(key)) return fallback;
  const Json& v = object.at(key);
  if (!v.is_string()) bad(ctx, keyPath(where, key), "must be a string");
  return v.get<std::string>();
}

// Option values may be written as strings, numbers or booleans; setRenderOption takes text.
std::string valueText(const Context& ctx, const Json& v, const std::string& where) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) return v.dump();
  bad(ctx, where, "must be a string, a number or a boolean");
}

std::string sizeText(const Context& ctx, const std::string& text, const std::string& where) {
  int w = 0;
  int h = 0;
  char x = 0;
  char extra = 0;
  const int got = std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra);
  if (got == 1) {
    h = w;
  } else if (got != 3 || x != 'x') {
    bad(ctx, where, "'" + text + "' is not an image size like 512 or 640x480");
  }
  validateImageSize(w, h, ctx.file + ": key '" + where + "'");
  return std::to_string(w) + "x" + std::to_string(h);
}

// Validates one setting against a scratch RenderOptions and returns its canonical text.
std::string canonicalSetting(const Context& ctx, const std::string& key, const std::string& value,
                             const std::string& where) {
  if (key == "size") return sizeText(ctx, value, where);
  if (key == "peer" || key == "peer_integrator") {
    const auto& allowed = key == "peer" ? peerNames() : peerIntegratorNames();
    if (std::find(allowed.begin(), allowed.end(), value) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      bad(ctx, where, "'" + value + "' is not one of " + list);
    }
    return value;
  }
  std::string text = value;
  if (key == "threads" && value == "cores") text = std::to_string(ctx.hardwareThreads);
  RenderOptions scratch;
  setRenderOption(scratch, key, text, ctx.file + ": " + where);
  if (key == "threads" && text == "0") text = std::to_string(ctx.hardwareThreads);
  return text;
}

// A grid entry's values; "threads": "1..cores" means 1, 2, 4, ... up to the core count.
std::vector<std::string> gridValues(const Context& ctx, const std::string& key, const Json& values,
                                    const std::string& where) {
  std::vector<std::string> out;
  const auto add = [&](const Json& v, const std::string& at) {
    const std::string text = valueText(ctx, v, at);
    if (key == "threads" && text == "1..cores") {
      for (int t = 1; t < ctx.hardwareThreads; t *= 2) out.push_back(std::to_string(t));
      out.push_back(std::to_string(ctx.hardwareThreads));
      return;
    }
    out.push_back(canonicalSetting(ctx, key, text, at));
  };
  if (values.is_array()) {
    if (values.empty()) bad(ctx, where, "needs at least one value");
    for (std::size_t i = 0; i < values.size(); ++i) {
      add(values[i], where + "[" + std::to_string(i) + "]");
    }
  } else {
    add(values, where);
  }
  std::vector<std::string> unique;
  for (const auto& v : out) {
    if (std::find(unique.begin(), unique.end(), v) == unique.end()) unique.push_back(v);
  }
  return unique;
}

std::vector<Setting> settingsAt(const Context& ctx, const Json& object, const std::string& where) {
  if (!object.is_object()) bad(ctx, where, "must be an object of render options");
  std::vector<Setting> out;
  for (const auto& item : object.items()) {
    const std::string at = keyPath(where, item.key());
    out.emplace_back(item.key(),
                     canonicalSetting(ctx, item.key(), valueText(ctx, item.value(), at), at));
  }
  return out;
}

// Later settings replace earlier ones of the same key in place, so the application order of
// the first mention stays (tiles before tile_size or after, as written).
void overlay(std::vector<Setting>& base, const std::vector<Setting>& top) {
  for (const Setting& setting : top) {
    auto it = std::find_if(base.begin(), base.end(),
                           [&](const Setting& s) { return s.first == setting.first; });
    if (it == base.end()) {
      base.push_back(setting);
    } else {
      it->second = setting.second;
    }
  }
}

std::filesystem::path resolve(const Context& ctx, const std::string& relative) {
  const std::filesystem::path p(relative);
  return p.is_absolute() ? p : (ctx.baseDir / p).lexically_normal();
}

SceneSpec parseScene(const Context& ctx, const Json& object, const std::string& where) {
  if (!object.is_object()) bad(ctx, where, "must be an object");
  checkKeys(ctx, object, where,
            {"name", "label", "file", "mesh", "volume", "generator", "subdivide", "n", "path",
             "fallback", "field", "azimuth_deg", "elevation_deg", "unit_distance", "size"});
  SceneSpec spec;
  spec.definition = nlohmann::json::parse(object.dump());
  spec.name = stringAt(ctx, object, where, "name", "");
  if (spec.name.empty()) bad(ctx, keyPath(where, "name"), "every scene needs a name");
  const bool nameOk = std::all_of(spec.name.begin(), spec.name.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '-' || c == '_' || c == '.';
  });
  if (!nameOk) bad(ctx, keyPath(where, "name"), "use letters, digits, '-', '_' and '.' only");
  spec.label = stringAt(ctx, object, where, "label", spec.name);

  int sources = 0;
  for (const char* k : {"file", "mesh", "volume", "generator"}) sources += object.contains(k);
  if (sources != 1) bad(ctx, where, "needs exactly one of 'file', 'mesh', 'volume', 'generator'");

  bool meshLike = true;
  if (object.contains("file")) {
    spec.source = SceneSource::SceneFile;
    spec.path = resolve(ctx, stringAt(ctx, object, where, "file", ""));
    if (!std::filesystem::exists(spec.path)) {
      bad(ctx, keyPath(where, "file"), spec.path.string() + " does not exist");
    }
    const Scene scene = parseSceneFile(spec.path);
    spec.defaultWidthPx = scene.widthPx;
    spec.defaultHeightPx = scene.heightPx;
    meshLike = !scene.meshPath.empty();
  } else if (object.contains("mesh")) {
    spec.source = SceneSource::MeshFile;
    spec.path = resolve(ctx, stringAt(ctx, object, where, "mesh", ""));
  } else if (object.contains("volume")) {
    spec.source = SceneSource::VolumeFile;
    spec.path = resolve(ctx, stringAt(ctx, object, where, "volume", ""));
    meshLike = false;
  } else {
    const std::string g = stringAt(ctx, object, where, "generator", "");
    if (g == "spx") {
      spec.source = SceneSource::Spx;
    } else if (g == "spx-file") {
      spec.source = SceneSource::SpxFile;
      spec.path = object.contains("path") ? resolve(ctx, stringAt(ctx, object, where, "path", ""))
                                          : (std::filesystem::path(VF_SOURCE_DIR) / ".." /
                                             "shared" / "data" / "real" / "spx" / "spx.off")
                                                .lexically_normal();
      spec.fallbackToBuiltIn = boolAt(ctx, object, where, "fallback", false);
    } else if (g == "marschner-lobb") {
      spec.source = SceneSource::MarschnerLobb;
      meshLike = false;
    } else if (g == "ramp") {
      spec.source = SceneSource::Ramp;
      meshLike = false;
    } else {
      bad(ctx, keyPath(where, "generator"),
          "'" + g + "' is not one of: spx, spx-file, marschner-lobb, ramp");
    }
    if (spec.source == SceneSource::Spx || spec.source == SceneSource::SpxFile) {
      const Scene builtIn = builtInScene();
      spec.defaultWidthPx = builtIn.widthPx;
      spec.defaultHeightPx = builtIn.heightPx;
    }
  }
  if (object.contains("path") && spec.source != SceneSource::SpxFile) {
    bad(ctx, keyPath(where, "path"), "only the 'spx-file' generator takes a path");
  }
  if (object.contains("fallback") && spec.source != SceneSource::SpxFile) {
    bad(ctx, keyPath(where, "fallback"), "only the 'spx-file' generator falls back");
  }
  if (object.contains("subdivide") && !meshLike) {
    bad(ctx, keyPath(where, "subdivide"), "only tetrahedral meshes are subdivided");
  }
  if (object.contains("n") && spec.source != SceneSource::MarschnerLobb &&
      spec.source != SceneSource::Ramp) {
    bad(ctx, keyPath(where, "n"), "only the marschner-lobb and ramp generators take 'n'");
  }
  spec.subdivideLevels = intAt(ctx, object, where, "subdivide", 0, 0, kMaxSubdivideLevels);
  spec.volumeSide = intAt(ctx, object, where, "n", 64, 2, kMaxVolumeSide);
  spec.field = stringAt(ctx, object, where, "field", "");
  spec.azimuthDeg = numberAt(ctx, object, where, "azimuth_deg", 0.0);
  spec.elevationDeg = numberAt(ctx, object, where, "elevation_deg", 0.0);
  spec.unitDistance = numberAt(ctx, object, where, "unit_distance", 0.0);
  if (object.contains("unit_distance") && !(spec.unitDistance > 0.0)) {
    bad(ctx, keyPath(where, "unit_distance"), "must be > 0");
  }
  if (object.contains("size")) {
    const std::string at = keyPath(where, "size");
    const std::string text = sizeText(ctx, valueText(ctx, object.at("size"), at), at);
    std::sscanf(text.c_str(), "%dx%d", &spec.defaultWidthPx, &spec.defaultHeightPx);
  }
  return spec;
}

void expandExperiment(const Context& ctx, const Json& object, const std::string& where,
                      const ExperimentDefaults& defaults, BenchConfig& config,
                      std::set<std::string>& seen) {
  const std::string name = stringAt(ctx, object, where, "name", config.name);
  ExperimentDefaults d = defaults;
  d.warmup = intAt(ctx, object, where, "warmup", d.warmup, 0, 1000);
  d.repeats = intAt(ctx, object, where, "repeats", d.repeats, 1, 100000);
  d.maxSecondsPerPoint =
      numberAt(ctx, object, where, "max_seconds_per_point", d.maxSecondsPerPoint);
  d.accuracy = boolAt(ctx, object, where, "accuracy", d.accuracy);
  d.saveImages = boolAt(ctx, object, where, "save_images", d.saveImages);
  if (object.contains("options")) {
    overlay(d.options, settingsAt(ctx, object.at("options"), keyPath(where, "options")));
  }

  std::vector<std::size_t> scenes;
  if (object.contains("scenes")) {
    const Json& list = object.at("scenes");
    const std::string at = keyPath(where, "scenes");
    if (!list.is_array() || list.empty()) bad(ctx, at, "must be a non-empty list of scene names");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string item = at + "[" + std::to_string(i) + "]";
      if (!list[i].is_string()) bad(ctx, item, "must be a scene name");
      const std::string sceneName = list[i].get<std::string>();
      const auto it = std::find_if(config.scenes.begin(), config.scenes.end(),
                                   [&](const SceneSpec& s) { return s.name == sceneName; });
      if (it == config.scenes.end()) bad(ctx, item, "no scene is named '" + sceneName + "'");
      scenes.push_back(static_cast<std::size_t>(it - config.scenes.begin()));
    }
  } else {
    for (std::size_t i = 0; i < config.scenes.size(); ++i) scenes.push_back(i);
  }

  std::vector<std::vector<Setting>> listed;
  if (object.contains("points")) {
    const Json& list = object.at("points");
    const std::string at = keyPath(where, "points");
    if (!list.is_array() || list.empty()) bad(ctx, at, "must be a non-empty list of objects");
    for (std::size_t i = 0; i < list.size(); ++i) {
      listed.push_back(settingsAt(ctx, list[i], at + "[" + std::to_string(i) + "]"));
    }
  } else {
    listed.emplace_back();
  }

  std::vector<std::pair<std::string, std::vector<std::string>>> axes;
  if (object.contains("grid")) {
    const Json& grid = object.at("grid");
    const std::string at = keyPath(where, "grid");
    if (!grid.is_object()) bad(ctx, at, "must be an object of option lists");
    for (const auto& item : grid.items()) {
      axes.emplace_back(item.key(),
                        gridValues(ctx, item.key(), item.value(), keyPath(at, item.key())));
    }
  }

  for (const std::size_t s : scenes) {
    const SceneSpec& scene = config.scenes[s];
    for (const auto& pointSettings : listed) {
      std::vector<std::size_t> odometer(axes.size(), 0);
      while (true) {
        std::vector<Setting> settings = d.options;
        overlay(settings, pointSettings);
        std::vector<Setting> combo;
        for (std::size_t a = 0; a < axes.size(); ++a) {
          combo.emplace_back(axes[a].first, axes[a].second[odometer[a]]);
        }
        overlay(settings, combo);

        BenchPoint p;
        p.experiment = name;
        p.scene = s;
        p.warmup = d.warmup;
        p.repeats = d.repeats;
        p.maxSecondsPerPoint = d.maxSecondsPerPoint;
        p.accuracy = d.accuracy;
        p.saveImages = d.saveImages;
        p.widthPx = scene.defaultWidthPx;
        p.heightPx = scene.defaultHeightPx;
        p.threads = ctx.hardwareThreads;
        std::vector<Setting> identity;
        for (const auto& [key, value] : settings) {
          if (key == "size") {
            std::sscanf(value.c_str(), "%dx%d", &p.widthPx, &p.heightPx);
            continue;
          }
          if (key == "threads") p.threads = std::stoi(value);
          p.settings.emplace_back(key, value);
        }
        if (std::none_of(p.settings.begin(), p.settings.end(),
                         [](const Setting& st) { return st.first == "threads"; })) {
          p.settings.emplace_back("threads", std::to_string(p.threads));
        }
        identity = p.settings;
        std::sort(identity.begin(), identity.end());
        nlohmann::json key;
        key["scene"] = scene.definition;
        key["settings"] = identity;
        key["size"] = std::to_string(p.widthPx) + "x" + std::to_string(p.heightPx);
        p.id = stableHash(key.dump());
        if (seen.insert(p.id).second) config.points.push_back(std::move(p));

        std::size_t a = 0;
        while (a < axes.size() && ++odometer[a] == axes[a].second.size()) odometer[a++] = 0;
        if (a == axes.size()) break;
      }
    }
  }
}

}  // namespace

std::string stableHash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

const std::vector<std::string>& peerNames() {
  static const std::vector<std::string> names = {"vtk-zsweep", "vtk-ug-raycast",
                                                 "vtk-projected-tetrahedra", "vtk-fixed-point"};
  return names;
}

const std::vector<std::string>& peerIntegratorNames() {
  static const std::vector<std::string> names = {"default", "linear", "partial", "preintegration",
                                                 "homogeneous"};
  return names;
}

bool isPeerKey(const std::string& key) {
  return key == "peer" || key == "peer_integrator";
}

std::string settingOr(const BenchPoint& point, const std::string& key,
                      const std::string& fallback) {
  for (const auto& [k, v] : point.settings) {
    if (k == key) return v;
  }
  return fallback;
}

BenchConfig loadBenchConfig(const std::filesystem::path& file, int hardwareThreads) {
  Context ctx;
  ctx.file = file.string();
  ctx.baseDir = file.parent_path();
  ctx.hardwareThreads = std::max(1, hardwareThreads);

  std::ifstream in(file, std::ios::binary);
  if (!in) throw DataError(ctx.file + ": cannot open the bench config");
  std::stringstream text;
  text << in.rdbuf();
  const Json root = parseJsonText<Json>(text.str(), ctx.file, /*allowComments=*/true);
  if (!root.is_object()) bad(ctx, "", "the config must be a JSON object");
  checkKeys(
      ctx, root, "",
      {"name", "description", "warmup", "repeats", "max_seconds_per_point", "accuracy",
       "accuracy_tolerance", "save_images", "scenes", "options", "grid", "points", "experiments"});

  BenchConfig config;
  config.file = file;
  config.name = stringAt(ctx, root, "", "name", file.stem().string());
  config.description = stringAt(ctx, root, "", "description", "");
  config.accuracyTolerance = numberAt(ctx, root, "", "accuracy_tolerance", 1e-4);
  if (!(config.accuracyTolerance > 0.0)) bad(ctx, "accuracy_tolerance", "must be > 0");

  if (!root.contains("scenes") || !root.at("scenes").is_array() || root.at("scenes").empty()) {
    bad(ctx, "scenes", "must be a non-empty list of scene objects");
  }
  const Json& scenes = root.at("scenes");
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    SceneSpec spec = parseScene(ctx, scenes[i], "scenes[" + std::to_string(i) + "]");
    for (const auto& other : config.scenes) {
      if (other.name == spec.name) {
        bad(ctx, "scenes[" + std::to_string(i) + "].name", "'" + spec.name + "' is used twice");
      }
    }
    config.scenes.push_back(std::move(spec));
  }

  ExperimentDefaults defaults;
  defaults.warmup = intAt(ctx, root, "", "warmup", 1, 0, 1000);
  defaults.repeats = intAt(ctx, root, "", "repeats", 5, 1, 100000);
  defaults.maxSecondsPerPoint = numberAt(ctx, root, "", "max_seconds_per_point", 0.0);
  defaults.accuracy = boolAt(ctx, root, "", "accuracy", true);
  defaults.saveImages = boolAt(ctx, root, "", "save_images", false);

  std::set<std::string> seen;
  if (root.contains("experiments")) {
    for (const char* k : {"grid", "points"}) {
      if (root.contains(k)) bad(ctx, k, "with 'experiments', put grids and points inside them");
    }
    if (root.contains("options")) defaults.options = settingsAt(ctx, root.at("options"), "options");
    const Json& list = root.at("experiments");
    if (!list.is_array() || list.empty()) bad(ctx, "experiments", "must be a non-empty list");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string where = "experiments[" + std::to_string(i) + "]";
      if (!list[i].is_object()) bad(ctx, where, "must be an object");
      checkKeys(ctx, list[i], where,
                {"name", "scenes", "options", "grid", "points", "warmup", "repeats",
                 "max_seconds_per_point", "accuracy", "save_images"});
      expandExperiment(ctx, list[i], where, defaults, config, seen);
    }
  } else {
    Json top = Json::object();
    for (const char* k : {"options", "grid", "points"}) {
      if (root.contains(k)) top[k] = root.at(k);
    }
    expandExperiment(ctx, top, "", defaults, config, seen);
  }
  return config;
}

}  // namespace vf::bench
