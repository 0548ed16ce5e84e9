#pragma once
// Benchmark configs (bench/README.md): scenes and a grid of render options, expanded into the list
// of points `volflow bench` runs. Parsing validates every option value before anything runs.
#include <cstddef>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace vf::bench {

enum class SceneSource { SceneFile, MeshFile, VolumeFile, Spx, SpxFile, MarschnerLobb, Ramp };

// One scene of a config, as written there (definition) and as parsed.
struct SceneSpec {
  std::string name;
  std::string label;          // for charts; defaults to the name
  nlohmann::json definition;  // the config's object, for identities and records
  SceneSource source = SceneSource::Spx;
  std::filesystem::path path;      // resolved data or scene file (file sources, spx-file)
  bool fallbackToBuiltIn = false;  // spx-file: the built-in mesh when the file is absent
  std::string field;
  int subdivideLevels = 0;
  int volumeSide = 64;        // marschner-lobb and ramp: n^3 voxels
  double azimuthDeg = 0.0;    // camera turned about the focal point, as vtkCamera::Azimuth
  double elevationDeg = 0.0;  // and vtkCamera::Elevation
  double unitDistance = 0.0;  // > 0 overrides the transfer function's unit distance
  int defaultWidthPx = 512;   // the scene's own image size, used when a point names none
  int defaultHeightPx = 512;
};

using Setting = std::pair<std::string, std::string>;  // render option key and textual value

// One run of the harness: a scene and the render options that differ from the scene's defaults.
struct BenchPoint {
  std::string id;  // 16 hex digits over the scene definition, settings and size
  std::string experiment;
  std::size_t scene = 0;          // index into BenchConfig::scenes
  std::vector<Setting> settings;  // setRenderOption keys in the order they apply; has "threads"
  int widthPx = 0;
  int heightPx = 0;
  int threads = 1;  // resolved, >= 1
  int warmup = 1;
  int repeats = 5;
  double maxSecondsPerPoint = 0.0;  // > 0: fewer repeats when one frame is slow
  bool accuracy = true;
  bool saveImages = false;  // keep the first timed frame as DIR/images/<id>.exr
};

struct BenchConfig {
  std::filesystem::path file;
  std::string name;
  std::string description;
  double accuracyTolerance = 1e-4;  // per-channel threshold for "pixels over tolerance"
  std::vector<SceneSpec> scenes;
  std::vector<BenchPoint> points;  // unique ids, in run order
};

// Parses and expands a config; throws DataError "file: key 'a.b': ..." for anything wrong.
// hardwareThreads resolves "cores" and "1..cores" in thread lists.
BenchConfig loadBenchConfig(const std::filesystem::path& file, int hardwareThreads);

// 16 lowercase hex digits of the 64-bit FNV-1a hash of text (stable across runs and machines).
std::string stableHash(const std::string& text);

// Peers (bench/peers/vtk_peer.py): the values of the "peer" and "peer_integrator" settings, which
// are not render options; isPeerKey tells them apart.
const std::vector<std::string>& peerNames();
const std::vector<std::string>& peerIntegratorNames();
bool isPeerKey(const std::string& key);

// The value of a setting of a point, or fallback when the point does not set it.
std::string settingOr(const BenchPoint& point, const std::string& key, const std::string& fallback);

}  // namespace vf::bench
