#pragma once
// What the micro-benchmarks share: their meshes (the real SPX when ../shared is present, the
// paper's data set, else the built-in SPX-style mesh, turned into render data exactly as
// `volflow render` does) and the timed loop over a renderer's frames.
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include <benchmark/benchmark.h>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "datasets/scene_loader.h"
#include "engine/renderer.h"
#include "engine/stats.h"

namespace vf::bench {

// A file below ../shared/data/real, relative to the source tree.
inline std::filesystem::path realDataPath(const std::string& relative) {
  return std::filesystem::path(VF_SOURCE_DIR) / ".." / "shared" / "data" / "real" / relative;
}

inline TetMesh spxOrBuiltInMesh() {
  const std::filesystem::path real = realDataPath("spx/spx.off");
  if (std::filesystem::exists(real)) return readOffMesh(real);
  std::fprintf(stderr, "note: %s absent, using the built-in SPX-style mesh\n", real.c_str());
  return makeSpxStyleMesh();
}

// Topology, first field, bounds and the loader's default transfer function.
inline SceneData benchSceneData(TetMesh mesh) {
  Scene scene;
  scene.sourceName = "<bench>";
  return meshSceneData(std::move(mesh), scene, /*maxMemoryBytes=*/0);
}

// SPX subdivided 0, 1, 2... times (x8 cells each), built on first use and kept for the run.
class SubdividedSpx {
 public:
  const SceneData& get(int levels) {
    auto it = data_.find(levels);
    if (it == data_.end()) {
      it = data_.emplace(levels, benchSceneData(subdivideMesh(spxOrBuiltInMesh(), levels))).first;
    }
    return it->second;
  }

 private:
  std::map<int, SceneData> data_;
};

// The stats of the frames timed in a benchmark's loop, summed.
struct FrameTotals {
  RunStats total;
  int frames = 0;
};

// Renders one frame per iteration of the state's loop; with warmUp, one untimed frame first (it
// also allocates the frame setup and the per-thread pools).
inline FrameTotals timeFrames(benchmark::State& state, const Renderer& renderer, const View& view,
                              bool warmUp) {
  if (warmUp) {
    RunStats discard;
    benchmark::DoNotOptimize(renderer.renderFrame(view, discard).pixels.data());
  }
  FrameTotals out;
  for (auto _ : state) {
    RunStats stats;
    Image image = renderer.renderFrame(view, stats);
    benchmark::DoNotOptimize(image.pixels.data());
    out.total.merge(stats);
    ++out.frames;
  }
  return out;
}

}  // namespace vf::bench
