// Data mode for volumes: rank 0 reads the volume, splits the brick grid by a k-d tree into one
// box of whole bricks per rank (balanced by the bricks' non-empty voxels), and sends every rank
// the voxels its bricks hold (the box plus the one-voxel halo). Each rank builds the global brick
// grid's geometry but fills only its bricks, casts them with the bricks method's own passes, and
// the ranks composite the sub-images in the global visibility order (exact or sepia), which makes
// the frame bit for bit the single-node `--blend pipeline` frame.
#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/common.hpp>

#include "distributed/compositor.h"
#include "distributed/kd_split.h"
#include "distributed/rank_renderers.h"
#include "engine/error.h"
#include "engine/memory_budget.h"
#include "passes/bricks/bricks_types.h"

namespace vf::dist {
namespace {

// The geometry of a volume without its voxels.
Volume geometryOf(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin) {
  Volume v;
  v.dims = dims;
  v.spacing = spacing;
  v.origin = origin;
  return v;
}

// Per brick: its region's voxel count when the transfer function shows some of its values, a
// hundredth of it when not (an empty brick is skipped, nearly free).
std::vector<double> brickWeights(const detail::BrickGrid& grid, const Volume& volume,
                                 const TransferFunction& tf) {
  std::vector<double> weights;
  for (const detail::Brick& b : grid.bricks) {
    float lo = std::numeric_limits<float>::infinity();
    float hi = -std::numeric_limits<float>::infinity();
    if (!grid.emptyBox) {
      for (int k = 0; k < b.dataDims.z; ++k) {
        for (int j = 0; j < b.dataDims.y; ++j) {
          for (int i = 0; i < b.dataDims.x; ++i) {
            const float v = volume.at(b.dataLo.x + i, b.dataLo.y + j, b.dataLo.z + k);
            if (std::isfinite(v)) {
              lo = std::min(lo, v);
              hi = std::max(hi, v);
            }
          }
        }
      }
    }
    const glm::dvec3 region(glm::max(b.hi - b.lo, glm::ivec3(1)));
    const double voxels = region.x * region.y * region.z;
    const bool visible = lo <= hi && tf.maxOpacity(lo, hi) > 0.0;
    weights.push_back(visible ? voxels : 0.01 * voxels);
  }
  return weights;
}

// The voxels the bricks of a box hold: [lo, lo + dims).
struct PartRange {
  glm::ivec3 lo{0};
  glm::ivec3 dims{0};
};

PartRange partOf(const detail::BrickGrid& grid, const BrickBox& box) {
  if (box.empty() || grid.emptyBox) return {};
  glm::ivec3 lo(std::numeric_limits<int>::max()), end(std::numeric_limits<int>::min());
  for (const detail::Brick& b : grid.bricks) {
    if (!box.contains(b.cell)) continue;
    lo = glm::min(lo, b.dataLo);
    end = glm::max(end, b.dataLo + b.dataDims);
  }
  return {lo, end - lo};
}

Volume cutPart(const Volume& volume, const PartRange& range) {
  Volume part = geometryOf(range.dims, volume.spacing, volume.origin);
  part.voxels.resize(part.voxelCount());
  std::size_t out = 0;
  for (int k = 0; k < range.dims.z; ++k) {
    for (int j = 0; j < range.dims.y; ++j) {
      const float* row = &volume.voxels[static_cast<std::size_t>(range.lo.x) +
                                        static_cast<std::size_t>(volume.dims.x) *
                                            (static_cast<std::size_t>(range.lo.y + j) +
                                             static_cast<std::size_t>(volume.dims.y) *
                                                 static_cast<std::size_t>(range.lo.z + k))];
      std::copy_n(row, range.dims.x, part.voxels.begin() + static_cast<std::ptrdiff_t>(out));
      out += static_cast<std::size_t>(range.dims.x);
    }
  }
  return part;
}

void putTransferFunction(ByteWriter& w, const TransferFunction& tf) {
  w.putArray(tf.colorNodes().data(), tf.colorNodes().size());
  w.putArray(tf.opacityNodes().data(), tf.opacityNodes().size());
  w.put(tf.unitDistance());
}

TransferFunction getTransferFunction(ByteReader& r) {
  std::vector<ColorNode> color = r.getArray<ColorNode>();
  std::vector<OpacityNode> opacity = r.getArray<OpacityNode>();
  const double unit = r.get<double>();
  return TransferFunction(std::move(color), std::move(opacity), unit);
}

void putSplit(ByteWriter& w, const KdSplit& split) {
  w.put<std::uint64_t>(split.nodes.size());
  for (const KdSplit::Node& n : split.nodes) {
    w.put(n.axis);
    w.put(n.cut);
    w.put(n.low);
    w.put(n.high);
    w.putArray(n.ranks.data(), n.ranks.size());
  }
  w.putArray(split.boxes.data(), split.boxes.size());
}

KdSplit getSplit(ByteReader& r) {
  KdSplit split;
  split.nodes.resize(r.get<std::uint64_t>());
  for (KdSplit::Node& n : split.nodes) {
    n.axis = r.get<int>();
    n.cut = r.get<int>();
    n.low = r.get<int>();
    n.high = r.get<int>();
    n.ranks = r.getArray<int>();
  }
  split.boxes = r.getArray<BrickBox>();
  return split;
}

class DataModeRenderer final : public RankRenderer {
 public:
  DataModeRenderer(detail::BricksSetup setup, KdSplit split, std::vector<char> mine,
                   CompositeSchedule schedule)
      : setup_(std::move(setup)),
        split_(std::move(split)),
        mine_(std::move(mine)),
        compositor_(makeCompositor(schedule)) {}

  void renderShare(const View& view, RunStats& stats) override {
    const Stopwatch orderWatch;
    const std::vector<int> order = detail::visibilityOrder(setup_.grid, view);
    position_.assign(order.size(), 0);
    std::vector<int> myOrder;
    for (std::size_t i = 0; i < order.size(); ++i) {
      position_[static_cast<std::size_t>(order[i])] = static_cast<int>(i);
      if (mine_[static_cast<std::size_t>(order[i])]) myOrder.push_back(order[i]);
    }
    rankOrder_ = rankOrder(split_, setup_.grid.planes, view);
    stats.add("visibility_order", orderWatch.seconds());
    subs_ = detail::castBricks(setup_, view, myOrder, true, stats);
    width_ = view.widthPx();
    height_ = view.heightPx();
  }

  Image assemble(Communicator& comm, RunStats& stats) override {
    const Stopwatch watch;
    CompositeFrame frame;
    frame.widthPx = width_;
    frame.heightPx = height_;
    frame.rankOrder = rankOrder_;
    for (const detail::SubImage& s : subs_) {
      frame.layers.push_back({position_[static_cast<std::size_t>(s.brick)],
                              {s.rect.x0, s.rect.y0, s.rect.x1, s.rect.y1},
                              s.pixels.get()});
    }
    Image image = compositor_->composite(comm, frame);
    subs_.clear();
    stats.add("composite", watch.seconds());
    return image;
  }

 private:
  detail::BricksSetup setup_;
  KdSplit split_;
  std::vector<char> mine_;  // per brick: this rank casts it
  std::unique_ptr<Compositor> compositor_;
  std::vector<int> position_;  // per brick: its place in this frame's visibility order
  std::vector<int> rankOrder_;
  std::vector<detail::SubImage> subs_;
  int width_ = 0, height_ = 0;
};

}  // namespace

DataModeSetup setUpDataMode(Communicator& comm, const SceneData* rootData,
                            const RenderOptions& options, RunStats& setupStats) {
  const int me = comm.rank();
  const glm::ivec3 counts(options.bricks.bricksX, options.bricks.bricksY, options.bricks.bricksZ);
  const Stopwatch watch;

  // Rank 0: the split and the voxel range of every rank's part.
  Bytes header;
  std::vector<PartRange> ranges;
  runPhase(comm, "distribute", [&] {
    if (me != 0) return;
    const Volume& volume = *rootData->volume;
    const detail::BrickGrid layout = detail::layoutBricks(volume, counts, options.bricks.halo);
    const KdSplit split = splitBricks(
        layout.counts, brickWeights(layout, volume, rootData->transferFunction), comm.size());
    ByteWriter w;
    w.put(volume.dims);
    w.put(volume.spacing);
    w.put(volume.origin);
    w.put(rootData->bounds);
    putTransferFunction(w, rootData->transferFunction);
    putSplit(w, split);
    header = w.take();
    for (int r = 0; r < comm.size(); ++r) {
      ranges.push_back(partOf(layout, split.boxes[static_cast<std::size_t>(r)]));
    }
  });
  header = broadcastFromRoot(comm, std::move(header));
  // One part at a time, so that rank 0 holds the volume and one part at once.
  auto partMessage = [&](int r) {
    const PartRange& range = ranges[static_cast<std::size_t>(r)];
    ByteWriter p;
    p.put(range.lo);
    p.put(range.dims);
    const Volume part = cutPart(*rootData->volume, range);
    p.putArray(part.voxels.data(), part.voxels.size());
    return p.take();
  };
  Bytes myPart;
  if (me == 0) {
    for (int r = 1; r < comm.size(); ++r) {
      comm.send(r, kTagData, partMessage(r));
      comm.flush();
    }
    myPart = partMessage(0);
  } else {
    myPart = comm.receive(0, kTagData);
  }

  DataModeSetup out;
  runPhase(comm, "setup", [&] {
    ByteReader h(header);
    const glm::ivec3 dims = h.get<glm::ivec3>();
    const glm::dvec3 spacing = h.get<glm::dvec3>();
    const glm::dvec3 origin = h.get<glm::dvec3>();
    out.shared.bounds = h.get<Bounds3>();
    out.shared.transferFunction = getTransferFunction(h);
    KdSplit split = getSplit(h);
    ByteReader p(myPart);
    const glm::ivec3 partLo = p.get<glm::ivec3>();
    const glm::ivec3 partDims = p.get<glm::ivec3>();
    Volume part = geometryOf(partDims, spacing, origin);
    part.voxels = p.getArray<float>();
    myPart = Bytes();
    out.rankVolumeBytes = static_cast<std::int64_t>(part.bytes());

    detail::BrickGrid grid =
        detail::layoutBricks(geometryOf(dims, spacing, origin), counts, options.bricks.halo);
    const BrickBox& box = split.boxes[static_cast<std::size_t>(me)];
    std::vector<char> mine(grid.bricks.size(), 0);
    std::int64_t held = 0;
    for (std::size_t i = 0; i < grid.bricks.size(); ++i) {
      mine[i] = box.contains(grid.bricks[i].cell) ? 1 : 0;
      if (mine[i]) {
        const glm::ivec3 d = grid.bricks[i].dataDims;
        held +=
            static_cast<std::int64_t>(d.x) * d.y * d.z * static_cast<std::int64_t>(sizeof(float));
      }
    }
    checkMemoryBudget(static_cast<std::size_t>(out.rankVolumeBytes + held), options.maxMemoryBytes,
                      "rank " + std::to_string(me) + ": its box of the volume and its bricks");
    detail::fillBricks(grid, part, partLo, &mine);
    part = Volume();
    detail::BricksSetup setup =
        detail::makeBricksSetup(std::move(grid), out.shared.transferFunction, options.bricks);
    std::int64_t cast = 0;
    for (std::size_t i = 0; i < mine.size(); ++i) cast += mine[i] && !setup.empty[i] ? 1 : 0;
    setupStats.count("rank_bricks", cast);
    setupStats.count("rank_brick_bytes", held);
    out.renderer = std::make_unique<DataModeRenderer>(std::move(setup), std::move(split),
                                                      std::move(mine), options.composite);
  });
  setupStats.add("data_distribution", watch.seconds());
  return out;
}

}  // namespace vf::dist
