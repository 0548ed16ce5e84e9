#include "bench/harness/point_run.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <fstream>
#include <map>
#include <new>
#include <numeric>
#include <optional>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include "bench/harness/peer.h"
#include "engine/error.h"
#include "engine/image_io.h"
#include "engine/renderer.h"
#include "engine/stats.h"
#include "engine/threads.h"
#include "passes/render_methods.h"

namespace vf::bench {
namespace {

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

std::int64_t nonFinitePixels(const Image& image) {
  std::int64_t count = 0;
  for (const auto& px : image.pixels) {
    count +=
        !(std::isfinite(px.r) && std::isfinite(px.g) && std::isfinite(px.b) && std::isfinite(px.a));
  }
  return count;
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

// The fields every finished run records, ours or a peer's: frame times and throughput, the image
// checked for NaNs and kept when asked, and its accuracy. `stage` follows the step in progress so
// that an error names it.
void recordFramesAndImage(Record& r, const BenchConfig& config, const BenchPoint& p,
                          const LoadedScene& scene, ReferenceCache& references,
                          const std::vector<double>& frameSeconds, const Image& image,
                          const std::filesystem::path& outDir, std::int64_t samples,
                          std::string& stage) {
  const Spread frame = spreadOf(frameSeconds);
  r["frame_seconds"] = spreadRecord(frame, true);
  r["frame_seconds_all"] = frameSeconds;
  const double median = frame.median > 0.0 ? frame.median : 1e-300;
  if (scene.data.mesh) {
    r["tets_per_second"] = static_cast<double>(scene.data.mesh->tetCount()) / median;
  }
  if (scene.data.volume) {
    r["voxels_per_second"] = static_cast<double>(scene.data.volume->voxelCount()) / median;
  }
  if (samples >= 0) r["samples_per_second"] = static_cast<double>(samples) / median;
  r["pixels_per_second"] = static_cast<double>(p.widthPx) * p.heightPx / median;
  const std::int64_t nonFinite = nonFinitePixels(image);
  r["nonfinite_pixels"] = nonFinite;
  if (p.saveImages) {
    stage = "saving the image";
    const std::filesystem::path relative = std::filesystem::path("images") / (p.id + ".exr");
    std::filesystem::create_directories(outDir / "images");
    writeImage(image, outDir / relative);
    r["image"] = relative.string();
  }
  if (p.accuracy) {
    stage = "reference";
    addAccuracy(r, config, p, scene, references, image, nonFinite);
  }
}

// A point with a "peer" setting: VTK renders the scene (bench/harness/peer.h), timed by the peer
// itself around each render; the record has the same fields where they apply.
void runPeerPoint(Record& r, const BenchConfig& config, const BenchPoint& p,
                  const LoadedScene& scene, ReferenceCache& references,
                  const std::filesystem::path& outDir, std::string& stage) {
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
  const PeerRun run = runPeer(request, scene.data, scene.camera, outDir / "peer-work" / p.id);
  if (!run.unavailable.empty()) {
    r["status"] = "skipped";
    r["error"] = run.unavailable;
    return;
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
  recordFramesAndImage(r, config, p, scene, references, run.frameSeconds, run.image, outDir, -1,
                       stage);
}

// The frames of one point in this process, and what they measured.
struct TimedFrames {
  std::vector<double> seconds;
  std::vector<RunStats> stats;
  RunStats setupStats;
  double setupSeconds = 0.0;
  int warmupsDone = 0;
  int effectiveThreads = 0;
  bool identical = true;  // every timed frame's image equals the first, bit for bit
  std::optional<Image> image;
};

TimedFrames timeFrames(const BenchPoint& p, const LoadedScene& scene, const RenderOptions& options,
                       std::string& stage) {
  TimedFrames out;
  const View view(scene.camera, p.widthPx, p.heightPx);
  const ThreadLimit limit(p.threads);
  out.effectiveThreads = maxConcurrency();
  stage = "setup";
  const Stopwatch setupWatch;
  const auto renderer = makeRenderer(scene.data, options, out.setupStats);
  out.setupSeconds = setupWatch.seconds();

  stage = "frame";
  double estimate = 0.0;
  for (; out.warmupsDone < p.warmup; ++out.warmupsDone) {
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
    if (i == 0 && out.warmupsDone == 0) estimate = t;
    if (i == 0 && p.maxSecondsPerPoint > 0.0 && estimate > 0.0) {
      const int affordable = static_cast<int>(p.maxSecondsPerPoint / estimate);
      repeats = std::clamp(affordable, 1, p.repeats);
    }
    out.seconds.push_back(t);
    out.stats.push_back(std::move(stats));
    if (!out.image) {
      out.image = std::move(frame);
    } else if (frame.width != out.image->width || frame.height != out.image->height ||
               std::memcmp(frame.pixels.data(), out.image->pixels.data(),
                           frame.pixels.size() * sizeof(frame.pixels[0])) != 0) {
      out.identical = false;
    }
  }
  return out;
}

// Each phase's spread over the frames (a phase missing from a frame counts 0 there).
Record phaseSpreads(const std::vector<RunStats>& frames) {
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
  return phaseRecord;
}

void runOwnPoint(Record& r, const BenchConfig& config, const BenchPoint& p,
                 const LoadedScene& scene, ReferenceCache& references,
                 const std::filesystem::path& outDir, std::string& stage) {
  const RenderOptions options = resolveOptions(scene.scene, p);
  r["params"] = optionsRecord(options);
  const bool peakResets = resetPeakMemory();
  const std::size_t rssBefore = procStatusBytes("VmRSS");
  const TimedFrames frames = timeFrames(p, scene, options, stage);
  const std::size_t peak = peakResets ? procStatusBytes("VmHWM") : peakResidentBytes();
  if (!frames.image) throw UsageError("no timed frame (repeats must be >= 1)");

  r["status"] = "ok";
  r["threads_effective"] = frames.effectiveThreads;
  r["warmup"] = frames.warmupsDone;
  r["repeats"] = static_cast<int>(frames.seconds.size());
  r["setup_seconds"] = frames.setupSeconds;
  r["setup_phases"] = mapRecord(frames.setupStats.seconds);
  r["setup_counts"] = mapRecord(frames.setupStats.counts);
  r["setup_values"] = mapRecord(frames.setupStats.values);

  // The repeat whose time is the median stands for the run's counts, busy times and tiles.
  std::vector<std::size_t> order(frames.stats.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return frames.seconds[a] < frames.seconds[b]; });
  const RunStats& typical = frames.stats[order[order.size() / 2]];
  r["phase_seconds"] = phaseSpreads(frames.stats);
  r["counts"] = mapRecord(typical.counts);
  r["values"] = mapRecord(typical.values);

  Record memory;
  memory["peak_bytes"] = peak;
  memory["before_bytes"] = rssBefore;
  memory["growth_bytes"] = peak > rssBefore ? peak - rssBefore : 0;
  memory["scene_bytes"] = scene.info.value("bytes", std::size_t{0});
  memory["peak_is_per_run"] = peakResets;
  r["memory"] = memory;

  std::vector<double> imbalance;
  for (const auto& f : frames.stats) imbalance.push_back(f.loadImbalance());
  r["load_imbalance"] = spreadRecord(spreadOf(imbalance), false);
  r["thread_busy_seconds"] = typical.threadBusySeconds;
  if (!typical.workItemSeconds.empty()) {
    const Spread items = spreadOf(typical.workItemSeconds);
    Record w = spreadRecord(items, true);
    w["count"] = typical.workItemSeconds.size();
    w["sum"] = std::accumulate(typical.workItemSeconds.begin(), typical.workItemSeconds.end(), 0.0);
    r["work_items"] = w;
    r["work_item_seconds"] = typical.workItemSeconds;
  }
  r["repeat_images_identical"] = frames.identical;
  const auto samples = typical.counts.find("samples");
  recordFramesAndImage(r, config, p, scene, references, frames.seconds, *frames.image, outDir,
                       samples == typical.counts.end() ? -1 : samples->second, stage);
}

}  // namespace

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
  if (const double load = loadAverage(); load >= 0.0) r["load_average"] = load;
  r["settings"] =
      mapRecord(std::map<std::string, std::string>(p.settings.begin(), p.settings.end()));
  r["threads"] = p.threads;
  r["width"] = p.widthPx;
  r["height"] = p.heightPx;
  r["scene_def"] = spec.definition;
  r["machine"] = machine;
  return r;
}

Record runPoint(const BenchConfig& config, const BenchPoint& p, const LoadedScene& scene,
                ReferenceCache& references, const std::filesystem::path& outDir,
                const Record& machine) {
  Record r = baseRecord(config, p, machine);
  if (!scene.error.empty()) {
    r["status"] = scene.absent ? "skipped" : "failed";
    r["error"] = scene.error;
    return r;
  }
  r["scene_info"] = scene.info;
  std::string stage = "options";
  try {
    if (!settingOr(p, "peer", "").empty()) {
      runPeerPoint(r, config, p, scene, references, outDir, stage);
    } else {
      runOwnPoint(r, config, p, scene, references, outDir, stage);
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

}  // namespace vf::bench
