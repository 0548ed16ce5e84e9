#include "apps/bench_harness.h"

#include <signal.h>
#include <spawn.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <variant>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "apps/bench_config.h"
#include "apps/bench_peer.h"
#include "apps/bench_results.h"
#include "datasets/generators.h"
#include "datasets/scene_loader.h"
#include "engine/camera.h"
#include "engine/error.h"
#include "engine/image_io.h"
#include "engine/renderer.h"
#include "engine/scene.h"
#include "engine/stats.h"
#include "engine/threads.h"
#include "passes/render_methods.h"

extern char** environ;

namespace vf::bench {
namespace {

constexpr int kRecordSchema = 1;
constexpr const char* kResultsFile = "results.jsonl";
constexpr const char* kCsvFile = "results.csv";
constexpr const char* kReferenceDir = "reference-cache";

std::string utcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char out[32];
  std::strftime(out, sizeof out, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return out;
}

std::string formatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long long s = std::llround(seconds);
  char out[32];
  if (s >= 3600) {
    std::snprintf(out, sizeof out, "%lldh%02lldm", s / 3600, (s / 60) % 60);
  } else if (s >= 60) {
    std::snprintf(out, sizeof out, "%lldm%02llds", s / 60, s % 60);
  } else {
    std::snprintf(out, sizeof out, "%llds", s);
  }
  return out;
}

std::string describePoint(const BenchConfig& config, const BenchPoint& p) {
  std::string out = config.scenes[p.scene].name + " " + std::to_string(p.widthPx) + "x" +
                    std::to_string(p.heightPx);
  for (const auto& [k, v] : p.settings) out += " " + k + "=" + v;
  return out;
}

// Peak memory of one run: writing 5 to /proc/self/clear_refs resets the peak RSS (VmHWM).

std::size_t procStatusBytes(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::size_t n = std::strlen(field);
  while (std::getline(in, line)) {
    if (line.compare(0, n, field) == 0 && line.size() > n && line[n] == ':') {
      return static_cast<std::size_t>(std::stoull(line.substr(n + 1))) * 1024;
    }
  }
  return 0;
}

bool resetPeakMemory() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

struct LoadedScene {
  std::size_t index = static_cast<std::size_t>(-1);
  Scene scene;
  SceneData data;
  Camera camera;
  Record info;
  std::string error;    // loading failed: every point of the scene fails with this
  bool absent = false;  // real data absent: points are recorded as skipped
};

glm::dvec3 rotateAbout(const glm::dvec3& v, const glm::dvec3& axis, double radians) {
  const glm::dvec3 k = glm::normalize(axis);
  return v * std::cos(radians) + glm::cross(k, v) * std::sin(radians) +
         k * glm::dot(k, v) * (1.0 - std::cos(radians));
}

// vtkCamera::Azimuth then Elevation (with the view-up kept orthogonal): the position turns
// about the focal point.
Camera turnCamera(Camera c, double azimuthDeg, double elevationDeg) {
  constexpr double kRadiansPerDegree = 3.14159265358979323846 / 180.0;
  glm::dvec3 offset = c.position - c.focalPoint;
  if (azimuthDeg != 0.0) offset = rotateAbout(offset, c.viewUp, azimuthDeg * kRadiansPerDegree);
  if (elevationDeg != 0.0) {
    const glm::dvec3 right = glm::cross(-offset, c.viewUp);
    offset = rotateAbout(offset, right, elevationDeg * kRadiansPerDegree);
    c.viewUp = rotateAbout(c.viewUp, right, elevationDeg * kRadiansPerDegree);
  }
  c.position = c.focalPoint + offset;
  return c;
}

SceneData meshData(std::shared_ptr<const TetMesh> mesh, const std::string& field,
                   const TransferFunction& tf, const Bounds3& bounds) {
  SceneData d;
  d.topology = std::make_shared<const MeshTopology>(buildTopology(*mesh));
  d.scalars = &mesh->field(field);
  d.mesh = std::move(mesh);
  d.transferFunction = tf;
  d.bounds = bounds;
  return d;
}

SceneData volumeData(Volume volume, double unitDistance) {
  SceneData d;
  d.bounds.lo = volume.origin;
  d.bounds.hi =
      volume.origin + glm::dvec3(glm::max(volume.dims - 1, glm::ivec3(0))) * volume.spacing;
  float lo = 0.0f;
  float hi = 1.0f;
  if (!volume.voxels.empty()) {
    const auto [mn, mx] = std::minmax_element(volume.voxels.begin(), volume.voxels.end());
    lo = *mn;
    hi = *mx > *mn ? *mx : *mn + 1.0f;
  }
  // The unit distance loadSceneData gives a volume file without a transfer function.
  const double diagonal = glm::length(d.bounds.hi - d.bounds.lo);
  const double unit = unitDistance > 0.0 ? unitDistance : std::max(diagonal, 1e-12) / 10.0;
  d.transferFunction = TransferFunction::makeDefault(lo, hi, unit);
  d.volume = std::make_shared<const Volume>(std::move(volume));
  return d;
}

std::string fileStamp(const std::filesystem::path& p) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(p, ec);
  if (ec) return p.string() + " (absent)";
  const auto mtime = std::filesystem::last_write_time(p, ec).time_since_epoch().count();
  return p.string() + " " + std::to_string(size) + " " + std::to_string(mtime);
}

LoadedScene loadScene(const SceneSpec& spec, std::size_t index) {
  LoadedScene s;
  s.index = index;
  const Stopwatch watch;
  std::string source;
  try {
    switch (spec.source) {
      case SceneSource::SceneFile:
        s.scene = parseSceneFile(spec.path);
        s.data = loadSceneData(s.scene);
        source = spec.path.string();
        break;
      case SceneSource::MeshFile:
      case SceneSource::VolumeFile:
        s.scene.sourceName = spec.path.string();
        (spec.source == SceneSource::MeshFile ? s.scene.meshPath : s.scene.volumePath) = spec.path;
        s.scene.field = spec.field;
        s.data = loadSceneData(s.scene);
        source = spec.path.string();
        break;
      case SceneSource::SpxFile:
        if (std::filesystem::exists(spec.path)) {
          // As `volflow render` draws a scene that names only the mesh: default TF, framed.
          s.scene.sourceName = spec.path.string();
          s.scene.meshPath = spec.path;
          s.data = loadSceneData(s.scene);
          source = spec.path.string();
          break;
        }
        if (!spec.fallbackToBuiltIn) {
          s.absent = true;
          s.error = "real data absent: " + spec.path.string();
          return s;
        }
        s.scene = builtInScene();
        s.data = loadBuiltInData(s.scene);
        source = "built-in SPX-style mesh (" + spec.path.string() + " absent)";
        break;
      case SceneSource::Spx:
        s.scene = builtInScene();
        s.data = loadBuiltInData(s.scene);
        source = "built-in SPX-style mesh";
        break;
      case SceneSource::MarschnerLobb:
      case SceneSource::Ramp: {
        const int n = spec.volumeSide;
        const bool ml = spec.source == SceneSource::MarschnerLobb;
        s.scene.sourceName =
            ml ? "<marschner-lobb " + std::to_string(n) + ">" : "<ramp " + std::to_string(n) + ">";
        s.data = volumeData(ml ? makeMarschnerLobbVolume(n) : makeRampVolume(glm::ivec3(n)),
                            spec.unitDistance);
        source = s.scene.sourceName;
        break;
      }
    }
    if (spec.subdivideLevels > 0) {
      if (!s.data.mesh) throw DataError(spec.name + ": only tetrahedral meshes are subdivided");
      const std::string field = s.data.scalars != nullptr ? s.data.scalars->name : "";
      auto fine =
          std::make_shared<const TetMesh>(subdivideMesh(*s.data.mesh, spec.subdivideLevels));
      s.data = meshData(std::move(fine), field, s.data.transferFunction, s.data.bounds);
    }
    if (spec.unitDistance > 0.0 && s.data.mesh) {
      const TransferFunction& tf = s.data.transferFunction;
      s.data.transferFunction =
          TransferFunction(tf.colorNodes(), tf.opacityNodes(), spec.unitDistance, spec.name);
    }
    s.camera = turnCamera(sceneCamera(s.scene, s.data), spec.azimuthDeg, spec.elevationDeg);
    validateCamera(s.camera, spec.name.c_str());
  } catch (const std::bad_alloc&) {
    s.error = "loading the scene: out of memory";
    return s;
  } catch (const std::exception& e) {
    s.error = std::string("loading the scene: ") + e.what();
    return s;
  }
  Record info;
  info["source"] = source;
  if (s.data.mesh) {
    info["kind"] = "mesh";
    info["vertices"] = s.data.mesh->vertexCount();
    info["tets"] = s.data.mesh->tetCount();
    info["faces"] = s.data.topology ? s.data.topology->faces.size() : 0;
    info["boundary_faces"] = s.data.topology ? s.data.topology->boundaryFaceCount : 0;
    info["bytes"] = s.data.mesh->bytes() + (s.data.topology ? s.data.topology->bytes() : 0);
    info["field"] = s.data.scalars != nullptr ? s.data.scalars->name : "";
  } else if (s.data.volume) {
    info["kind"] = "volume";
    const auto& v = *s.data.volume;
    info["dims"] = {v.dims.x, v.dims.y, v.dims.z};
    info["voxels"] = v.voxelCount();
    info["bytes"] = v.bytes();
    info["field"] = v.fieldName;
  }
  info["load_seconds"] = watch.seconds();
  s.info = std::move(info);
  return s;
}

Record optionsRecord(const RenderOptions& options) {
  Record r = Record::object();
  for (const auto& option : renderOptionValues(options)) {
    std::visit([&r, &option](const auto& v) { r[option.first] = v; }, option.second);
  }
  return r;
}

RenderOptions resolveOptions(const Scene& scene, const BenchPoint& point) {
  RenderOptions o = scene.render;
  for (const auto& [k, v] : point.settings) {
    if (!isPeerKey(k)) setRenderOption(o, k, v, "bench point " + point.id);
  }
  return o;
}

struct Spread {
  double min = 0, median = 0, max = 0, mean = 0;
};

Spread spreadOf(std::vector<double> v) {
  Spread s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.max = v.back();
  const std::size_t n = v.size();
  s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(n);
  return s;
}

Record spreadRecord(const Spread& s, bool withMean) {
  Record r;
  r["min"] = s.min;
  r["median"] = s.median;
  r["max"] = s.max;
  if (withMean) r["mean"] = s.mean;
  return r;
}

template <class Map>
Record mapRecord(const Map& m) {
  Record r = Record::object();
  for (const auto& [k, v] : m) r[k] = v;
  return r;
}

// Reference images, cached on disk by a hash of scene, camera and size.

struct ReferenceResult {
  std::optional<Image> image;
  std::string key;
  std::string error;
  double seconds = 0.0;
  bool cached = false;
};

class ReferenceCache {
 public:
  explicit ReferenceCache(std::filesystem::path dir) : dir_(std::move(dir)) {}

  ReferenceResult get(const SceneSpec& spec, const LoadedScene& scene, int widthPx, int heightPx) {
    ReferenceResult r;
    r.key = keyFor(spec, scene.camera, widthPx, heightPx);
    if (const auto it = failures_.find(r.key); it != failures_.end()) {
      r.error = it->second;
      return r;
    }
    const auto path = dir_ / (r.key + ".exr");
    try {
      if (std::filesystem::exists(path)) {
        r.image = readImage(path);
        r.cached = true;
        return r;
      }
      RenderOptions options = scene.scene.render;
      options.method = MethodKind::Reference;
      options.integrator.kind = IntegratorKind::Exact;
      options.threads = 0;
      RunStats stats;
      const Stopwatch watch;
      const auto renderer = makeRenderer(scene.data, options, stats);
      r.image = renderer->renderFrame(View(scene.camera, widthPx, heightPx), stats);
      r.seconds = watch.seconds();
      std::filesystem::create_directories(dir_);
      writeImage(*r.image, path);
      Record meta;
      meta["scene"] = spec.definition;
      meta["size"] = std::to_string(widthPx) + "x" + std::to_string(heightPx);
      meta["camera"] = cameraRecord(scene.camera);
      meta["seconds"] = r.seconds;
      meta["created"] = utcNow();
      std::ofstream(dir_ / (r.key + ".json")) << meta.dump(2) << "\n";
    } catch (const std::bad_alloc&) {
      r.image.reset();
      r.error = "reference: out of memory";
    } catch (const std::exception& e) {
      r.image.reset();
      r.error = std::string("reference: ") + e.what();
    }
    if (!r.error.empty()) failures_[r.key] = r.error;
    return r;
  }

  static Record cameraRecord(const Camera& c) {
    Record r;
    r["position"] = {c.position.x, c.position.y, c.position.z};
    r["focal_point"] = {c.focalPoint.x, c.focalPoint.y, c.focalPoint.z};
    r["view_up"] = {c.viewUp.x, c.viewUp.y, c.viewUp.z};
    r["view_angle"] = c.viewAngleDeg;
    r["parallel_projection"] = c.parallelProjection;
    r["parallel_scale"] = c.parallelScale;
    r["near_depth"] = c.nearDepth;
    return r;
  }

 private:
  static std::string keyFor(const SceneSpec& spec, const Camera& camera, int w, int h) {
    nlohmann::json key;
    key["scene"] = spec.definition;
    if (!spec.path.empty()) key["file"] = fileStamp(spec.path);
    key["camera"] = nlohmann::json::parse(cameraRecord(camera).dump());
    key["size"] = std::to_string(w) + "x" + std::to_string(h);
    return stableHash(key.dump());
  }

  std::filesystem::path dir_;
  std::map<std::string, std::string> failures_;  // this session's failed references, not retried
};

Record baseRecord(const BenchConfig& config, const BenchPoint& p, const Record& machine) {
  const SceneSpec& spec = config.scenes[p.scene];
  Record r;
  r["schema"] = kRecordSchema;
  r["point"] = p.id;
  r["status"] = "failed";
  r["config"] = config.name;
  r["experiment"] = p.experiment;
  r["scene"] = spec.name;
  r["scene_label"] = spec.label;
  r["time_utc"] = utcNow();
  r["settings"] =
      mapRecord(std::map<std::string, std::string>(p.settings.begin(), p.settings.end()));
  r["threads"] = p.threads;
  r["width"] = p.widthPx;
  r["height"] = p.heightPx;
  r["scene_def"] = spec.definition;
  r["machine"] = machine;
  return r;
}

// Compares a run's image with the scene's reference and records it (or why it could not).
void addAccuracy(Record& r, const BenchConfig& config, const BenchPoint& p,
                 const LoadedScene& scene, ReferenceCache& references, const Image& image,
                 std::int64_t nonFinite) {
  if (nonFinite > 0) {
    r["accuracy_error"] = std::to_string(nonFinite) + " pixels are NaN or infinite";
    return;
  }
  const ReferenceResult ref = references.get(config.scenes[p.scene], scene, p.widthPx, p.heightPx);
  if (!ref.image) {
    r["accuracy_error"] = ref.error;
    return;
  }
  const ImageComparison e =
      compareImages(image, *ref.image, config.accuracyTolerance, "run", "reference");
  Record a;
  a["rmse"] = e.overall.rmse;
  if (std::isfinite(e.overall.psnr)) {
    a["psnr_db"] = e.overall.psnr;
  } else {
    a["psnr_db"] = nullptr;  // identical images: infinite PSNR, which JSON cannot hold
  }
  a["max_abs"] = e.overall.maxAbs;
  a["max_abs_pixel"] = {e.maxErrorX, e.maxErrorY};
  a["identical"] = e.overall.maxAbs == 0.0;
  a["pixels_over_tolerance"] = e.pixelsOverTolerance;
  a["tolerance"] = config.accuracyTolerance;
  a["reference"] = ref.key;
  a["reference_cached"] = ref.cached;
  if (!ref.cached) a["reference_seconds"] = ref.seconds;
  r["accuracy"] = a;
}

// A point with a "peer" setting: VTK renders the scene (apps/bench_peer.h), timed by the peer
// itself around each render; the record has the same fields where they apply.
Record runPeerPoint(Record r, const BenchConfig& config, const BenchPoint& p,
                    const LoadedScene& scene, ReferenceCache& references,
                    const std::filesystem::path& workDir) {
  std::string stage = "options";
  try {
    const RenderOptions options = resolveOptions(scene.scene, p);
    PeerRequest request;
    request.peer = settingOr(p, "peer", "");
    request.integrator = settingOr(p, "peer_integrator", "default");
    request.widthPx = p.widthPx;
    request.heightPx = p.heightPx;
    request.threads = p.threads;
    request.warmup = p.warmup;
    request.repeats = p.repeats;
    if (scene.data.volume) {
      const glm::dvec3 sp = scene.data.volume->spacing;
      request.sampleDistance = options.bricks.stepVoxels * std::min({sp.x, sp.y, sp.z});
    }
    Record params = optionsRecord(options);
    params["method"] = request.peer;
    params["integrator"] = request.integrator;
    r["params"] = params;
    stage = "peer";
    const PeerRun run = runPeer(request, scene.data, scene.camera, workDir / p.id);
    if (!run.unavailable.empty()) {
      r["status"] = "skipped";
      r["error"] = run.unavailable;
      return r;
    }
    r["status"] = "ok";
    r["peer"] = run.info;
    r["threads_effective"] = run.info.value("threads", p.threads);
    r["warmup"] = p.warmup;
    r["repeats"] = static_cast<int>(run.frameSeconds.size());
    // The peer's setup happens in its untimed warm-up frames, and its memory in its own process.
    r["setup_seconds"] = nullptr;
    Record memory;
    memory["peak_bytes"] = nullptr;
    memory["scene_bytes"] = scene.info.value("bytes", std::size_t{0});
    memory["peak_is_per_run"] = false;
    r["memory"] = memory;
    const Spread frame = spreadOf(run.frameSeconds);
    r["frame_seconds"] = spreadRecord(frame, true);
    r["frame_seconds_all"] = run.frameSeconds;
    const double median = frame.median > 0.0 ? frame.median : 1e-300;
    if (scene.data.mesh)
      r["tets_per_second"] = static_cast<double>(scene.data.mesh->tetCount()) / median;
    if (scene.data.volume) {
      r["voxels_per_second"] = static_cast<double>(scene.data.volume->voxelCount()) / median;
    }
    r["pixels_per_second"] = static_cast<double>(p.widthPx) * p.heightPx / median;
    std::int64_t nonFinite = 0;
    for (const auto& px : run.image.pixels) {
      nonFinite += !(std::isfinite(px.r) && std::isfinite(px.g) && std::isfinite(px.b) &&
                     std::isfinite(px.a));
    }
    r["nonfinite_pixels"] = nonFinite;
    if (p.saveImages) {
      stage = "saving the image";
      const auto dir = workDir.parent_path() / "images";
      std::filesystem::create_directories(dir);
      writeImage(run.image, dir / (p.id + ".exr"));
      r["image"] = (std::filesystem::path("images") / (p.id + ".exr")).string();
    }
    if (p.accuracy) {
      stage = "reference";
      addAccuracy(r, config, p, scene, references, run.image, nonFinite);
    }
  } catch (const std::bad_alloc&) {
    r["status"] = "failed";
    r["error"] = stage + ": out of memory";
  } catch (const std::exception& e) {
    if (stage == "reference") {
      r["accuracy_error"] = std::string(e.what());
    } else {
      r["status"] = "failed";
      r["error"] = stage + ": " + e.what();
    }
  }
  return r;
}

Record runPoint(const BenchConfig& config, const BenchPoint& p, const LoadedScene& scene,
                ReferenceCache& references, const std::filesystem::path& imageDir,
                const Record& machine) {
  Record r = baseRecord(config, p, machine);
  if (!scene.error.empty()) {
    r["status"] = scene.absent ? "skipped" : "failed";
    r["error"] = scene.error;
    return r;
  }
  r["scene_info"] = scene.info;
  if (!settingOr(p, "peer", "").empty()) {
    return runPeerPoint(std::move(r), config, p, scene, references,
                        imageDir.parent_path() / "peer-work");
  }
  std::string stage = "options";
  try {
    const RenderOptions options = resolveOptions(scene.scene, p);
    r["params"] = optionsRecord(options);
    const View view(scene.camera, p.widthPx, p.heightPx);

    const bool peakResets = resetPeakMemory();
    const std::size_t rssBefore = procStatusBytes("VmRSS");
    std::vector<double> frameSeconds;
    std::vector<RunStats> frames;
    RunStats setupStats;
    double setupSeconds = 0.0;
    int warmupsDone = 0;
    int effectiveThreads = 0;
    bool identical = true;
    std::optional<Image> image;
    {
      const ThreadLimit limit(p.threads);
      effectiveThreads = maxConcurrency();
      stage = "setup";
      const Stopwatch setupWatch;
      const auto renderer = makeRenderer(scene.data, options, setupStats);
      setupSeconds = setupWatch.seconds();

      stage = "frame";
      double estimate = 0.0;
      for (; warmupsDone < p.warmup; ++warmupsDone) {
        RunStats discard;
        const Stopwatch w;
        renderer->renderFrame(view, discard);
        estimate = w.seconds();
      }
      int repeats = p.repeats;
      for (int i = 0; i < repeats; ++i) {
        RunStats stats;
        const Stopwatch w;
        Image frame = renderer->renderFrame(view, stats);
        const double t = w.seconds();
        if (i == 0 && warmupsDone == 0) estimate = t;
        if (i == 0 && p.maxSecondsPerPoint > 0.0 && estimate > 0.0) {
          const int affordable = static_cast<int>(p.maxSecondsPerPoint / estimate);
          repeats = std::clamp(affordable, 1, p.repeats);
        }
        frameSeconds.push_back(t);
        frames.push_back(std::move(stats));
        if (!image) {
          image = std::move(frame);
        } else if (frame.width != image->width || frame.height != image->height ||
                   std::memcmp(frame.pixels.data(), image->pixels.data(),
                               frame.pixels.size() * sizeof(frame.pixels[0])) != 0) {
          identical = false;
        }
      }
    }
    const std::size_t peak = peakResets ? procStatusBytes("VmHWM") : peakResidentBytes();
    if (!image) throw UsageError("no timed frame (repeats must be >= 1)");

    r["status"] = "ok";
    r["threads_effective"] = effectiveThreads;
    r["warmup"] = warmupsDone;
    r["repeats"] = static_cast<int>(frameSeconds.size());
    r["setup_seconds"] = setupSeconds;
    r["setup_phases"] = mapRecord(setupStats.seconds);
    r["setup_counts"] = mapRecord(setupStats.counts);
    r["setup_values"] = mapRecord(setupStats.values);

    const Spread frame = spreadOf(frameSeconds);
    r["frame_seconds"] = spreadRecord(frame, true);
    r["frame_seconds_all"] = frameSeconds;

    // The repeat whose time is the median stands for the run's counts, busy times and tiles.
    std::vector<std::size_t> order(frames.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return frameSeconds[a] < frameSeconds[b]; });
    const RunStats& typical = frames[order[order.size() / 2]];

    std::set<std::string> phases;
    for (const auto& f : frames) {
      for (const auto& [k, v] : f.seconds) phases.insert(k);
    }
    Record phaseRecord = Record::object();
    for (const auto& name : phases) {
      std::vector<double> v;
      for (const auto& f : frames) {
        const auto it = f.seconds.find(name);
        v.push_back(it == f.seconds.end() ? 0.0 : it->second);
      }
      phaseRecord[name] = spreadRecord(spreadOf(v), false);
    }
    r["phase_seconds"] = phaseRecord;
    r["counts"] = mapRecord(typical.counts);
    r["values"] = mapRecord(typical.values);

    const double median = frame.median > 0.0 ? frame.median : 1e-300;
    if (scene.data.mesh)
      r["tets_per_second"] = static_cast<double>(scene.data.mesh->tetCount()) / median;
    if (scene.data.volume) {
      r["voxels_per_second"] = static_cast<double>(scene.data.volume->voxelCount()) / median;
    }
    if (const auto it = typical.counts.find("samples"); it != typical.counts.end()) {
      r["samples_per_second"] = static_cast<double>(it->second) / median;
    }
    r["pixels_per_second"] = static_cast<double>(p.widthPx) * p.heightPx / median;

    Record memory;
    memory["peak_bytes"] = peak;
    memory["before_bytes"] = rssBefore;
    memory["growth_bytes"] = peak > rssBefore ? peak - rssBefore : 0;
    memory["scene_bytes"] = scene.info.value("bytes", std::size_t{0});
    memory["peak_is_per_run"] = peakResets;
    r["memory"] = memory;

    std::vector<double> imbalance;
    for (const auto& f : frames) imbalance.push_back(f.loadImbalance());
    r["load_imbalance"] = spreadRecord(spreadOf(imbalance), false);
    r["thread_busy_seconds"] = typical.threadBusySeconds;
    if (!typical.workItemSeconds.empty()) {
      const Spread items = spreadOf(typical.workItemSeconds);
      Record w = spreadRecord(items, true);
      w["count"] = typical.workItemSeconds.size();
      w["sum"] =
          std::accumulate(typical.workItemSeconds.begin(), typical.workItemSeconds.end(), 0.0);
      r["work_items"] = w;
      r["work_item_seconds"] = typical.workItemSeconds;
    }
    r["repeat_images_identical"] = identical;
    std::int64_t nonFinite = 0;
    for (const auto& px : image->pixels) {
      nonFinite += !(std::isfinite(px.r) && std::isfinite(px.g) && std::isfinite(px.b) &&
                     std::isfinite(px.a));
    }
    r["nonfinite_pixels"] = nonFinite;
    if (p.saveImages) {
      stage = "saving the image";
      std::filesystem::create_directories(imageDir);
      writeImage(*image, imageDir / (p.id + ".exr"));
      r["image"] = (std::filesystem::path("images") / (p.id + ".exr")).string();
    }

    if (p.accuracy) {
      stage = "reference";
      addAccuracy(r, config, p, scene, references, *image, nonFinite);
    }
  } catch (const std::bad_alloc&) {
    r["status"] = "failed";
    r["error"] = stage + ": out of memory";
  } catch (const std::exception& e) {
    if (stage == "reference") {
      r["accuracy_error"] = std::string(e.what());
    } else {
      r["status"] = "failed";
      r["error"] = stage + ": " + e.what();
    }
  }
  return r;
}

class Progress {
 public:
  Progress(std::size_t total, bool tty) : total_(total), tty_(tty) {}

  void begin(std::size_t done, const std::string& label) {
    if (!tty_) return;
    winsize ws{};
    const int columns =
        ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 20 ? ws.ws_col : 100;
    constexpr int kBarWidth = 24;
    const double fraction = total_ ? static_cast<double>(done) / static_cast<double>(total_) : 1.0;
    const int filled = static_cast<int>(fraction * kBarWidth);
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(kBarWidth, '.');
    const double elapsed = watch_.seconds();
    const std::string eta = done > 0 ? formatDuration(elapsed / static_cast<double>(done) *
                                                      static_cast<double>(total_ - done))
                                     : "?";
    std::string line = "[" + bar + "] " + std::to_string(done) + "/" + std::to_string(total_) +
                       " ETA " + eta + "  " + label;
    if (static_cast<int>(line.size()) >= columns)
      line.resize(static_cast<std::size_t>(columns - 1));
    std::cerr << "\r\033[K" << line << std::flush;
  }

  void end(std::size_t done, const std::string& summary) {
    if (tty_) std::cerr << "\r\033[K";
    std::cerr << "bench [" << done << "/" << total_ << "] " << summary << "\n" << std::flush;
  }

 private:
  std::size_t total_;
  bool tty_;
  Stopwatch watch_;
};

std::string summaryOf(const Record& r) {
  const std::string status = r.value("status", "?");
  std::string out = status + "  " + r.value("scene", "") + " " +
                    std::to_string(r.value("width", 0)) + "x" +
                    std::to_string(r.value("height", 0));
  if (r.contains("params")) {
    out += " " + r["params"].value("method", "") + " t=" + std::to_string(r.value("threads", 0));
  }
  if (status == "ok") {
    char buf[96];
    std::snprintf(buf, sizeof buf, "  %.4g s (median of %d)",
                  r["frame_seconds"].value("median", 0.0), r.value("repeats", 0));
    out += buf;
    if (r.contains("accuracy")) {
      std::snprintf(buf, sizeof buf, "  rmse %.3g max %.3g", r["accuracy"].value("rmse", 0.0),
                    r["accuracy"].value("max_abs", 0.0));
      out += buf;
    }
  } else {
    out += "  " + r.value("error", "");
  }
  return out;
}

std::string shellQuote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

void makeCharts(const std::filesystem::path& outDir) {
  const auto script = std::filesystem::path(VF_SOURCE_DIR) / "bench" / "plot.py";
  if (!std::filesystem::exists(script)) {
    std::cerr << "bench: charts skipped: " << script.string() << " not found\n";
    return;
  }
  // pyenv and virtualenv pythons often lack Debian's python3-matplotlib; the system one has it.
  std::string python;
  for (const char* candidate : {"python3", "/usr/bin/python3"}) {
    const std::string probe = std::string(candidate) + " -c 'import matplotlib' >/dev/null 2>&1";
    if (std::system(probe.c_str()) == 0) {
      python = candidate;
      break;
    }
  }
  if (python.empty()) {
    std::cerr << "bench: charts skipped: no python3 with matplotlib (Debian: apt-get install "
                 "python3-matplotlib); afterwards run: python3 "
              << script.string() << " " << outDir.string() << "\n";
    return;
  }
  const std::string command =
      python + " " + shellQuote(script.string()) + " " + shellQuote(outDir.string());
  if (std::system(command.c_str()) != 0) {
    std::cerr << "bench: the chart script failed (results are intact): " << command << "\n";
  }
}

// Isolated points: the same volflow binary runs one point in a child process.

std::string signalName(int sig) {
  const char* name = strsignal(sig);
  return std::to_string(sig) + (name ? std::string(" (") + name + ")" : "");
}

// Runs the child and returns "" when it exited normally, else what went wrong.
std::string runChild(const std::vector<std::string>& args, double timeoutSeconds) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv.data(), environ) != 0) {
    return std::string("cannot start a child process: ") + std::strerror(errno);
  }
  const Stopwatch watch;
  int status = 0;
  bool timedOut = false;
  while (true) {
    const pid_t done = waitpid(pid, &status, timeoutSeconds > 0 ? WNOHANG : 0);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) return std::string("waitpid: ") + std::strerror(errno);
    if (timeoutSeconds > 0 && watch.seconds() > timeoutSeconds && !timedOut) {
      kill(pid, SIGKILL);
      timedOut = true;
    }
    if (timeoutSeconds > 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (timedOut) return "timed out after " + formatDuration(timeoutSeconds) + " (killed)";
  if (WIFSIGNALED(status)) return "crashed with signal " + signalName(WTERMSIG(status));
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0) {
    return "the child exited with code " + std::to_string(WEXITSTATUS(status));
  }
  return "";
}

}  // namespace

int runBench(const BenchOptions& o) {
  const int hardware = maxConcurrency();
  BenchConfig config = loadBenchConfig(o.config, hardware);
  for (auto& p : config.points) {
    if (o.repeats > 0) p.repeats = o.repeats;
    p.saveImages = p.saveImages || o.saveImages;
  }
  const auto jsonl = o.outDir / kResultsFile;
  const auto csv = o.outDir / kCsvFile;
  const Record machine = describeMachine(o.config.parent_path());
  ReferenceCache references(o.outDir / kReferenceDir);

  if (!o.workerPoint.empty()) {
    const auto it = std::find_if(config.points.begin(), config.points.end(),
                                 [&](const BenchPoint& p) { return p.id == o.workerPoint; });
    if (it == config.points.end()) throw UsageError("no point " + o.workerPoint + " in the config");
    const LoadedScene scene = loadScene(config.scenes[it->scene], it->scene);
    appendRecord(jsonl, runPoint(config, *it, scene, references, o.outDir / "images", machine));
    return 0;
  }

  std::vector<std::string> warnings;
  std::vector<Record> existing = readRecords(jsonl, &warnings);
  if (!o.dryRun && !existing.empty() && !o.resume && !o.overwrite) {
    throw UsageError(jsonl.string() +
                     " already holds results: pass --resume to continue it, "
                     "--overwrite to start afresh, or choose another -o folder");
  }
  if (o.overwrite && !o.dryRun) {
    std::filesystem::remove(jsonl);
    std::filesystem::remove(csv);
    existing.clear();
    warnings.clear();
  }
  for (const auto& w : warnings) std::cerr << "bench: warning: " << w << "\n";

  std::map<std::string, std::string> statusOf;
  for (const Record& r : existing) statusOf[r.value("point", "")] = r.value("status", "");
  const auto finished = [&](const BenchPoint& p) {
    if (!o.resume) return false;
    const auto it = statusOf.find(p.id);
    if (it == statusOf.end()) return false;
    return !o.retryFailed || it->second == "ok";
  };

  std::vector<const BenchPoint*> pending;
  std::size_t filteredOut = 0;
  for (const auto& p : config.points) {
    if (!o.filter.empty() && describePoint(config, p).find(o.filter) == std::string::npos) {
      ++filteredOut;
      continue;
    }
    if (!finished(p)) pending.push_back(&p);
  }
  const std::size_t selected = config.points.size() - filteredOut;

  if (o.dryRun) {
    std::cout << "bench " << config.name << ": " << selected << " points, " << pending.size()
              << " to run, " << (selected - pending.size()) << " finished\n";
    std::size_t i = 0;
    for (const auto& p : config.points) {
      if (!o.filter.empty() && describePoint(config, p).find(o.filter) == std::string::npos)
        continue;
      const auto it = statusOf.find(p.id);
      const bool run = std::find(pending.begin(), pending.end(), &p) != pending.end();
      std::cout << ++i << "\t" << p.id << "\t" << p.experiment << "\t" << describePoint(config, p)
                << "\twarmup=" << p.warmup << " repeats=" << p.repeats
                << (p.accuracy ? " accuracy" : "")
                << (run ? ""
                        : "\t[" + (it == statusOf.end() ? std::string("done") : it->second) + "]")
                << "\n";
    }
    return 0;
  }

  std::filesystem::create_directories(o.outDir);
  std::ofstream(o.outDir / "machine.json") << machine.dump(2) << "\n";
  const auto configCopy = o.outDir / "config.json";
  std::error_code same;
  if (!std::filesystem::equivalent(o.config, configCopy, same)) {
    std::filesystem::copy_file(o.config, configCopy,
                               std::filesystem::copy_options::overwrite_existing);
  }

  std::cerr << "bench " << config.name << ": " << pending.size() << " of " << selected
            << " points to run -> " << o.outDir.string() << "\n";
  Progress progress(pending.size(), isatty(STDERR_FILENO) != 0);
  std::optional<LoadedScene> loaded;
  std::size_t failed = 0;
  for (std::size_t i = 0; i < pending.size(); ++i) {
    const BenchPoint& p = *pending[i];
    progress.begin(i, describePoint(config, p));
    Record record;
    if (o.isolate) {
      std::vector<std::string> args = {
          "volflow", "bench", o.config.string(), "-o", o.outDir.string(), "--worker", p.id};
      if (o.repeats > 0) {
        args.push_back("--repeats");
        args.push_back(std::to_string(o.repeats));
      }
      if (o.saveImages) args.push_back("--save-images");
      const std::size_t before = readRecords(jsonl, nullptr).size();
      const std::string problem = runChild(args, o.timeoutSeconds);
      const auto after = readRecords(jsonl, nullptr);
      if (problem.empty() && after.size() > before && after.back().value("point", "") == p.id) {
        record = after.back();
      } else {
        record = baseRecord(config, p, machine);
        record["error"] = problem.empty() ? "the child process recorded nothing" : problem;
        appendRecord(jsonl, record);
      }
    } else {
      if (!loaded || loaded->index != p.scene) {
        loaded.reset();  // free the previous scene before loading the next
        progress.begin(i, "loading " + config.scenes[p.scene].name);
        loaded = loadScene(config.scenes[p.scene], p.scene);
        progress.begin(i, describePoint(config, p));
      }
      record = runPoint(config, p, *loaded, references, o.outDir / "images", machine);
      appendRecord(jsonl, record);
    }
    if (record.value("status", "") == "failed") ++failed;
    writeRecordsCsv(latestPerPoint(readRecords(jsonl, nullptr)), csv);
    progress.end(i + 1, summaryOf(record));
  }
  loaded.reset();
  if (pending.empty()) writeRecordsCsv(latestPerPoint(readRecords(jsonl, nullptr)), csv);

  std::cerr << "bench " << config.name << ": " << (pending.size() - failed) << " recorded, "
            << failed << " failed; results in " << jsonl.string() << " and " << csv.string()
            << "\n";
  if (o.charts) makeCharts(o.outDir);
  return o.failOnError && failed > 0 ? 1 : 0;
}

}  // namespace vf::bench
