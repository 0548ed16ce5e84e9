// The bricks method (docs/design.md "The flow graphs", volume frame): brick setup once, then per
// frame visibility order and one graph in which brick casting feeds pipeline (or tree) blending
// strip by strip (README.md "The graph").
#include <algorithm>

#include "engine/error.h"
#include "engine/flow_graph.h"
#include "engine/threads.h"
#include "passes/bricks/bricks_types.h"
#include "passes/methods.h"

namespace vf {
namespace {

// A piece of a sub-image: its rows in one strip, the lane that strip blends in, and the piece's
// place among the strip's pieces front to back.
struct Piece {
  detail::SubImage* sub;
  int strip;
  std::size_t position;
};

}  // namespace

namespace detail {

Image renderBricksFrame(const BricksSetup& setup, const View& view, BlendSchedule schedule,
                        RunStats& stats, const std::vector<PixelRect>* clips) {
  const Stopwatch orderWatch;
  const std::vector<int> order = visibilityOrder(setup.grid, view);
  stats.add("visibility_order", orderWatch.seconds());

  if (schedule == BlendSchedule::Tree) {
    // A strip's tree needs every piece of the strip, and the back bricks' pieces, cast last,
    // reach nearly every strip: overlapping gains nothing there (bench/EXPERIMENTS.md), so the
    // tree blends once casting is done.
    const std::vector<SubImage> subs = castBricks(setup, view, order, true, stats, clips);
    std::vector<const SubImage*> ordered;
    ordered.reserve(subs.size());
    for (const SubImage& s : subs) ordered.push_back(&s);
    return blendTree(ordered, view.widthPx(), view.heightPx(), &stats);
  }

  std::vector<SubImage> subs = allocateSubImages(setup, view, order, true, stats, clips);
  Image frame(view.widthPx(), view.heightPx());
  const int strips = (frame.height + kStripRows - 1) / kStripRows;
  // Front sub-images first, so that every strip can start blending early.
  std::vector<Piece> pieces;
  std::vector<std::size_t> stripPieces(static_cast<std::size_t>(strips), 0);
  for (SubImage& sub : subs) {
    for (int strip = sub.rect.y0 / kStripRows; strip * kStripRows < sub.rect.y1; ++strip) {
      pieces.push_back({&sub, strip, stripPieces[static_cast<std::size_t>(strip)]++});
    }
  }

  PerThread<std::int64_t> samples;
  FlowGraph graph;
  auto pending = graph.source(pieces.size(), [&](std::size_t i) { return pieces[i]; });
  // The sub-image's pixels are written here and read by blending once the lane has the piece.
  auto cast = graph.map(pending, "brick_casting", FlowGraph::kUnlimited, [&](Piece& piece) {
    SubImage& sub = *piece.sub;
    const int y0 = std::max(piece.strip * kStripRows, sub.rect.y0);
    const int y1 = std::min((piece.strip + 1) * kStripRows, sub.rect.y1);
    samples.local() += castBrickRows(setup, view, sub, y0, y1);
    return piece;
  });
  graph.orderedLanes(
      cast, "blending", static_cast<std::size_t>(strips),
      [](const Piece& piece) { return static_cast<std::size_t>(piece.strip); },
      [](const Piece& piece) { return piece.position; },
      [&](Piece& piece) {
        const int y0 = piece.strip * kStripRows;
        blendUnder(*piece.sub, y0, y0 + kStripRows, frame);
      });
  graph.run(&stats);

  std::int64_t total = 0;
  samples.forEach([&](std::int64_t n) { total += n; });
  stats.count("samples", total);
  return frame;
}

}  // namespace detail

namespace {

class BricksRenderer final : public Renderer {
 public:
  BricksRenderer(detail::BricksSetup setup, BlendSchedule blend)
      : setup_(std::move(setup)), blend_(blend) {}

  std::size_t setupBytes() const override { return detail::bricksSetupBytes(setup_); }

  Image renderFrame(const View& view, RunStats& stats) const override {
    return detail::renderBricksFrame(setup_, view, blend_, stats);
  }

  // A pixel's value depends only on its ray and the bricks' order, so the sub-images of a share
  // of the frame are the whole sub-images' pixels there.
  Image renderTiles(const View& view, const std::vector<ImageTile>& tiles,
                    RunStats& stats) const override {
    std::vector<detail::PixelRect> clips;
    for (const ImageTile& t : tiles) {
      if (t.x0 < 0 || t.y0 < 0 || t.x1 > view.widthPx() || t.y1 > view.heightPx()) {
        throw UsageError("bricks: a tile lies outside the frame");
      }
      clips.push_back({t.x0, t.y0, t.x1, t.y1});
    }
    return detail::renderBricksFrame(setup_, view, blend_, stats, &clips);
  }

 private:
  detail::BricksSetup setup_;
  BlendSchedule blend_;
};

}  // namespace

std::unique_ptr<Renderer> makeBricksRenderer(const SceneData& data, const RenderOptions& options,
                                             RunStats& setupStats) {
  if (data.volume == nullptr) throw UsageError("method 'bricks' needs a volume");
  const Stopwatch watch;
  detail::BricksSetup setup =
      detail::makeBricksSetup(*data.volume, data.transferFunction, options.bricks);
  setupStats.add("brick_setup", watch.seconds());
  const glm::ivec3 counts = setup.grid.counts;
  setupStats.count("bricks", static_cast<std::int64_t>(setup.grid.bricks.size()));
  setupStats.count("bricks_x", counts.x);
  setupStats.count("bricks_y", counts.y);
  setupStats.count("bricks_z", counts.z);
  std::int64_t empty = 0;
  for (char e : setup.empty) empty += e ? 1 : 0;
  setupStats.count("bricks_empty", empty);
  return std::make_unique<BricksRenderer>(std::move(setup), options.bricks.blend);
}

}  // namespace vf
