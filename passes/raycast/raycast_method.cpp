#include <algorithm>

#include "engine/flow_graph.h"
#include "engine/stats.h"
#include "engine/threads.h"
#include "passes/methods.h"
#include "passes/raycast/raycast_passes.h"

namespace vf {
namespace {

// Early termination at alpha 1 would never fire in floating point; stopping when the remaining
// transmittance is below this changes a pixel by at most that much (colors are at most 1).
constexpr double kOpaqueTransmittance = 1e-6;

class RaycastRenderer final : public Renderer {
 public:
  RaycastRenderer(std::unique_ptr<detail::RaycastScene> scene, const TileOptions& tiles,
                  const RaycastOptions& options)
      : scene_(std::move(scene)), tiles_(tiles), options_(options) {}

  std::size_t setupBytes() const override {
    return scene_->faces->bytes() + scene_->faceRecords.size() * sizeof(detail::FaceRecord) +
           scene_->integrator->bytes();
  }

  Image renderFrame(const View& view, RunStats& stats) const override {
    const Stopwatch frameWatch;
    Image image(view.widthPx(), view.heightPx());
    if (image.width <= 0 || image.height <= 0) return image;
    const std::vector<detail::PixelRect> tiles = tileGrid(image.width, image.height);
    const double stopAlpha = std::min(options_.earlyTerminationAlpha, 1.0 - kOpaqueTransmittance);

    PerThread<detail::RaycastCounts> counts;
    FlowGraph graph;
    FlowGraph::SourceOptions tileOptions;
    tileOptions.recordItemSeconds = true;
    auto tileRects = graph.source(
        tiles.size(), [&](std::size_t t) { return tiles[t]; }, tileOptions);
    graph.sink(tileRects, "raycast_tiles", FlowGraph::kUnlimited, [&](detail::PixelRect& tile) {
      detail::castTile(*scene_, view, tile, stopAlpha, image, scratch_.local(), counts.local());
    });
    graph.run(&stats);

    int64_t rays = 0, intersections = 0, segments = 0;
    counts.forEach([&](const detail::RaycastCounts& s) {
      rays += s.rays;
      intersections += s.intersections;
      segments += s.segments;
    });
    stats.count("rays", rays);
    stats.count("intersections", intersections);
    stats.count("segments", segments);
    stats.count("tiles", static_cast<int64_t>(tiles.size()));
    const double seconds = frameWatch.seconds();
    stats.add("frame", seconds);
    if (seconds > 0.0) {
      stats.values["tets_per_second"] = static_cast<double>(scene_->mesh->tetCount()) / seconds;
    }
    return image;
  }

 private:
  // The options' tile grid (or square tiles of tileSizePx), with tile edges moved down to the
  // packet lattice; tiles left empty by that are dropped.
  std::vector<detail::PixelRect> tileGrid(int width, int height) const {
    int tilesX = tiles_.tilesX;
    int tilesY = tiles_.tilesY;
    if (tiles_.tileSizePx > 0) {
      tilesX = (width + tiles_.tileSizePx - 1) / tiles_.tileSizePx;
      tilesY = (height + tiles_.tileSizePx - 1) / tiles_.tileSizePx;
    }
    tilesX = std::clamp(tilesX, 1, width);
    tilesY = std::clamp(tilesY, 1, height);
    const auto edge = [](int size, int parts, int i) {
      if (i == parts) return size;
      const auto e = static_cast<int>(static_cast<long long>(size) * i / parts);
      return e - e % detail::kBlockSidePx;
    };
    std::vector<detail::PixelRect> tiles;
    tiles.reserve(static_cast<std::size_t>(tilesX) * tilesY);
    for (int ty = 0; ty < tilesY; ++ty) {
      for (int tx = 0; tx < tilesX; ++tx) {
        const detail::PixelRect tile{edge(width, tilesX, tx), edge(height, tilesY, ty),
                                     edge(width, tilesX, tx + 1), edge(height, tilesY, ty + 1)};
        if (tile.x0 < tile.x1 && tile.y0 < tile.y1) tiles.push_back(tile);
      }
    }
    return tiles;
  }

  std::unique_ptr<detail::RaycastScene> scene_;
  TileOptions tiles_;
  RaycastOptions options_;
  // Hit and span buffers grow to the largest ray seen and are reused by later tiles and frames.
  // A thread runs one tile at a time, so frames rendered concurrently cannot share a buffer.
  mutable PerThread<detail::RaycastScratch> scratch_;
};

}  // namespace

std::unique_ptr<Renderer> makeRaycastRenderer(const SceneData& data, const RenderOptions& options,
                                              RunStats& setupStats) {
  return std::make_unique<RaycastRenderer>(
      detail::setupRaycastScene(data, options.index.bvhQuality, options.integrator, setupStats),
      options.tiles, options.raycast);
}

}  // namespace vf
