// Frame time of the tile-parallel ZSWEEP, exact integrator, framed camera:
//  - SPX (../shared/data/real/spx/spx.off, else the built-in SPX-style mesh) at 512^2 and 1024^2,
//  - SPX subdivided twice (x64 cells) at 512^2 and 1024^2, SPX subdivided three times at 1024^2,
// on 1 and 2 threads, tiled 16x16 (the paper's default) and untiled (1x1), with the loader's
// default transfer function (every cell visible); tf:scene rows take bench/scenes/spx.json's.
// Mesh loading, subdivision, topology, the index build and a first warm-up frame happen outside
// the timed loop.
// Run: build/<dir>/bench/zsweep_bench [--benchmark_filter=spx1024] [--benchmark_repetitions=5]
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <glm/geometric.hpp>

#include "bench/bench_scenes.h"
#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "engine/integrator.h"
#include "engine/renderer.h"
#include "engine/scene.h"
#include "engine/threads.h"
#include "passes/render_methods.h"

namespace vf {
namespace {

// The transfer function of bench/scenes/spx.json (the loader's default otherwise): opacity zero
// at SPX's lowest scalar, where a third of its cells lie, which ZSWEEP then leaves out.
TransferFunction sceneTransferFunction() {
  const Scene scene =
      parseSceneFile(std::filesystem::path(VF_SOURCE_DIR) / "bench" / "scenes" / "spx.json");
  return *scene.transferFunction;
}

void frameBenchmark(benchmark::State& state, bench::SubdividedSpx& datasets, int levels, int sizePx,
                    int threads, int tiles, IndexKind index, bool sceneTf) {
  SceneData data = datasets.get(levels);
  if (sceneTf) data.transferFunction = sceneTransferFunction();
  const ThreadLimit limit(threads);
  RenderOptions options;
  options.tiles.tilesX = options.tiles.tilesY = tiles;
  options.index.kind = index;
  RunStats setup;
  const auto renderer = makeRenderer(data, options, setup);
  const View view(frameBounds(data.bounds), sizePx, sizePx);
  bench::FrameTotals timed = bench::timeFrames(state, *renderer, view, true);
  RunStats& total = timed.total;
  const int frames = timed.frames;
  const double n = frames > 0 ? frames : 1;
  state.counters["tets"] = static_cast<double>(data.mesh->tetCount());
  state.counters["tets_per_s"] = benchmark::Counter(
      static_cast<double>(data.mesh->tetCount()) * frames, benchmark::Counter::kIsRate);
  for (const char* phase : {"face_setup", "query", "sweep", "composite", "write"}) {
    state.counters[std::string(phase) + "_s"] = total.seconds[phase] / n;
  }
  state.counters["intersections"] = static_cast<double>(total.counts["intersections"]) / n;
  state.counters["segments"] = static_cast<double>(total.counts["segments"]) / n;
  state.counters["faces_projected"] = static_cast<double>(total.counts["faces_projected"]) / n;
  state.counters["peak_entries"] = static_cast<double>(total.counts["peak_pixel_entries"]);
  state.counters["index_build_s"] = setup.seconds["index_build"];
  state.counters["cells_left_out"] =
      static_cast<double>(setup.counts["cells_left_out_transparent"]);
  state.counters["imbalance"] = total.loadImbalance();
}

// The exact integrator alone, on segments like SPX's at 1024^2 (scalars over the data range,
// scalar steps of a few hundredths, lengths a few percent of the unit distance), to tell its share
// of a frame.
void integratorBenchmark(benchmark::State& state, bench::SubdividedSpx& datasets) {
  const SceneData& data = datasets.get(0);
  const auto integrator = makeIntegrator(data.transferFunction, IntegratorOptions{});
  const double unit = data.transferFunction.unitDistance();
  std::vector<std::array<double, 3>> segments(4096);
  uint64_t x = 88172645463325252ull;  // xorshift: a fixed, cheap sequence
  auto next = [&] {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return static_cast<double>(x >> 11) * 0x1.0p-53;
  };
  // Neighbouring faces of a cell differ little in scalar: most segments stay between breakpoints.
  for (auto& seg : segments) {
    const double s = 0.2 + 0.8 * next();
    seg = {s, std::clamp(s + 0.04 * (next() - 0.5), 0.2, 1.0), 0.05 * unit * next()};
  }
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& seg = segments[k++ & 4095];
    benchmark::DoNotOptimize(integrator->integrate(seg[0], seg[1], seg[2]));
  }
  state.SetItemsProcessed(state.iterations());
}

}  // namespace
}  // namespace vf

int main(int argc, char** argv) {
  vf::bench::SubdividedSpx datasets;
  struct Point {
    const char* name;
    int levels, size, threads, tiles;
    vf::IndexKind index;
    bool sceneTf = false;
  };
  const Point points[] = {
      {"spx512/threads:2/tiles:16", 0, 512, 2, 16, vf::IndexKind::Octree},
      {"spx1024/threads:2/tiles:16", 0, 1024, 2, 16, vf::IndexKind::Octree},
      {"spx1024/threads:1/tiles:16", 0, 1024, 1, 16, vf::IndexKind::Octree},
      {"spx1024/threads:1/tiles:1", 0, 1024, 1, 1, vf::IndexKind::Octree},
      {"spx1024/threads:1/tiles:8", 0, 1024, 1, 8, vf::IndexKind::Octree},
      {"spx1024/threads:1/tiles:24", 0, 1024, 1, 24, vf::IndexKind::Octree},
      {"spx1024/threads:1/tiles:32", 0, 1024, 1, 32, vf::IndexKind::Octree},
      {"spx1024/threads:2/tiles:16/index:none", 0, 1024, 2, 16, vf::IndexKind::None},
      {"spx2_512/threads:2/tiles:16", 2, 512, 2, 16, vf::IndexKind::Octree},
      {"spx2_1024/threads:2/tiles:16", 2, 1024, 2, 16, vf::IndexKind::Octree},
      {"spx2_1024/threads:1/tiles:16", 2, 1024, 1, 16, vf::IndexKind::Octree},
      {"spx2_1024/threads:1/tiles:1", 2, 1024, 1, 1, vf::IndexKind::Octree},
      {"spx2_1024/threads:1/tiles:32", 2, 1024, 1, 32, vf::IndexKind::Octree},
      {"spx3_1024/threads:2/tiles:16", 3, 1024, 2, 16, vf::IndexKind::Octree},
      {"spx1024/threads:2/tiles:16/tf:scene", 0, 1024, 2, 16, vf::IndexKind::Octree, true},
      {"spx2_1024/threads:2/tiles:16/tf:scene", 2, 1024, 2, 16, vf::IndexKind::Octree, true},
  };
  for (const Point& p : points) {
    benchmark::RegisterBenchmark(p.name,
                                 [&datasets, p](benchmark::State& state) {
                                   vf::frameBenchmark(state, datasets, p.levels, p.size, p.threads,
                                                      p.tiles, p.index, p.sceneTf);
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->MinTime(1.0);
  }
  benchmark::RegisterBenchmark(
      "exact_integrator_per_segment",
      [&datasets](benchmark::State& state) { vf::integratorBenchmark(state, datasets); });
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
