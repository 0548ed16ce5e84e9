// Frame time of `--method raycast` (target: SPX subdivided twice, 827,904 tets, at 512^2
// in <= 0.58 s on 2 cores, 5x VTK's Bunyk ray caster), framed camera, the scene loader's default
// transfer function (unit distance a tenth of the diagonal):
//  - SPX (../shared/data/real/spx/spx.off, else the built-in SPX-style mesh) at 512^2,
//  - SPX subdivided twice at 512^2 and 1024^2 on 2 threads, and at 512^2 on 1 thread,
//  - the same at 512^2 with the cheaper integrators and the other Embree build qualities.
// Mesh loading, subdivision and topology happen once; the Embree build is timed apart (counter
// build_s, from the setup stats), outside the timed loop.
// Counters: tets_per_s, rays, intersections and segments per frame, build_s, scene_mb, imbalance.
// Run: build/<dir>/bench/raycast_bench [--benchmark_filter=spx2_512] [--benchmark_repetitions=5]
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>
#include <glm/geometric.hpp>

#include "bench/bench_scenes.h"
#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "engine/renderer.h"
#include "engine/threads.h"
#include "passes/render_methods.h"

namespace vf {
namespace {

struct Point {
  const char* name;
  int levels, sizePx, threads;
  IntegratorKind integrator = IntegratorKind::Exact;
  BvhQuality quality = BvhQuality::Medium;
};

void frameBenchmark(benchmark::State& state, bench::SubdividedSpx& datasets, const Point& p) {
  const SceneData& data = datasets.get(p.levels);
  const ThreadLimit limit(p.threads);
  RenderOptions options;
  options.method = MethodKind::Raycast;
  options.integrator.kind = p.integrator;
  options.index.bvhQuality = p.quality;
  RunStats setup;
  const auto renderer = makeRenderer(data, options, setup);
  const View view(frameBounds(data.bounds), p.sizePx, p.sizePx);
  bench::FrameTotals timed = bench::timeFrames(state, *renderer, view, false);
  RunStats& total = timed.total;
  const int frames = timed.frames;
  const double n = frames > 0 ? frames : 1;
  const auto tets = static_cast<double>(data.mesh->tetCount());
  state.counters["tets"] = tets;
  state.counters["tets_per_s"] = benchmark::Counter(tets * frames, benchmark::Counter::kIsRate);
  state.counters["rays"] = static_cast<double>(total.counts["rays"]) / n;
  state.counters["intersections"] = static_cast<double>(total.counts["intersections"]) / n;
  state.counters["segments"] = static_cast<double>(total.counts["segments"]) / n;
  state.counters["build_s"] = setup.seconds["embree_build"];
  state.counters["scene_mb"] = static_cast<double>(setup.counts["embree_scene_bytes"]) / 1e6;
  state.counters["imbalance"] = total.loadImbalance();
}

}  // namespace
}  // namespace vf

int main(int argc, char** argv) {
  using vf::BvhQuality;
  using vf::IntegratorKind;
  vf::bench::SubdividedSpx datasets;
  const vf::Point points[] = {
      {"spx_512/threads:2", 0, 512, 2},
      {"spx2_512/threads:2", 2, 512, 2},
      {"spx2_1024/threads:2", 2, 1024, 2},
      {"spx2_512/threads:1", 2, 512, 1},
      {"spx2_512/threads:2/integrator:partial", 2, 512, 2, IntegratorKind::Partial},
      {"spx2_512/threads:2/integrator:preintegrated", 2, 512, 2, IntegratorKind::Preintegrated},
      {"spx2_512/threads:2/integrator:midpoint", 2, 512, 2, IntegratorKind::Midpoint},
      {"spx2_512/threads:2/bvh_quality:low", 2, 512, 2, IntegratorKind::Exact, BvhQuality::Low},
      {"spx2_512/threads:2/bvh_quality:high", 2, 512, 2, IntegratorKind::Exact, BvhQuality::High},
  };
  for (const vf::Point& p : points) {
    benchmark::RegisterBenchmark(
        p.name, [&datasets, p](benchmark::State& state) { vf::frameBenchmark(state, datasets, p); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->MinTime(1.0);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
