// Spatial indexes compared: octree, Embree BVH (low, medium, high quality) and the
// brute-force `none`, on SPX (../shared/data/real/spx/spx.off, else the built-in SPX-style mesh),
// SPX x8, SPX x64, Blunt Fin and the Oxygen Post (when ../shared/data/real holds them).
//  - build/<mesh>/<index>: index build; counters bytes, nodes, depth, leaves.
//  - query/<mesh>/<index>/<grid>: every tile of a 1024^2 framed view queried on one thread (the
//    time is CPU seconds per frame); counters: faces returned per tile, faces whose visible
//    projection really touches the tile (exact polygon-rectangle test), the superset ratio
//    returned / exact, and the share tile_query keeps (face bounds overlapping the tile).
//  - frame/<mesh>/<octree|bvh|none>/<grid>: one ZSWEEP frame at 1024^2 (exact integrator, all
//    cores): frame seconds, the query stage's seconds summed over threads and its share of
//    the frame's thread time (the target: <= 10% with the better index at 16x16 on
//    SPX x64).
// Mesh loading, subdivision, topology, index builds and a warm-up frame are outside the timing.
// Run: build/<dir>/bench/index_bench [--meshes=spx,spx8,spx64,bluntfin,post]
//      [--benchmark_filter=query/spx64]
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <glm/geometric.hpp>

#include "bench/bench_scenes.h"
#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "engine/renderer.h"
#include "engine/spatial_index.h"
#include "engine/threads.h"
#include "passes/render_methods.h"

namespace vf {
namespace {

constexpr int kImagePx = 1024;

// nullptr when the mesh's data is absent.
std::unique_ptr<SceneData> loadMesh(const std::string& name) {
  if (name == "spx")
    return std::make_unique<SceneData>(bench::benchSceneData(bench::spxOrBuiltInMesh()));
  if (name == "spx8")
    return std::make_unique<SceneData>(
        bench::benchSceneData(subdivideMesh(bench::spxOrBuiltInMesh(), 1)));
  if (name == "spx64")
    return std::make_unique<SceneData>(
        bench::benchSceneData(subdivideMesh(bench::spxOrBuiltInMesh(), 2)));
  const auto plot3d = [](const std::string& xyz,
                         const std::string& q) -> std::unique_ptr<SceneData> {
    if (!std::filesystem::exists(bench::realDataPath(xyz))) {
      std::fprintf(stderr, "note: %s absent, skipped\n", bench::realDataPath(xyz).c_str());
      return nullptr;
    }
    return std::make_unique<SceneData>(bench::benchSceneData(
        readPlot3dMesh(bench::realDataPath(xyz), bench::realDataPath(q), "")));
  };
  if (name == "bluntfin") return plot3d("bluntfin/bluntfinxyz.bin", "bluntfin/bluntfinq.bin");
  if (name == "post") return plot3d("lox_post/postxyz.bin", "lox_post/postq.bin");
  std::fprintf(stderr, "unknown mesh '%s' (spx, spx8, spx64, bluntfin, post)\n", name.c_str());
  return nullptr;
}

struct IndexChoice {
  std::string name;
  IndexKind kind;
  BvhQuality quality;
};

const std::array<IndexChoice, 5> kIndexes{{{"octree", IndexKind::Octree, BvhQuality::Medium},
                                           {"bvh-low", IndexKind::Bvh, BvhQuality::Low},
                                           {"bvh", IndexKind::Bvh, BvhQuality::Medium},
                                           {"bvh-high", IndexKind::Bvh, BvhQuality::High},
                                           {"none", IndexKind::None, BvhQuality::Medium}}};

RenderOptions optionsFor(const IndexChoice& choice, int grid) {
  RenderOptions options;
  options.index.kind = choice.kind;
  options.index.bvhQuality = choice.quality;
  options.tiles.tilesX = options.tiles.tilesY = grid;
  return options;
}

// A framed view from an oblique direction, so that no axis of the data lines up with the screen.
View viewOf(const SceneData& data) {
  Camera camera = frameBounds(data.bounds);
  const glm::dvec3 centre = 0.5 * (data.bounds.lo + data.bounds.hi);
  const double distance = glm::length(camera.position - centre);
  camera.position = centre + distance * glm::normalize(glm::dvec3(0.45, 0.35, 1.0));
  return View(camera, kImagePx, kImagePx);
}

std::vector<ScreenRect> gridTiles(int grid) {
  std::vector<ScreenRect> tiles;
  for (int ty = 0; ty < grid; ++ty) {
    for (int tx = 0; tx < grid; ++tx) {
      tiles.push_back({static_cast<float>(tx * kImagePx / grid),
                       static_cast<float>(ty * kImagePx / grid),
                       static_cast<float>((tx + 1) * kImagePx / grid),
                       static_cast<float>((ty + 1) * kImagePx / grid)});
    }
  }
  return tiles;
}

// What a frame's queries are judged against: per face the bounds face setup would give (the
// pixel centres covered by its projection's bounding box), and per tile the number of faces
// whose projection really touches it.
struct FrameTruth {
  std::vector<ScreenRect> faceRects;
  std::vector<std::size_t> touching;  // per tile
  std::vector<std::size_t> rectHits;  // per tile: faces whose rect overlaps it
};

// The screen box of a projected triangle.
struct TriangleBox {
  double minX, maxX, minY, maxY;
};

TriangleBox boxOf(const std::array<glm::dvec2, 3>& tri) {
  TriangleBox b{tri[0].x, tri[0].x, tri[0].y, tri[0].y};
  for (const auto& p : tri) {
    b.minX = std::min(b.minX, p.x);
    b.maxX = std::max(b.maxX, p.x);
    b.minY = std::min(b.minY, p.y);
    b.maxY = std::max(b.maxY, p.y);
  }
  return b;
}

bool touches(const std::array<glm::dvec2, 3>& tri, const ScreenRect& r) {
  const auto [minX, maxX, minY, maxY] = boxOf(tri);
  if (maxX < r.x0 || minX > r.x1 || maxY < r.y0 || minY > r.y1) return false;
  const std::array<glm::dvec2, 4> corners{
      glm::dvec2{r.x0, r.y0}, {r.x1, r.y0}, {r.x1, r.y1}, {r.x0, r.y1}};
  for (int k = 0; k < 3; ++k) {
    const glm::dvec2 a = tri[k], b = tri[(k + 1) % 3];
    const glm::dvec2 n(a.y - b.y, b.x - a.x);
    double lo = 1e300, hi = -1e300, rlo = 1e300, rhi = -1e300;
    for (const auto& p : tri) {
      lo = std::min(lo, glm::dot(n, p));
      hi = std::max(hi, glm::dot(n, p));
    }
    for (const auto& c : corners) {
      rlo = std::min(rlo, glm::dot(n, c));
      rhi = std::max(rhi, glm::dot(n, c));
    }
    if (hi < rlo || rhi < lo) return false;
  }
  return true;
}

// The framed views keep every vertex in front of the camera, so faces project whole.
FrameTruth frameTruth(const SceneData& data, const View& view, int grid) {
  const TetMesh& mesh = *data.mesh;
  const MeshTopology& topo = *data.topology;
  const std::vector<ScreenRect> tiles = gridTiles(grid);
  FrameTruth truth;
  truth.touching.assign(tiles.size(), 0);
  truth.rectHits.assign(tiles.size(), 0);
  const double tilePx = static_cast<double>(kImagePx) / grid;
  for (const TriFace& f : topo.faces) {
    std::array<glm::dvec2, 3> tri;
    for (int k = 0; k < 3; ++k) tri[k] = view.project(glm::dvec3(mesh.positions[f[k]]));
    const auto [minX, maxX, minY, maxY] = boxOf(tri);
    ScreenRect rect{static_cast<float>(std::max(0.0, std::ceil(minX - 0.5))),
                    static_cast<float>(std::max(0.0, std::ceil(minY - 0.5))),
                    static_cast<float>(std::min<double>(kImagePx, std::floor(maxX - 0.5) + 1)),
                    static_cast<float>(std::min<double>(kImagePx, std::floor(maxY - 0.5) + 1))};
    if (rect.empty()) rect = {0, 0, 0, 0};
    truth.faceRects.push_back(rect);
    const int tx0 = std::clamp(static_cast<int>(std::floor(minX / tilePx)), 0, grid - 1);
    const int tx1 = std::clamp(static_cast<int>(std::floor(maxX / tilePx)), 0, grid - 1);
    const int ty0 = std::clamp(static_cast<int>(std::floor(minY / tilePx)), 0, grid - 1);
    const int ty1 = std::clamp(static_cast<int>(std::floor(maxY / tilePx)), 0, grid - 1);
    if (maxX < 0 || minX > kImagePx || maxY < 0 || minY > kImagePx) continue;
    for (int ty = ty0; ty <= ty1; ++ty) {
      for (int tx = tx0; tx <= tx1; ++tx) {
        const std::size_t t = static_cast<std::size_t>(ty) * grid + tx;
        if (touches(tri, tiles[t])) ++truth.touching[t];
        const ScreenRect& tile = tiles[t];
        if (rect.x0 < tile.x1 && tile.x0 < rect.x1 && rect.y0 < tile.y1 && tile.y0 < rect.y1) {
          ++truth.rectHits[t];
        }
      }
    }
  }
  return truth;
}

// Loaded meshes and built indexes, kept for the whole run (owned by main).
struct Workspace {
  std::map<std::string, std::unique_ptr<SceneData>> meshes;
  std::map<std::string, std::unique_ptr<SpatialIndex>> indexes;  // "<mesh>/<index>"

  const SpatialIndex& index(const std::string& mesh, const IndexChoice& choice) {
    std::unique_ptr<SpatialIndex>& slot = indexes[mesh + "/" + choice.name];
    if (!slot) {
      const SceneData& data = *meshes.at(mesh);
      slot = makeSpatialIndex(*data.mesh, *data.topology, optionsFor(choice, 16).index);
    }
    return *slot;
  }
};

void buildBenchmark(benchmark::State& state, Workspace& ws, const std::string& mesh,
                    const IndexChoice& choice) {
  const SceneData& data = *ws.meshes.at(mesh);
  IndexStats stats;
  for (auto _ : state) {
    const auto index = makeSpatialIndex(*data.mesh, *data.topology, optionsFor(choice, 16).index);
    stats = index->stats();
    benchmark::DoNotOptimize(index.get());
  }
  state.counters["faces"] = static_cast<double>(data.topology->faces.size());
  state.counters["bytes"] = static_cast<double>(stats.bytes);
  state.counters["nodes"] = static_cast<double>(stats.nodes);
  state.counters["leaves"] = static_cast<double>(stats.leaves);
  state.counters["depth"] = stats.depth;
  state.counters["faces_per_leaf"] = stats.facesPerLeaf;
}

void queryBenchmark(benchmark::State& state, Workspace& ws, const std::string& mesh,
                    const IndexChoice& choice, int grid) {
  const SceneData& data = *ws.meshes.at(mesh);
  const SpatialIndex& index = ws.index(mesh, choice);
  const View view = viewOf(data);
  const FrameTruth truth = frameTruth(data, view, grid);
  const std::vector<ScreenRect> tiles = gridTiles(grid);
  std::vector<int32_t> faces;
  std::size_t returned = 0;
  for (auto _ : state) {
    returned = 0;
    for (const ScreenRect& tile : tiles) {
      index.query(ShaftQuery{view, tile, truth.faceRects}, faces);
      returned += faces.size();
    }
    benchmark::DoNotOptimize(faces.data());
  }
  std::size_t touching = 0, rectHits = 0;
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    touching += truth.touching[t];
    rectHits += truth.rectHits[t];
  }
  const double n = static_cast<double>(tiles.size());
  state.counters["returned_per_tile"] = static_cast<double>(returned) / n;
  state.counters["exact_per_tile"] = static_cast<double>(touching) / n;
  state.counters["superset_ratio"] =
      touching == 0 ? 0.0 : static_cast<double>(returned) / static_cast<double>(touching);
  state.counters["kept_share"] =
      returned == 0 ? 0.0 : static_cast<double>(rectHits) / static_cast<double>(returned);
}

void frameBenchmark(benchmark::State& state, Workspace& ws, const std::string& mesh,
                    const IndexChoice& choice, int grid) {
  const SceneData& data = *ws.meshes.at(mesh);
  RunStats setup;
  const auto renderer = makeRenderer(data, optionsFor(choice, grid), setup);
  const View view = viewOf(data);
  bench::FrameTotals timed = bench::timeFrames(state, *renderer, view, true);
  RunStats& total = timed.total;
  const double n = timed.frames > 0 ? timed.frames : 1;
  const double threads = static_cast<double>(maxConcurrency());
  const double frameSeconds = total.seconds["frame"] / n;
  state.counters["frame_s"] = frameSeconds;
  state.counters["face_setup_s"] = total.seconds["face_setup"] / n;
  state.counters["query_cpu_s"] = total.seconds["query"] / n;
  state.counters["sweep_cpu_s"] = total.seconds["sweep"] / n;
  state.counters["query_share"] =
      frameSeconds > 0 ? total.seconds["query"] / n / (frameSeconds * threads) : 0.0;
  state.counters["faces_projected"] = static_cast<double>(total.counts["faces_projected"]) / n;
  state.counters["in_several_tiles"] =
      static_cast<double>(total.counts["faces_projected_in_several_tiles"]) / n;
  state.counters["index_build_s"] = setup.seconds["index_build"];
  state.counters["index_bytes"] = static_cast<double>(setup.counts["index_bytes"]);
}

using GridBenchmark = void (*)(benchmark::State&, Workspace&, const std::string&,
                               const IndexChoice&, int);

// KIND/<mesh>/<index>/<grid>x<grid> for the grids 8 to 64; iterations > 0 fixes their number.
void registerPerGrid(const std::string& kind, const std::string& mesh, const IndexChoice& choice,
                     Workspace& ws, GridBenchmark run, int iterations) {
  for (const int grid : {8, 16, 32, 64}) {
    const std::string name = kind + "/" + mesh + "/" + choice.name + "/" + std::to_string(grid) +
                             "x" + std::to_string(grid);
    auto* registered =
        benchmark::RegisterBenchmark(
            name.c_str(),
            [&ws, mesh, choice, grid, run](benchmark::State& s) { run(s, ws, mesh, choice, grid); })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
    if (iterations > 0) registered->Iterations(iterations);
  }
}

}  // namespace
}  // namespace vf

int main(int argc, char** argv) {
  std::vector<std::string> meshNames{"spx", "spx8", "spx64", "bluntfin", "post"};
  std::vector<char*> rest;
  for (int a = 0; a < argc; ++a) {
    constexpr const char* kFlag = "--meshes=";
    if (std::strncmp(argv[a], kFlag, std::strlen(kFlag)) == 0) {
      meshNames.clear();
      std::stringstream list(argv[a] + std::strlen(kFlag));
      for (std::string name; std::getline(list, name, ',');) meshNames.push_back(name);
    } else {
      rest.push_back(argv[a]);
    }
  }
  int restCount = static_cast<int>(rest.size());
  benchmark::Initialize(&restCount, rest.data());

  vf::Workspace ws;
  for (const std::string& name : meshNames) {
    auto data = vf::loadMesh(name);
    if (data) ws.meshes.emplace(name, std::move(data));
  }
  for (const auto& [name, data] : ws.meshes) {
    for (const vf::IndexChoice& choice : vf::kIndexes) {
      if (choice.kind == vf::IndexKind::None) continue;  // nothing to build
      benchmark::RegisterBenchmark(
          ("build/" + name + "/" + choice.name).c_str(),
          [&ws, name, choice](benchmark::State& s) { vf::buildBenchmark(s, ws, name, choice); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
  for (const auto& [name, data] : ws.meshes) {
    for (const vf::IndexChoice& choice : vf::kIndexes) {
      vf::registerPerGrid("query", name, choice, ws, vf::queryBenchmark, 0);
    }
  }
  for (const auto& [name, data] : ws.meshes) {
    for (const vf::IndexChoice& choice : vf::kIndexes) {
      if (choice.name == "bvh-low" || choice.name == "bvh-high") continue;  // as bvh, see query
      vf::registerPerGrid("frame", name, choice, ws, vf::frameBenchmark, 1);
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
