// The bricks method (docs/design.md "The flow graphs", volume frame): brick setup once, then per
// frame visibility order, brick casting, and pipeline (or tree) blending. See README.md.
#include "engine/error.h"
#include "passes/bricks/bricks_types.h"
#include "passes/methods.h"

namespace vf {
namespace {

class BricksRenderer final : public Renderer {
 public:
  BricksRenderer(detail::BricksSetup setup, BlendSchedule blend)
      : setup_(std::move(setup)), blend_(blend) {}

  Image renderFrame(const View& view, RunStats& stats) const override {
    Stopwatch orderWatch;
    const std::vector<int> order = detail::visibilityOrder(setup_.grid, view);
    stats.add("visibility_order", orderWatch.seconds());

    const std::vector<detail::SubImage> subs = detail::castBricks(setup_, view, order, true, stats);

    std::vector<const detail::SubImage*> ordered;
    ordered.reserve(subs.size());
    for (const detail::SubImage& s : subs) ordered.push_back(&s);
    return blend_ == BlendSchedule::Tree
               ? detail::blendTree(ordered, view.widthPx(), view.heightPx(), &stats)
               : detail::blendPipeline(ordered, view.widthPx(), view.heightPx(), &stats);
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
  detail::BricksSetup setup = detail::makeBricksSetup(*data.volume, data.transferFunction, options);
  setupStats.add("brick_setup", watch.seconds());
  const glm::ivec3 counts = setup.grid.counts;
  setupStats.count("bricks", static_cast<std::int64_t>(setup.grid.bricks.size()));
  setupStats.count("bricks_x", counts.x);
  setupStats.count("bricks_y", counts.y);
  setupStats.count("bricks_z", counts.z);
  std::int64_t empty = 0;
  for (char e : setup.empty) empty += e ? 1 : 0;
  setupStats.count("bricks_empty", empty);
  return std::make_unique<BricksRenderer>(std::move(setup), options.blend);
}

}  // namespace vf
