// Micro-benchmarks of the bricks method's two hot passes, on 2 threads:
//  - casting throughput in samples per second: a 256^3 procedural volume (Marschner-Lobb) at
//    1024^2, step 1 voxel, with and without empty-brick skipping;
//  - pipeline blending of a 1024^2 frame through 8 and 64 stages against a memcpy of the same bytes
//    in the same run (bytes read from the sub-images per frame);
//  - an orbit of 36 frames (10 degrees apart) with 8 and 64 bricks: sustained frames per second
//    and the latency of each frame (render only; `volflow render --frames 36` adds the writing).
// Run: build/<dir>/bench/bricks_bench [--benchmark_filter=...]; setup is outside the timed loops.
#include <algorithm>
#include <cstring>
#include <ctime>
#include <memory>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <oneapi/tbb/parallel_for.h>

#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "engine/renderer.h"
#include "engine/threads.h"
#include "passes/bricks/bricks_types.h"
#include "passes/render_methods.h"

namespace vf {
namespace {

constexpr int kThreads = 2;
constexpr int kVolumeSide = 256;
constexpr int kImageSide = 1024;

// dense: every scalar visible (faint, so rays rarely saturate); sparse: scalars below 0.35 are
// invisible, which makes the top bricks of the Marschner-Lobb volume empty.
TransferFunction benchTransfer(bool sparse, double unitDistance) {
  std::vector<ColorNode> color = {
      {0.0, {0.2, 0.3, 0.9}}, {0.5, {0.9, 0.9, 0.9}}, {1.0, {0.9, 0.1, 0.1}}};
  std::vector<OpacityNode> opacity =
      sparse ? std::vector<OpacityNode>{{0.0, 0.0}, {0.35, 0.0}, {0.6, 0.05}, {1.0, 0.2}}
             : std::vector<OpacityNode>{{0.0, 0.01}, {0.6, 0.03}, {1.0, 0.1}};
  return TransferFunction(std::move(color), std::move(opacity), unitDistance, "bench");
}

// Arguments: bricks per axis, sparse transfer function (0/1), skip empty bricks (0/1), and the
// unit distance in voxels (1: the opacity correction is the identity; 2: it costs a pow).
void BM_BrickCasting(benchmark::State& state) {
  const ThreadLimit limit(kThreads);
  const int bricks = static_cast<int>(state.range(0));
  const bool sparse = state.range(1) != 0;
  const bool skip = state.range(2) != 0;
  const double unitVoxels = static_cast<double>(state.range(3));
  const Volume volume = makeMarschnerLobbVolume(kVolumeSide);
  BrickOptions options;
  options.bricksX = options.bricksY = options.bricksZ = bricks;
  options.stepVoxels = 1.0;
  const detail::BricksSetup setup = detail::makeBricksSetup(
      volume, benchTransfer(sparse, unitVoxels * volume.spacing.x), options);
  const View view(frameBounds(volumeBounds(volume)), kImageSide, kImageSide);
  const std::vector<int> order = detail::visibilityOrder(setup.grid, view);
  std::int64_t samples = 0;
  double cpuSeconds = 0.0, wallSeconds = 0.0;
  for (auto _ : state) {
    RunStats stats;
    const std::clock_t cpu0 = std::clock();
    const Stopwatch wall;
    auto subs = detail::castBricks(setup, view, order, skip, stats);
    benchmark::DoNotOptimize(subs.data());
    wallSeconds += wall.seconds();
    cpuSeconds += static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
    samples += stats.counts["samples"];
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
  // On a shared machine the wall-clock rate depends on the other load; the rate per second of
  // this process's CPU time (both threads summed) times the thread count is what 2 idle cores
  // would give if the threads scale (they share nothing but the read-only volume).
  state.counters["samples_per_cpu_s"] = static_cast<double>(samples) / cpuSeconds;
  state.counters["cores_busy"] = cpuSeconds / wallSeconds;
  state.counters["cpu_s_per_frame"] = cpuSeconds / static_cast<double>(state.iterations());
  state.counters["samples_per_frame"] = static_cast<double>(samples) / state.iterations();
}
BENCHMARK(BM_BrickCasting)
    ->ArgNames({"bricks", "sparse", "skip", "unit"})
    ->Args({2, 0, 1, 1})
    ->Args({2, 0, 1, 2})
    ->Args({4, 0, 1, 2})
    ->Args({4, 1, 0, 2})
    ->Args({4, 1, 1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

// Full-frame sub-images, as Sepia-2's 1024^2 super-image base planes.
struct BlendInput {
  std::vector<detail::SubImage> subs;
  std::vector<const detail::SubImage*> ordered;
  std::size_t bytes = 0;
};

BlendInput makeBlendInput(int stages) {
  BlendInput in;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(0.0f, 0.2f);
  const std::size_t n = static_cast<std::size_t>(kImageSide) * kImageSide;
  for (int s = 0; s < stages; ++s) {
    detail::SubImage sub;
    sub.brick = s;
    sub.rect = {0, 0, kImageSide, kImageSide};
    sub.pixels.reset(new glm::vec4[n]);
    const float a = unit(rng);
    for (std::size_t p = 0; p < n; ++p) sub.pixels[p] = glm::vec4(0.5f * a, 0.3f * a, 0.1f * a, a);
    in.bytes += n * sizeof(glm::vec4);
    in.subs.push_back(std::move(sub));
  }
  for (const auto& s : in.subs) in.ordered.push_back(&s);
  return in;
}

// Arguments: stages, schedule (0 pipeline, 1 tree, 2 memcpy of the same bytes on the same threads).
void BM_Blending(benchmark::State& state) {
  const ThreadLimit limit(kThreads);
  const int stages = static_cast<int>(state.range(0));
  const int mode = static_cast<int>(state.range(1));
  const BlendInput in = makeBlendInput(stages);
  const std::size_t frameBytes = static_cast<std::size_t>(kImageSide) * kImageSide * 16;
  std::unique_ptr<char[]> target(new char[frameBytes]);
  std::memset(target.get(), 0, frameBytes);
  for (auto _ : state) {
    if (mode == 2) {
      // Each sub-image copied into one frame-sized target, strip by strip on every thread.
      constexpr std::size_t kChunk = std::size_t{1} << 17;
      for (const auto& sub : in.subs) {
        const char* src = reinterpret_cast<const char*>(sub.pixels.get());
        oneapi::tbb::parallel_for(std::size_t{0}, frameBytes / kChunk, [&](std::size_t c) {
          std::memcpy(target.get() + c * kChunk, src + c * kChunk, kChunk);
        });
      }
      benchmark::DoNotOptimize(target.get());
      benchmark::ClobberMemory();
    } else {
      Image frame = mode == 0 ? detail::blendPipeline(in.ordered, kImageSide, kImageSide, nullptr)
                              : detail::blendTree(in.ordered, kImageSide, kImageSide, nullptr);
      benchmark::DoNotOptimize(frame.pixels.data());
    }
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(in.bytes) * state.iterations());
}
BENCHMARK(BM_Blending)
    ->ArgNames({"stages", "mode"})
    ->Args({8, 0})
    ->Args({8, 1})
    ->Args({8, 2})
    ->Args({64, 0})
    ->Args({64, 1})
    ->Args({64, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

// Arguments: bricks per axis (2: 8 bricks, 4: 64 bricks). One iteration is the whole orbit of 36
// frames on the 256^3 volume at 1024^2 with the sparse transfer function (empty bricks skipped, as
// the method does); counters: sustained fps, and per-frame latency median / max in ms, with the
// casting and blending parts of the median frame.
void BM_Orbit(benchmark::State& state) {
  constexpr int kFrames = 36;
  const ThreadLimit limit(kThreads);
  const int bricks = static_cast<int>(state.range(0));
  SceneData data;
  Volume volume = makeMarschnerLobbVolume(kVolumeSide);
  data.bounds = volumeBounds(volume);
  data.transferFunction = benchTransfer(true, 2.0 * volume.spacing.x);
  data.volume = std::make_shared<const Volume>(std::move(volume));
  RenderOptions options;
  options.method = MethodKind::Bricks;
  options.bricks.bricksX = options.bricks.bricksY = options.bricks.bricksZ = bricks;
  options.bricks.stepVoxels = 1.0;
  RunStats setupStats;
  const auto renderer = makeRenderer(data, options, setupStats);
  const Camera start = frameBounds(data.bounds);
  std::vector<double> latency, casting, blending;
  double wallSeconds = 0.0;
  for (auto _ : state) {
    const Stopwatch wall;
    for (int f = 0; f < kFrames; ++f) {
      RunStats stats;
      const Stopwatch frame;
      Image image = renderer->renderFrame(
          View(orbitCamera(start, 360.0 * f / kFrames, 0.0), kImageSide, kImageSide), stats);
      benchmark::DoNotOptimize(image.pixels.data());
      latency.push_back(frame.seconds());
      casting.push_back(stats.seconds["brick_casting"]);
      blending.push_back(stats.seconds["blending"]);
    }
    wallSeconds += wall.seconds();
  }
  std::vector<std::size_t> order(latency.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return latency[a] < latency[b]; });
  const std::size_t median = order[order.size() / 2];
  state.counters["fps"] = static_cast<double>(latency.size()) / wallSeconds;
  state.counters["latency_ms_median"] = 1e3 * latency[median];
  state.counters["latency_ms_max"] = 1e3 * latency[order.back()];
  state.counters["cast_ms_median_frame"] = 1e3 * casting[median];
  state.counters["blend_ms_median_frame"] = 1e3 * blending[median];
  state.counters["bricks_empty"] = static_cast<double>(setupStats.counts["bricks_empty"]);
}
BENCHMARK(BM_Orbit)
    ->ArgNames({"bricks_per_axis"})
    ->Arg(2)
    ->Arg(4)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
}  // namespace vf

BENCHMARK_MAIN();
