// Wiring of the tile-parallel ZSWEEP (docs/design.md "The flow graphs", tetrahedral frame): the
// spatial index is built once; each frame is one flow graph: face setup's steps, then the tiles,
// taken dynamically by the workers, through query -> sweep -> write (README.md "The graph").
#include <algorithm>
#include <memory>
#include <mutex>
#include <optional>

#include "engine/error.h"
#include "engine/flow_graph.h"
#include "engine/integrator.h"
#include "engine/large_array.h"
#include "engine/spatial_index.h"
#include "engine/threads.h"
#include "passes/methods.h"
#include "passes/zsweep/zsweep_part.h"
#include "passes/zsweep/zsweep_types.h"

namespace vf {
namespace {

using detail::SweepCounters;
using detail::SweepItem;
using detail::SweepScratch;
using detail::TileRect;

std::vector<TileRect> makeTiles(int widthPx, int heightPx, const TileOptions& options) {
  std::vector<TileRect> tiles;
  for (const ImageTile& t : frameTileGrid(widthPx, heightPx, options)) {
    tiles.push_back(TileRect{t.x0, t.y0, t.x1, t.y1});
  }
  return tiles;
}

// Output buffers of the tiles between their sweep and their write: at most as many as tiles in
// flight, reused within the frame, so a frame allocates a few tiles' worth instead of an image.
class TileBuffers {
 public:
  std::vector<glm::vec4>* acquire(std::size_t pixels) {
    std::vector<glm::vec4>* buffer = nullptr;
    {
      const std::lock_guard lock(mutex_);
      if (free_.empty()) {
        buffers_.push_back(std::make_unique<std::vector<glm::vec4>>());
        buffer = buffers_.back().get();
      } else {
        buffer = free_.back();
        free_.pop_back();
      }
    }
    buffer->resize(pixels);
    return buffer;
  }

  void release(std::vector<glm::vec4>* buffer) {
    const std::lock_guard lock(mutex_);
    free_.push_back(buffer);
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<std::vector<glm::vec4>>> buffers_;
  std::vector<std::vector<glm::vec4>*> free_;
};

// The tile graph's messages after the query and after the sweep.
struct QueriedTile {
  TileRect rect;
  std::vector<SweepItem> order;  // the tile's faces in sweep order
};
struct SweptTile {
  TileRect rect;
  std::vector<glm::vec4>* pixels;  // premultiplied RGBA, row by row, from TileBuffers
};

class ZSweepRenderer final : public Renderer {
 public:
  ZSweepRenderer(const SceneData& data, const RenderOptions& options, const MeshPart* part,
                 RunStats& setupStats)
      : data_(data), options_(options) {
    if (part != nullptr) clipBox_ = part->box;
    if (!data_.mesh) throw UsageError("method 'zsweep' renders tetrahedral meshes");
    if (!data_.topology) {
      throw UsageError("method 'zsweep' needs the mesh's topology (meshSceneData builds it)");
    }
    if (data_.scalars == nullptr) data_.scalars = &data_.mesh->field("");
    if (data_.scalars->values.size() != data_.mesh->vertexCount()) {
      throw DataError("field '" + data_.scalars->name + "' has " +
                      std::to_string(data_.scalars->values.size()) + " values for " +
                      std::to_string(data_.mesh->vertexCount()) + " vertices");
    }
    const Stopwatch watch;
    index_ = makeSpatialIndex(*data_.mesh, *data_.topology, options_.index);
    setupStats.add("index_build", watch.seconds());
    const IndexStats is = index_->stats();
    setupStats.count("index_bytes", static_cast<int64_t>(is.bytes));
    setupStats.count("index_depth", is.depth);
    setupStats.count("index_nodes", static_cast<int64_t>(is.nodes));
    setupStats.count("index_leaves", static_cast<int64_t>(is.leaves));
    setupStats.values["index_faces_per_leaf"] = is.facesPerLeaf;
    integrator_ = makeIntegrator(data_.transferFunction, options_.integrator);
    vectorSpans_ = options_.zsweep.vectorSpans && __builtin_cpu_supports("avx2") &&
                   __builtin_cpu_supports("fma");
    const Stopwatch walkWatch;
    if (options_.zsweep.skipTransparentCells) {
      walk_ = detail::makeWalkCells(*data_.mesh, *data_.topology, data_.scalars->values,
                                    *integrator_, options_.zsweep.transparentError,
                                    part != nullptr ? part->wholeBounds : meshBounds(*data_.mesh),
                                    walkFaceCells_, walkLeftOut_);
    } else {
      walk_ = detail::WalkCells{data_.topology->faceCells, {}};
    }
    setupStats.add("walk_cells", walkWatch.seconds());
    setupStats.count("cells_left_out_transparent",
                     std::count(walkLeftOut_.begin(), walkLeftOut_.end(), uint8_t{1}));
    setupStats.count("faces_left_out_transparent",
                     std::count_if(walkFaceCells_.begin(), walkFaceCells_.end(),
                                   [](const std::array<int32_t, 2>& c) { return c[0] < 0; }));
  }

  std::size_t setupBytes() const override {
    return index_->stats().bytes + integrator_->bytes() +
           walkFaceCells_.size() * sizeof(walkFaceCells_[0]) + walkLeftOut_.size();
  }

  Image renderFrame(const View& view, RunStats& stats) const override {
    return render(view, makeTiles(view.widthPx(), view.heightPx(), options_.tiles), true, stats);
  }

  // The tile grid does not change a bit of the image (README.md, early compositing), so a share
  // of the frame is rendered with its rectangles as the tiles.
  Image renderTiles(const View& view, const std::vector<ImageTile>& shares,
                    RunStats& stats) const override {
    std::vector<TileRect> tiles;
    for (const ImageTile& t : shares) {
      if (t.x0 < 0 || t.y0 < 0 || t.x1 > view.widthPx() || t.y1 > view.heightPx() || t.x1 <= t.x0 ||
          t.y1 <= t.y0) {
        throw UsageError("zsweep: a tile lies outside the frame or is empty");
      }
      tiles.push_back(TileRect{t.x0, t.y0, t.x1, t.y1});
    }
    return render(view, tiles, false, stats);
  }

 private:
  // Renders the tiles (wholeFrame: they cover the frame; else the other pixels are cleared).
  Image render(const View& view, const std::vector<TileRect>& tiles, bool wholeFrame,
               RunStats& stats) const {
    const Stopwatch frameWatch;
    const SpareSetup spare(*this);
    detail::FrameSetup& setup = *spare.setup;
    const detail::FaceSetupInput setupInput{*data_.mesh, *data_.topology, data_.scalars->values,
                                            view, walk_};
    detail::FaceSetup faceSetup(setupInput, setup);

    TileBuffers buffers;
    PerThread<SweepCounters> counters;
    // Every pixel is written by its tile; huge pages spare a frame-sized run of page faults.
    Image image;
    image.width = view.widthPx();
    image.height = view.heightPx();
    resizeLarge(image.pixels, static_cast<std::size_t>(image.width) * image.height);
    if (!wholeFrame) std::fill(image.pixels.begin(), image.pixels.end(), glm::vec4(0.0f));

    const detail::TileContext context{setup,
                                      *data_.mesh,
                                      *data_.topology,
                                      walk_,
                                      view,
                                      *index_,
                                      *integrator_,
                                      options_.zsweep.earlyCompositing,
                                      vectorSpans_,
                                      clipBox_ ? &*clipBox_ : nullptr};

    // Face setup's steps (each one's time as face_setup.<step>; "face_setup" is the wall time
    // until the tiles may start), then the tiles: query -> sweep -> write, each tile's state in
    // its message.
    FlowGraph graph;
    Stopwatch graphWatch;
    double faceSetupSeconds = 0;
    const auto step = [&](const char* name, void (detail::FaceSetup::*part)(),
                          const std::vector<FlowGraph::Step>& after) {
      return graph.step(
          std::string("face_setup.") + name, [&faceSetup, part] { (faceSetup.*part)(); }, after);
    };
    const FlowGraph::Step depths = step("vertex_depths", &detail::FaceSetup::vertexDepths, {});
    const FlowGraph::Step projection =
        step("vertex_projection", &detail::FaceSetup::vertexProjection, {depths});
    const FlowGraph::Step ranks = step("vertex_ranks", &detail::FaceSetup::vertexRanks, {depths});
    const FlowGraph::Step geometry =
        step("face_geometry", &detail::FaceSetup::faceGeometry, {projection});
    const FlowGraph::Step keys = step("face_keys", &detail::FaceSetup::faceKeys, {ranks});
    const FlowGraph::Step nearPlane = graph.step("face_setup.near_plane",
                                                 [&] {
                                                   faceSetup.nearPlane();
                                                   faceSetupSeconds = graphWatch.seconds();
                                                 },
                                                 {geometry, keys});

    FlowGraph::SourceOptions tileOptions;
    tileOptions.after = {nearPlane};
    // A few tiles per worker in flight keep every worker busy and bound the per-tile buffers.
    tileOptions.maxInFlight = static_cast<std::size_t>(4 * maxConcurrency());
    tileOptions.recordItemSeconds = true;  // per-tile costs, for the bench's scheduling study
    auto tileRects = graph.source(
        tiles.size(), [&](std::size_t t) { return tiles[t]; }, tileOptions);
    auto queried = graph.map(tileRects, "query", FlowGraph::kUnlimited, [&](TileRect& tile) {
      QueriedTile out{tile, {}};
      detail::queryTile(context, tile, scratch_.local(), counters.local(), out.order);
      return out;
    });
    auto swept = graph.map(queried, "sweep", FlowGraph::kUnlimited, [&](QueriedTile& tile) {
      SweptTile out{tile.rect, buffers.acquire(tile.rect.pixels())};
      detail::sweepTile(context, tile.rect, tile.order, scratch_.local(), counters.local(),
                        *out.pixels);
      return out;
    });
    graph.sink(swept, "write", FlowGraph::kUnlimited, [&](SweptTile& tile) {
      detail::writeTile(tile.rect, *tile.pixels, image);
      buffers.release(tile.pixels);
    });
    graphWatch = Stopwatch();
    graph.run(&stats);
    stats.add("face_setup", faceSetupSeconds);

    SweepCounters total;
    counters.forEach([&](const SweepCounters& c) {
      total.facesProjected += c.facesProjected;
      total.intersections += c.intersections;
      total.segments += c.segments;
      total.peakEntries = std::max(total.peakEntries, c.peakEntries);
      total.compositeSeconds += c.compositeSeconds;
    });
    std::vector<uint8_t> projections(setup.totalFaces(), 0);
    counters.forEach([&](const SweepCounters& c) {
      for (std::size_t f = 0; f < c.projections.size(); ++f) {
        projections[f] = static_cast<uint8_t>(std::min(projections[f] + c.projections[f], 255));
      }
    });
    int64_t distinct = 0, several = 0;
    for (const uint8_t n : projections) {
      distinct += n > 0 ? 1 : 0;
      several += n > 1 ? 1 : 0;
    }
    std::size_t poolBytes = 0;
    scratch_.forEach([&](const SweepScratch& s) {
      poolBytes += s.pool.capacity() * sizeof(detail::OverflowEntry) +
                   s.pixels.capacity() * sizeof(detail::PixelList);
    });
    stats.add("composite", total.compositeSeconds);
    stats.count("tiles", static_cast<int64_t>(tiles.size()));
    stats.count("faces_projected", total.facesProjected);
    stats.count("faces_projected_distinct", distinct);
    stats.count("faces_projected_in_several_tiles", several);
    stats.count("face_projections_repeated", total.facesProjected - distinct);
    stats.count("pseudo_faces", static_cast<int64_t>(setup.totalFaces() - setup.faceCount));
    stats.count("intersections", total.intersections);
    stats.count("segments", total.segments);
    stats.count("peak_pixel_entries", total.peakEntries);
    stats.values["pixel_pool_bytes"] = static_cast<double>(poolBytes);
    stats.values["frame_setup_bytes"] = static_cast<double>(frameSetupBytes(setup));
    const double frameSeconds = frameWatch.seconds();
    stats.add("frame", frameSeconds);
    if (frameSeconds > 0) {
      stats.values["tets_per_second"] = static_cast<double>(data_.mesh->tetCount()) / frameSeconds;
    }
    return image;
  }

  // Face setup storage of a frame, taken from the renderer's spares and returned after the frame,
  // so that consecutive frames reuse it instead of faulting in fresh pages each time.
  struct SpareSetup {
    explicit SpareSetup(const ZSweepRenderer& r) : renderer(r) {
      const std::lock_guard lock(renderer.spareMutex_);
      if (renderer.spareSetups_.empty()) {
        setup = std::make_unique<detail::FrameSetup>();
      } else {
        setup = std::move(renderer.spareSetups_.back());
        renderer.spareSetups_.pop_back();
      }
    }
    ~SpareSetup() {
      const std::lock_guard lock(renderer.spareMutex_);
      renderer.spareSetups_.push_back(std::move(setup));
    }
    SpareSetup(const SpareSetup&) = delete;
    SpareSetup& operator=(const SpareSetup&) = delete;
    const ZSweepRenderer& renderer;
    std::unique_ptr<detail::FrameSetup> setup;
  };

  static std::size_t frameSetupBytes(const detail::FrameSetup& s) {
    return s.screenX.size() * (sizeof(double) * 3 + sizeof(uint64_t) + sizeof(uint32_t)) +
           s.rankDepth.size() * sizeof(float) +
           s.rects.size() * (sizeof(ScreenRect) + sizeof(detail::FaceRaster) + sizeof(uint32_t)) +
           s.polygons.size() * sizeof(detail::ScreenPolygon) +
           s.pseudoCell.size() * sizeof(int32_t);
  }

  SceneData data_;
  RenderOptions options_;
  std::unique_ptr<SpatialIndex> index_;
  std::unique_ptr<Integrator> integrator_;
  std::vector<std::array<int32_t, 2>> walkFaceCells_;
  std::vector<uint8_t> walkLeftOut_;
  detail::WalkCells walk_;
  bool vectorSpans_ = false;
  std::optional<PartBox> clipBox_;  // a part's box (data mode), or every ray whole
  // Pixel-list pools and per-tile buffers, per worker thread, reused across tiles and frames.
  mutable PerThread<SweepScratch> scratch_;
  mutable std::mutex spareMutex_;
  mutable std::vector<std::unique_ptr<detail::FrameSetup>> spareSetups_;
};

}  // namespace

std::unique_ptr<Renderer> makeZSweepRenderer(const SceneData& data, const RenderOptions& options,
                                             RunStats& setupStats) {
  return std::make_unique<ZSweepRenderer>(data, options, nullptr, setupStats);
}

std::unique_ptr<Renderer> makeZSweepPartRenderer(const SceneData& data,
                                                 const RenderOptions& options, const MeshPart& part,
                                                 RunStats& setupStats) {
  return std::make_unique<ZSweepRenderer>(data, options, &part, setupStats);
}

}  // namespace vf
