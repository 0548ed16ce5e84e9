// `volflow render`: scene -> data -> renderer -> image file(s), with optional run statistics.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "apps/progress_line.h"
#include "datasets/scene_loader.h"
#include "datasets/scene_overrides.h"
#include "distributed/mpi_runtime.h"
#include "distributed/rank_render.h"
#include "engine/atomic_file.h"
#include "engine/error.h"
#include "engine/flow_graph.h"
#include "engine/image_io.h"
#include "engine/memory_budget.h"
#include "engine/renderer.h"
#include "engine/scene.h"
#include "engine/stats.h"
#include "engine/stats_json.h"
#include "engine/threads.h"
#include "passes/render_methods.h"

namespace vf::app {
namespace {

using Json = nlohmann::json;

constexpr const char* kWhere = "command line";
// Frames held at once by --frames: the one rendering and the one being written.
constexpr int kFramesHeld = 2;

struct RenderArgs {
  std::string scene;
  std::string output = "volflow.png";
  std::string size;
  std::string stats;
  int frames = 1;
  double orbitDeg = 360.0;
  // (render option key, value) from the flags, applied after the scene's "render" block. Each key
  // is set once, so the order only matters for --tiles then --tile-size (the size wins).
  std::vector<std::pair<std::string, std::string>> options;
  std::vector<std::string> extraOptions;  // --option KEY=VALUE
  SceneOverrides overrides;               // --field, --colormap, --view, ...
  std::string background;                 // --background, for PNG output
};

// "512x384" -> (512, 384); the range check is validateImageSize's.
std::pair<int, int> parseSize(const std::string& text) {
  const std::size_t x = text.find('x');
  auto number = [&](const std::string& part) {
    std::size_t used = 0;
    long long v = 0;
    try {
      v = std::stoll(part, &used);
    } catch (...) {
      used = 0;
    }
    if (part.empty() || used != part.size()) {
      throw UsageError("--size '" + text + "': expected WIDTHxHEIGHT, e.g. 512x512");
    }
    return static_cast<int>(std::max<long long>(std::min<long long>(v, 1LL << 30), -1));
  };
  if (x == std::string::npos) throw UsageError("--size '" + text + "': expected WIDTHxHEIGHT");
  return {number(text.substr(0, x)), number(text.substr(x + 1))};
}

// out.png -> out_0007.png for frame 7 of a sequence.
std::filesystem::path framePath(const std::filesystem::path& output, int frame, int frames) {
  if (frames == 1) return output;
  char index[16];
  std::snprintf(index, sizeof index, "_%04d", frame);
  return output.parent_path() / (output.stem().string() + index + output.extension().string());
}

// Every option of the table, set or default, with its JSON type.
Json optionsJson(const RenderOptions& options) {
  Json j = Json::object();
  for (const auto& option : renderOptionValues(options)) {
    std::visit([&j, &option](const auto& v) { j[option.first] = v; }, option.second);
  }
  return j;
}

Json rankRowJson(const dist::RankStatsRow& row) {
  return {{"load_seconds", row.loadSeconds},
          {"setup_seconds", row.setupSeconds},
          {"render_seconds", row.renderSeconds},
          {"composite_seconds", row.compositeSeconds},
          {"wait_seconds", row.waitSeconds},
          {"bytes_sent", row.bytesSent},
          {"messages_sent", row.messagesSent},
          {"peak_rss_bytes", row.peakResidentBytes},
          {"rank_volume_bytes", row.rankVolumeBytes},
          {"file_bytes_read", row.fileBytesRead},
          {"tiles", row.tiles},
          {"cells_owned", row.cellsOwned},
          {"cells_held", row.cellsHeld},
          {"cells_duplicated_fraction",
           row.cellsOwned > 0 ? static_cast<double>(row.cellsHeld - row.cellsOwned) / row.cellsOwned
                              : 0.0},
          {"redistribution_bytes_received", row.redistributionBytesReceived}};
}

// 1 - mean / max of one figure over the ranks (0 when every rank took no time).
double imbalance(const std::vector<dist::RankStatsRow>& rows, double dist::RankStatsRow::*field) {
  double sum = 0.0, most = 0.0;
  for (const auto& r : rows) {
    sum += r.*field;
    most = std::max(most, r.*field);
  }
  return most > 0.0 ? 1.0 - sum / static_cast<double>(rows.size()) / most : 0.0;
}

// The same render on every MPI rank (distributed/rank_render.h); rank 0 writes the frames, all
// renamed into place only once every frame is written, and the stats.
void runRenderOnRanks(const RenderArgs& args, const Scene& scene, const RenderOptions& options) {
  dist::RankRequest request;
  request.scene = scene;
  request.builtInScene = args.scene.empty();
  request.options = options;
  std::string sceneText = "<built-in>";
  if (!args.scene.empty()) {
    std::ifstream in(args.scene, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    sceneText = text.str();
  }
  request.agreement = sceneText + "\n" + optionsJson(options).dump() + "\n" +
                      std::to_string(scene.widthPx) + "x" + std::to_string(scene.heightPx) + " " +
                      std::to_string(args.frames) + " " + std::to_string(args.orbitDeg);
  // As apps/main.cpp reports a RankFailure, in one write.
  request.reportFailure = [](const std::string& message) {
    std::cerr << ("volflow: error: " + message + "\n") << std::flush;
  };
  const int frames = args.frames;
  request.cameras = [&](const Camera& camera) {
    std::vector<Camera> cameras;
    for (int f = 0; f < frames; ++f) {
      cameras.push_back(frames == 1 ? camera
                                    : orbitCamera(camera, args.orbitDeg * f / frames, 0.0));
    }
    return cameras;
  };
  const std::filesystem::path output = args.output;
  dist::renderOnRanks(request, [&](const dist::RankResult& result) {
    std::vector<std::unique_ptr<AtomicFile>> files;
    for (int f = 0; f < frames; ++f) {
      files.push_back(std::make_unique<AtomicFile>(framePath(output, f, frames)));
      writeImageFile(result.images[static_cast<std::size_t>(f)], files.back()->temporaryPath());
    }
    double total = 0.0;
    for (const double seconds : result.frameSeconds) total += seconds;
    std::unique_ptr<AtomicFile> statsFile;
    if (!args.stats.empty()) {
      Json j;
      j["scene"] = scene.sourceName;
      j["image"] = {{"width", scene.widthPx}, {"height", scene.heightPx}};
      j["options"] = optionsJson(options);
      j["threads"] = maxConcurrency();
      j["ranks"] = result.ranks;
      if (result.tets > 0) j["data"] = {{"tets", result.tets}};
      if (result.voxels > 0) j["data"] = {{"voxels", result.voxels}};
      j["setup"] = runStatsJson(result.setupStats);
      Json frameList = Json::array();
      for (int f = 0; f < frames; ++f) {
        Json fj = runStatsJson(result.frameStats[static_cast<std::size_t>(f)]);
        fj["file"] = framePath(output, f, frames).string();
        fj["render_seconds"] = result.frameSeconds[static_cast<std::size_t>(f)];
        frameList.push_back(fj);
      }
      j["frames"] = frameList;
      Json rows = Json::array();
      for (std::size_t r = 0; r < result.rankRows.size(); ++r) {
        Json row = rankRowJson(result.rankRows[r]);
        row["rank"] = r;
        rows.push_back(row);
      }
      j["rank_stats"] = rows;
      j["summary"] = {
          {"frames", frames},
          {"mean_render_seconds", total / frames},
          {"rank_render_imbalance", imbalance(result.rankRows, &dist::RankStatsRow::renderSeconds)},
          {"peak_rss_bytes", peakResidentBytes()}};
      std::int64_t owned = 0, held = 0;
      for (const auto& r : result.rankRows) {
        owned += r.cellsOwned;
        held += r.cellsHeld;
      }
      if (owned > 0) {
        j["summary"]["cells_duplicated_fraction"] = static_cast<double>(held - owned) / owned;
      }
      statsFile = std::make_unique<AtomicFile>(args.stats);
      std::ofstream out(statsFile->temporaryPath(), std::ios::binary);
      out << j.dump(2) << "\n";
      out.flush();
      if (!out) throw DataError(args.stats + ": cannot write");
    }
    for (auto& file : files) file->commit();
    if (statsFile) statsFile->commit();
    std::cout << "volflow: wrote " << framePath(output, 0, frames).string()
              << (frames > 1 ? " ... " + framePath(output, frames - 1, frames).string() : "")
              << " (" << scene.widthPx << "x" << scene.heightPx << ", " << toString(options.method)
              << ", " << result.ranks << " ranks, " << total / frames << " s per frame)\n";
  });
}

void runRender(const RenderArgs& args) {
  if (args.frames < 1) throw UsageError("--frames must be at least 1");
  if (!std::isfinite(args.orbitDeg)) throw UsageError("--orbit must be a finite number of degrees");
  const std::filesystem::path output = args.output;
  checkWritableImagePath(output);

  std::optional<glm::dvec3> background;
  if (!args.background.empty()) background = parseBackgroundColor(args.background);
  Scene scene = args.scene.empty()        ? builtInScene()
                : isSceneFile(args.scene) ? parseSceneFile(args.scene)
                                          : dataFileScene(args.scene);
  applyTransferFunctionOverrides(scene, args.overrides);
  RenderOptions options = scene.render;
  for (const auto& [key, value] : args.options) setRenderOption(options, key, value, kWhere);
  for (const std::string& kv : args.extraOptions) {
    const std::size_t eq = kv.find('=');
    if (eq == std::string::npos) throw UsageError("--option '" + kv + "': expected KEY=VALUE");
    setRenderOption(options, kv.substr(0, eq), kv.substr(eq + 1), kWhere);
  }
  if (!args.size.empty()) {
    const auto [w, h] = parseSize(args.size);
    validateImageSize(w, h, kWhere);
    scene.widthPx = w;
    scene.heightPx = h;
  }
  validateImageSize(scene.widthPx, scene.heightPx, scene.sourceName);
  if (options.distribute != DistributeMode::Off && dist::launchedByMpi()) {
    runRenderOnRanks(args, scene, options);  // checks the request on every rank, reports once
    return;
  }
  dist::checkDistributable(scene, args.scene.empty(), options);

  const ThreadLimit threadLimit(options.threads);
  const Stopwatch loadWatch;
  const SceneData data = args.scene.empty() ? loadBuiltInData(scene, options.maxMemoryBytes)
                                            : loadSceneData(scene, options.maxMemoryBytes);
  const double loadSeconds = loadWatch.seconds();
  const Camera camera = applyCameraOverrides(sceneCamera(scene, data), args.overrides, data.bounds);
  validateCamera(camera, scene.sourceName.c_str());

  RunStats setupStats;
  setupStats.add("load", loadSeconds);
  const Stopwatch setupWatch;
  const auto renderer = makeRenderer(data, options, setupStats);
  const double setupSeconds = setupWatch.seconds();
  const std::size_t footprintBytes = renderFootprintBytes(
      data, *renderer, std::min(args.frames, kFramesHeld), scene.widthPx, scene.heightPx);
  setupStats.count("footprint_bytes", static_cast<int64_t>(footprintBytes));
  checkMemoryBudget(footprintBytes, options.maxMemoryBytes,
                    scene.sourceName + ": render (data, setup and images)");

  const int frames = args.frames;
  std::vector<Camera> cameras;
  for (int f = 0; f < frames; ++f) {
    cameras.push_back(frames == 1 ? camera : orbitCamera(camera, args.orbitDeg * f / frames, 0.0));
  }
  // Every frame goes to a temporary first; all are renamed into place only once every frame has
  // rendered and been written, so a failure leaves no output and clobbers nothing.
  std::vector<std::unique_ptr<AtomicFile>> files;
  for (int f = 0; f < frames; ++f) {
    files.push_back(std::make_unique<AtomicFile>(framePath(output, f, frames)));
  }
  std::vector<Image> images(frames);
  std::vector<RunStats> frameStats(frames);
  std::vector<double> renderSeconds(frames, 0.0), writeSeconds(frames, 0.0);
  std::vector<double> startAt(frames, 0.0), doneAt(frames, 0.0);
  const Stopwatch wall;
  auto render = [&](std::size_t f) {
    startAt[f] = wall.seconds();
    const Stopwatch watch;
    images[f] =
        renderer->renderFrame(View(cameras[f], scene.widthPx, scene.heightPx), frameStats[f]);
    renderSeconds[f] = watch.seconds();
  };
  std::string extension = output.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const bool flatten = background && extension == ".png";
  ProgressLine progress(frames);
  auto write = [&](std::size_t f) {
    const Stopwatch watch;
    writeImageFile(flatten ? overBackground(images[f], *background) : images[f],
                   files[f]->temporaryPath());
    progress.frameDone();
    images[f] = Image();
    writeSeconds[f] = watch.seconds();
    doneAt[f] = wall.seconds();
  };
  RunStats pipelineStats;
  if (frames == 1) {
    render(0);
    write(0);
  } else {
    // Rendering frame n + 1 overlaps writing frame n, and no more: a frame already uses every
    // worker, and two frames rendering at once only fight for the caches (each took 1.7-1.9x
    // as long). At most two frames are held at once.
    FlowGraph graph;
    FlowGraph::SourceOptions frameOptions;
    frameOptions.maxInFlight = kFramesHeld;
    auto frameNumbers = graph.source(
        static_cast<std::size_t>(frames), [](std::size_t f) { return f; }, frameOptions);
    auto rendered = graph.map(frameNumbers, "render", 1, [&](std::size_t& f) {
      render(f);
      return f;
    });
    graph.sink(graph.inOrder(rendered), "write", 1, [&](std::size_t& f) { write(f); });
    graph.run(&pipelineStats);
  }
  const double wallSeconds = wall.seconds();
  progress.finish();
  for (auto& file : files) file->commit();

  const double tets = data.mesh ? static_cast<double>(data.mesh->tets.size()) : 0.0;
  double renderTotal = 0.0;
  for (int f = 0; f < frames; ++f) {
    renderTotal += renderSeconds[f];
    if (tets > 0.0 && renderSeconds[f] > 0.0) {
      frameStats[f].values["tets_per_second"] = tets / renderSeconds[f];
    }
  }
  std::cout << "volflow: wrote " << framePath(output, 0, frames).string()
            << (frames > 1 ? " ... " + framePath(output, frames - 1, frames).string() : "") << " ("
            << scene.widthPx << "x" << scene.heightPx << ", " << toString(options.method) << ", "
            << renderTotal / frames << " s per frame)\n";

  if (args.stats.empty()) return;
  Json j;
  j["scene"] = scene.sourceName;
  j["image"] = {{"width", scene.widthPx}, {"height", scene.heightPx}};
  j["options"] = optionsJson(options);
  j["threads"] = maxConcurrency();
  if (data.mesh) {
    j["data"] = {{"tets", data.mesh->tets.size()}, {"vertices", data.mesh->positions.size()}};
  } else if (data.volume) {
    j["data"] = {{"voxels", data.volume->voxels.size()}};
  }
  j["setup"] = runStatsJson(setupStats);
  j["setup"]["seconds_total"] = setupSeconds;
  Json frameList = Json::array();
  for (int f = 0; f < frames; ++f) {
    Json fj = runStatsJson(frameStats[f]);
    fj["file"] = framePath(output, f, frames).string();
    fj["render_seconds"] = renderSeconds[f];
    fj["write_seconds"] = writeSeconds[f];
    fj["latency_seconds"] = doneAt[f] - startAt[f];
    frameList.push_back(fj);
  }
  j["frames"] = frameList;
  Json summary;
  summary["frames"] = frames;
  summary["wall_seconds"] = wallSeconds;
  summary["mean_render_seconds"] = renderTotal / frames;
  summary["sustained_fps"] = wallSeconds > 0.0 ? frames / wallSeconds : 0.0;
  if (tets > 0.0 && renderTotal > 0.0) summary["tets_per_second"] = tets * frames / renderTotal;
  RunStats all;
  for (const RunStats& s : frameStats) all.merge(s);
  summary["thread_busy_seconds"] = all.threadBusySeconds;
  summary["load_imbalance"] = all.loadImbalance();
  if (frames > 1) summary["pipeline"] = runStatsJson(pipelineStats);
  summary["peak_rss_bytes"] = peakResidentBytes();
  j["summary"] = summary;
  writeFileAtomically(args.stats, j.dump(2) + "\n");
}

}  // namespace

void addRenderCommand(CLI::App& root) {
  auto args = std::make_shared<RenderArgs>();
  auto* sub = root.add_subcommand(
      "render",
      "Render a scene (tetrahedral mesh or volume) to a PNG (8-bit, straight alpha) or EXR "
      "(float, premultiplied). Without a scene, renders the built-in SPX-style scene.");
  sub->add_option("scene", args->scene,
                  "Scene JSON file, or a mesh or volume file to render as it is (default: the "
                  "built-in scene)");
  sub->add_option("-o,--output", args->output,
                  "Output image, .png or .exr (default volflow.png); with --frames N the files "
                  "are NAME_0000.EXT ... NAME_{N-1}.EXT");
  sub->add_option("--size", args->size, "Image size WIDTHxHEIGHT (overrides the scene's image)");
  sub->add_option("--stats", args->stats, "Write run statistics (JSON) to this file");
  sub->add_option("--frames", args->frames, "Render N frames orbiting the focal point");
  sub->add_option("--orbit", args->orbitDeg,
                  "Degrees the N frames turn about view_up in total (default 360)");
  // The flags and the --option keys come from the one option table (engine/render_options.h).
  std::string otherKeys;
  for (const OptionSpec& spec : renderOptionTable()) {
    const std::string key = spec.key;
    if (spec.flag == nullptr) {
      otherKeys += "\n  " + key + ": " + optionHelp(spec);
      continue;
    }
    sub->add_option_function<std::string>(
        spec.flag,
        [args, key](const std::string& value) { args->options.emplace_back(key, value); },
        optionHelp(spec));
  }
  sub->add_option(
         "--option", args->extraOptions,
         "Any render option as KEY=VALUE (repeatable); besides the flags' keys:" + otherKeys)
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  SceneOverrides& o = args->overrides;
  sub->add_option("--field", o.field, "Point field to render (default: the first)");
  sub->add_option("--colormap", o.colorMap,
                  "ParaView colour map: a built-in preset name ('Cool to Warm', 'Viridis "
                  "(matplotlib)', ...) or a preset .json file ParaView exported");
  sub->add_option("--opacity", o.opacity,
                  "Opacity: ramp (0 to 1 over the range) or s:a,s:a,... in the field's units");
  sub->add_option("--azimuth", o.azimuthDeg, "Turn the camera about view-up by DEG degrees");
  sub->add_option("--elevation", o.elevationDeg, "Tilt the camera up by DEG degrees");
  sub->add_option("--zoom", o.zoom, "Zoom by a factor (2: twice as close)");
  sub->add_option("--view", o.view, "Look along +x|-x|+y|-y|+z|-z, framing the data");
  sub->add_option("--background", args->background,
                  "PNG background: white, black, #rrggbb or r,g,b (EXR stays premultiplied)");
  sub->callback([args] { runRender(*args); });
}

}  // namespace vf::app
