// Image mode: the tiles of the frame dealt to the ranks, costliest first to the least loaded rank
// (largest processing time first, which the bench's scheduling study found to keep ~98%
// efficiency at 16 workers where screen order loses 12-30%). Every rank computes the same deal
// from the same costs: predicted from the data for the first frame (vertices, or the volume's
// screen footprint, per tile), then the per-tile seconds measured in the previous frame,
// exchanged with the tiles. A rank renders its tiles in the dealt order, costliest first, so its
// threads take them largest first too.
#include <algorithm>
#include <numeric>

#include "distributed/rank_renderers.h"
#include "engine/error.h"

namespace vf::dist {
namespace {

// First-frame cost per tile: a mesh's vertices projected into it (up to ~64K of them, evenly
// strided), a volume's pixels inside its projected box; plus one so that no tile is free.
std::vector<double> predictCosts(const SceneData& data, const View& view,
                                 const std::vector<ImageTile>& tiles) {
  std::vector<double> cost(tiles.size(), 1.0);
  const int w = view.widthPx(), h = view.heightPx();
  // Pixel -> tile lookup by columns and rows of the grid.
  std::vector<int> columnTile(static_cast<std::size_t>(w), 0),
      rowTile(static_cast<std::size_t>(h), 0);
  int columns = 0;
  while (columns < static_cast<int>(tiles.size()) &&
         tiles[static_cast<std::size_t>(columns)].y0 == 0) {
    ++columns;
  }
  for (int c = 0; c < columns; ++c) {
    const ImageTile& t = tiles[static_cast<std::size_t>(c)];
    for (int x = t.x0; x < t.x1; ++x) columnTile[static_cast<std::size_t>(x)] = c;
  }
  for (std::size_t i = 0; i < tiles.size(); i += static_cast<std::size_t>(columns)) {
    const ImageTile& t = tiles[i];
    for (int y = t.y0; y < t.y1; ++y) {
      rowTile[static_cast<std::size_t>(y)] =
          static_cast<int>(i / static_cast<std::size_t>(columns));
    }
  }
  auto addAt = [&](double xPx, double yPx, double amount) {
    if (!(xPx >= 0.0 && xPx < w && yPx >= 0.0 && yPx < h)) return;
    const int tx = columnTile[static_cast<std::size_t>(xPx)];
    const int ty = rowTile[static_cast<std::size_t>(yPx)];
    cost[static_cast<std::size_t>(ty * columns + tx)] += amount;
  };
  if (data.mesh) {
    const auto& positions = data.mesh->positions;
    const std::size_t stride = std::max<std::size_t>(1, positions.size() / 65536);
    for (std::size_t i = 0; i < positions.size(); i += stride) {
      const glm::dvec3 p(positions[i]);
      if (!view.parallel() && !(view.depth(p) > 0.0)) continue;
      const glm::dvec2 s = view.project(p);
      addAt(s.x, s.y, 1.0);
    }
    return cost;
  }
  // A volume: its box's screen rectangle (the whole frame when the eye is at or inside it).
  double x0 = 0.0, y0 = 0.0, x1 = w, y1 = h;
  bool behind = false;
  double xs[2] = {data.bounds.lo.x, data.bounds.hi.x};
  double ys[2] = {data.bounds.lo.y, data.bounds.hi.y};
  double zs[2] = {data.bounds.lo.z, data.bounds.hi.z};
  double minX = 1e300, minY = 1e300, maxX = -1e300, maxY = -1e300;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 p(xs[c & 1], ys[(c >> 1) & 1], zs[(c >> 2) & 1]);
    if (!view.parallel() && !(view.depth(p) > 0.0)) behind = true;
    const glm::dvec2 s = view.project(p);
    minX = std::min(minX, s.x);
    minY = std::min(minY, s.y);
    maxX = std::max(maxX, s.x);
    maxY = std::max(maxY, s.y);
  }
  if (!behind) {
    x0 = std::clamp(minX, 0.0, double(w));
    x1 = std::clamp(maxX, 0.0, double(w));
    y0 = std::clamp(minY, 0.0, double(h));
    y1 = std::clamp(maxY, 0.0, double(h));
  }
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const ImageTile& t = tiles[i];
    const double ox = std::max(0.0, std::min(x1, double(t.x1)) - std::max(x0, double(t.x0)));
    const double oy = std::max(0.0, std::min(y1, double(t.y1)) - std::max(y0, double(t.y0)));
    cost[i] += ox * oy;
  }
  return cost;
}

// Largest cost first, each to the rank with the least cost so far (ties: the lower rank).
std::vector<std::vector<int>> dealTiles(const std::vector<double>& cost, int ranks) {
  std::vector<int> byCost(cost.size());
  std::iota(byCost.begin(), byCost.end(), 0);
  std::stable_sort(byCost.begin(), byCost.end(), [&](int a, int b) {
    return cost[static_cast<std::size_t>(a)] > cost[static_cast<std::size_t>(b)];
  });
  std::vector<std::vector<int>> deal(static_cast<std::size_t>(ranks));
  std::vector<double> load(static_cast<std::size_t>(ranks), 0.0);
  for (const int t : byCost) {
    const std::size_t r =
        static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
    deal[r].push_back(t);
    load[r] += cost[static_cast<std::size_t>(t)];
  }
  return deal;
}

class ImageModeRenderer final : public RankRenderer {
 public:
  ImageModeRenderer(int rank, int ranks, std::shared_ptr<const Renderer> renderer,
                    const SceneData& data, const RenderOptions& options)
      : rank_(rank),
        ranks_(ranks),
        renderer_(std::move(renderer)),
        data_(data),
        options_(options) {}

  void renderShare(const View& view, RunStats& stats) override {
    tiles_ = frameTileGrid(view.widthPx(), view.heightPx(), options_.tiles);
    if (measured_.size() != tiles_.size()) measured_ = predictCosts(data_, view, tiles_);
    deal_ = dealTiles(measured_, ranks_);
    const std::vector<int>& mine = deal_[static_cast<std::size_t>(rank_)];
    std::vector<ImageTile> share;
    for (const int t : mine) share.push_back(tiles_[static_cast<std::size_t>(t)]);
    stats.count("rank_tiles", static_cast<std::int64_t>(share.size()));
    mySeconds_.assign(mine.size(), 0.0);
    if (share.empty()) {
      image_ = Image();
      return;
    }
    RunStats frame;
    image_ = renderer_->renderTiles(view, share, frame);
    // A method that times its tiles reports one cost per tile in the order given.
    if (frame.workItemSeconds.size() == share.size()) mySeconds_ = frame.workItemSeconds;
    frame.workItemSeconds.clear();
    stats.merge(frame);
  }

  Image assemble(Communicator& comm, RunStats& stats) override {
    const Stopwatch watch;
    Image frame;
    if (rank_ != 0) {
      ByteWriter w;
      for (const int t : deal_[static_cast<std::size_t>(rank_)]) putTile(w, t);
      comm.send(0, kTagTiles, w.take());
    } else {
      frame = Image(image_.width > 0 ? image_.width : tiles_.back().x1,
                    image_.height > 0 ? image_.height : tiles_.back().y1);
      for (const int t : deal_[0]) copyTile(image_, frame, tiles_[static_cast<std::size_t>(t)]);
      for (int r = 1; r < ranks_; ++r) {
        const Bytes message = comm.receive(r, kTagTiles);
        ByteReader reader(message);
        for (const int t : deal_[static_cast<std::size_t>(r)]) {
          const ImageTile& tile = tiles_[static_cast<std::size_t>(t)];
          for (int y = tile.y0; y < tile.y1; ++y) {
            reader.getInto(&frame.at(tile.x0, y), static_cast<std::size_t>(tile.width()));
          }
        }
      }
    }
    // The next frame's deal: every tile's measured seconds, if every rank measured its tiles.
    ByteWriter w;
    w.putArray(mySeconds_.data(), mySeconds_.size());
    const std::vector<Bytes> all = allGather(comm, w.take());
    std::vector<double> next(tiles_.size(), 0.0);
    bool complete = true;
    for (int r = 0; r < ranks_; ++r) {
      ByteReader reader(all[static_cast<std::size_t>(r)]);
      const std::vector<double> seconds = reader.getArray<double>();
      const std::vector<int>& dealt = deal_[static_cast<std::size_t>(r)];
      for (std::size_t i = 0; i < dealt.size(); ++i) {
        if (!(seconds[i] > 0.0)) complete = false;
        next[static_cast<std::size_t>(dealt[i])] = seconds[i];
      }
    }
    if (complete) measured_ = next;
    image_ = Image();
    comm.flush();
    stats.add("composite", watch.seconds());
    return frame;
  }

 private:
  void putTile(ByteWriter& w, int t) const {
    const ImageTile& tile = tiles_[static_cast<std::size_t>(t)];
    for (int y = tile.y0; y < tile.y1; ++y) {
      // Rows without a count: rank 0 knows every tile's size.
      w.putRaw(&image_.at(tile.x0, y), static_cast<std::size_t>(tile.width()));
    }
  }

  static void copyTile(const Image& from, Image& to, const ImageTile& tile) {
    for (int y = tile.y0; y < tile.y1; ++y) {
      std::copy_n(&from.at(tile.x0, y), tile.width(), &to.at(tile.x0, y));
    }
  }

  int rank_, ranks_;
  std::shared_ptr<const Renderer> renderer_;
  const SceneData& data_;
  RenderOptions options_;
  std::vector<ImageTile> tiles_;
  std::vector<double> measured_;  // per tile: predicted, or seconds of the previous frame
  std::vector<std::vector<int>> deal_;
  std::vector<double> mySeconds_;
  Image image_;
};

}  // namespace

std::unique_ptr<RankRenderer> makeImageModeRenderer(const Communicator& comm,
                                                    std::shared_ptr<const Renderer> renderer,
                                                    const SceneData& data,
                                                    const RenderOptions& options) {
  return std::make_unique<ImageModeRenderer>(comm.rank(), comm.size(), std::move(renderer), data,
                                             options);
}

}  // namespace vf::dist
