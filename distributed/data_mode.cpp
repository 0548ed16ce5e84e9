// Data mode for volumes: the brick grid is split by a k-d tree into one box of whole bricks per
// rank (balanced by the bricks' non-empty voxels), and every rank gets the voxels its bricks hold
// (the box plus the one-voxel halo): from the file itself when its samples lie in one raw run
// (each rank surveys a slab of planes for the weights, then reads its box), or from rank 0, which
// reads the whole volume (compressed, ASCII and other files) and sends each rank its box. Each rank
// builds the global brick grid's geometry but fills only its bricks, casts them with the bricks
// method's own passes, and the ranks composite the sub-images in the global visibility order (exact
// or sepia), which makes the frame bit for bit the single-node `--blend pipeline` frame.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include <glm/common.hpp>

#include "datasets/scene_loader.h"
#include "datasets/volume_io.h"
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

// The range of a brick's finite voxels (lo > hi: none).
struct ValueSpan {
  float lo = std::numeric_limits<float>::infinity();
  float hi = -std::numeric_limits<float>::infinity();
  void add(float v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void merge(const ValueSpan& other) {
    lo = std::min(lo, other.lo);
    hi = std::max(hi, other.hi);
  }
};

// Per brick, over the whole volume in memory.
std::vector<ValueSpan> brickSpans(const detail::BrickGrid& grid, const Volume& volume) {
  std::vector<ValueSpan> spans(grid.bricks.size());
  if (grid.emptyBox) return spans;
  for (std::size_t b = 0; b < grid.bricks.size(); ++b) {
    const detail::Brick& brick = grid.bricks[b];
    for (int k = 0; k < brick.dataDims.z; ++k) {
      for (int j = 0; j < brick.dataDims.y; ++j) {
        for (int i = 0; i < brick.dataDims.x; ++i) {
          const float v = volume.at(brick.dataLo.x + i, brick.dataLo.y + j, brick.dataLo.z + k);
          if (std::isfinite(v)) spans[b].add(v);
        }
      }
    }
  }
  return spans;
}

// Per brick: its region's voxel count when the transfer function shows some of its values, a
// hundredth of it when not (an empty brick is skipped, nearly free).
std::vector<double> brickWeights(const detail::BrickGrid& grid, const std::vector<ValueSpan>& spans,
                                 const TransferFunction& tf) {
  std::vector<double> weights;
  for (std::size_t b = 0; b < grid.bricks.size(); ++b) {
    const detail::Brick& brick = grid.bricks[b];
    const glm::dvec3 region(glm::max(brick.hi - brick.lo, glm::ivec3(1)));
    const double voxels = region.x * region.y * region.z;
    const bool visible =
        spans[b].lo <= spans[b].hi && tf.maxOpacity(spans[b].lo, spans[b].hi) > 0.0;
    weights.push_back(visible ? voxels : 0.01 * voxels);
  }
  return weights;
}

// A volume read in parts, before the split: every rank reads a slab of whole planes (a few
// megabytes at a time) and notes each brick's finite range and the range of the values that are
// not NaN, which rank 0 merges into the bricks' weights and the transfer function's range.
struct Survey {
  std::vector<ValueSpan> bricks;
  ValueSpan values;  // every value but NaN
  std::int64_t bytesRead = 0;
};

Survey surveySlab(const detail::BrickGrid& grid, const VolumeBoxReader& reader, int z0, int z1) {
  Survey survey;
  survey.bricks.resize(grid.bricks.size());
  const glm::ivec3 dims = reader.geometry().dims;
  const std::size_t plane = static_cast<std::size_t>(dims.x) * static_cast<std::size_t>(dims.y);
  constexpr std::size_t kChunkBytes = std::size_t{16} << 20;
  const int planes = static_cast<int>(std::max<std::size_t>(1, kChunkBytes / (plane * 4)));
  for (int z = z0; z < z1; z += planes) {
    const int n = std::min(planes, z1 - z);
    const std::vector<float> chunk = reader.readBox({0, 0, z}, {dims.x, dims.y, n});
    survey.bytesRead += static_cast<std::int64_t>(chunk.size() * reader.sampleBytes());
    for (const float v : chunk) {
      if (!std::isnan(v)) survey.values.add(v);
    }
    if (grid.emptyBox) continue;
    for (std::size_t b = 0; b < grid.bricks.size(); ++b) {
      const detail::Brick& brick = grid.bricks[b];
      const int k0 = std::max(z, brick.dataLo.z);
      const int k1 = std::min(z + n, brick.dataLo.z + brick.dataDims.z);
      for (int k = k0; k < k1; ++k) {
        for (int j = 0; j < brick.dataDims.y; ++j) {
          const float* row = &chunk[static_cast<std::size_t>(brick.dataLo.x) +
                                    static_cast<std::size_t>(dims.x) *
                                        static_cast<std::size_t>(brick.dataLo.y + j) +
                                    plane * static_cast<std::size_t>(k - z)];
          for (int i = 0; i < brick.dataDims.x; ++i) {
            if (std::isfinite(row[i])) survey.bricks[b].add(row[i]);
          }
        }
      }
    }
  }
  return survey;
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

DataModeSetup setUpDataMode(Communicator& comm, const DataModeInput& input,
                            const RenderOptions& options, RunStats& setupStats) {
  const int me = comm.rank();
  const int ranks = comm.size();
  const glm::ivec3 counts(options.bricks.bricksX, options.bricks.bricksY, options.bricks.bricksZ);
  const Stopwatch watch;
  DataModeSetup out;

  // Rank 0 decides how the voxels travel: every rank reads its box from the file, or rank 0
  // reads the whole volume and sends the boxes. A rank that cannot follow fails the phase.
  ByteWriter choice;
  choice.put<std::uint8_t>(me == 0 && input.boxReader != nullptr ? 1 : 0);
  const Bytes choiceMessage = broadcastFromRoot(comm, choice.take());
  ByteReader chosen(choiceMessage);
  const bool inParts = chosen.get<std::uint8_t>() != 0;
  runPhase(comm, "distribute", [&] {
    if (inParts && input.boxReader == nullptr) {
      throw DataError(
          "the volume file cannot be read in parts here but can on rank 0: the ranks see "
          "different files");
    }
  });

  // In parts: every rank surveys a slab of planes for the bricks' weights and the value range.
  std::optional<Volume> geometry;
  std::vector<Bytes> surveys;
  if (inParts) {
    geometry = input.boxReader->geometry();
    Bytes mine;
    runPhase(comm, "survey", [&] {
      const detail::BrickGrid layout = detail::layoutBricks(*geometry, counts, options.bricks.halo);
      const int z0 = static_cast<int>(static_cast<long long>(geometry->dims.z) * me / ranks);
      const int z1 = static_cast<int>(static_cast<long long>(geometry->dims.z) * (me + 1) / ranks);
      const Survey survey = surveySlab(layout, *input.boxReader, z0, z1);
      out.fileBytesRead += survey.bytesRead;
      ByteWriter w;
      w.put(geometry->dims);
      w.put(survey.values);
      w.putArray(survey.bricks.data(), survey.bricks.size());
      mine = w.take();
    });
    surveys = gatherToRoot(comm, std::move(mine));
  }

  // Rank 0: the split and the voxel range of every rank's part.
  Bytes header;
  std::vector<PartRange> ranges;
  runPhase(comm, "distribute", [&] {
    if (me != 0) return;
    SceneData layoutData;
    const SceneData* data = input.rootData;
    std::vector<ValueSpan> spans;
    if (inParts) {
      ValueSpan values;
      for (int r = 0; r < ranks; ++r) {
        ByteReader reader(surveys[static_cast<std::size_t>(r)]);
        if (reader.get<glm::ivec3>() != geometry->dims) {
          throw DataError("rank " + std::to_string(r) +
                          " read a volume of other dims than rank 0: the ranks see different "
                          "files");
        }
        values.merge(reader.get<ValueSpan>());
        const std::vector<ValueSpan> bricks = reader.getArray<ValueSpan>();
        spans.resize(bricks.size());
        for (std::size_t b = 0; b < bricks.size(); ++b) spans[b].merge(bricks[b]);
      }
      layoutData = volumeSceneLayout(*geometry, values.lo, values.hi, *input.scene);
      data = &layoutData;
    } else {
      const Volume& whole = *input.rootData->volume;
      geometry = geometryOf(whole.dims, whole.spacing, whole.origin);
    }
    const detail::BrickGrid layout = detail::layoutBricks(*geometry, counts, options.bricks.halo);
    if (!inParts) spans = brickSpans(layout, *input.rootData->volume);
    const KdSplit split =
        splitBricks(layout.counts, brickWeights(layout, spans, data->transferFunction), ranks);
    ByteWriter w;
    w.put(geometry->dims);
    w.put(geometry->spacing);
    w.put(geometry->origin);
    w.put(data->bounds);
    putTransferFunction(w, data->transferFunction);
    putSplit(w, split);
    header = w.take();
    for (int r = 0; r < ranks; ++r) {
      ranges.push_back(partOf(layout, split.boxes[static_cast<std::size_t>(r)]));
    }
  });
  header = broadcastFromRoot(comm, std::move(header));
  ByteReader h(header);
  const glm::ivec3 dims = h.get<glm::ivec3>();
  const glm::dvec3 spacing = h.get<glm::dvec3>();
  const glm::dvec3 origin = h.get<glm::dvec3>();
  out.shared.bounds = h.get<Bounds3>();
  out.shared.transferFunction = getTransferFunction(h);
  KdSplit split = getSplit(h);
  out.voxels = static_cast<std::int64_t>(dims.x) * dims.y * dims.z;
  detail::BrickGrid grid =
      detail::layoutBricks(geometryOf(dims, spacing, origin), counts, options.bricks.halo);
  const BrickBox& box = split.boxes[static_cast<std::size_t>(me)];
  std::vector<char> mine(grid.bricks.size(), 0);
  std::int64_t held = 0;
  for (std::size_t i = 0; i < grid.bricks.size(); ++i) {
    mine[i] = box.contains(grid.bricks[i].cell) ? 1 : 0;
    if (mine[i]) {
      const glm::ivec3 d = grid.bricks[i].dataDims;
      held += static_cast<std::int64_t>(d.x) * d.y * d.z * static_cast<std::int64_t>(sizeof(float));
    }
  }
  const PartRange range = partOf(grid, box);
  const std::int64_t partBytes = static_cast<std::int64_t>(range.dims.x) * range.dims.y *
                                 range.dims.z * static_cast<std::int64_t>(sizeof(float));
  auto checkBudget = [&] {
    checkMemoryBudget(static_cast<std::size_t>(partBytes + held), options.maxMemoryBytes,
                      "rank " + std::to_string(me) + ": its box of the volume and its bricks");
  };

  Volume part = geometryOf(range.dims, spacing, origin);
  if (inParts) {
    // Every rank reads its own box (with the halo) from the file.
    runPhase(comm, "read", [&] {
      checkBudget();
      part.voxels = input.boxReader->readBox(range.lo, range.dims);
      out.fileBytesRead +=
          static_cast<std::int64_t>(part.voxels.size() * input.boxReader->sampleBytes());
    });
  } else {
    // One part at a time, so that rank 0 holds the volume and one part at once.
    auto partMessage = [&](int r) {
      const PartRange& rr = ranges[static_cast<std::size_t>(r)];
      ByteWriter p;
      p.put(rr.lo);
      p.put(rr.dims);
      const Volume cut = cutPart(*input.rootData->volume, rr);
      p.putArray(cut.voxels.data(), cut.voxels.size());
      return p.take();
    };
    Bytes myPart;
    if (me == 0) {
      for (int r = 1; r < ranks; ++r) {
        comm.send(r, kTagData, partMessage(r));
        comm.flush();
      }
      myPart = partMessage(0);
    } else {
      myPart = comm.receive(0, kTagData);
    }
    runPhase(comm, "setup", [&] {
      checkBudget();
      ByteReader p(myPart);
      if (p.get<glm::ivec3>() != range.lo || p.get<glm::ivec3>() != range.dims) {
        throw std::logic_error("distributed: a part arrived with another box than the split's");
      }
      part.voxels = p.getArray<float>();
    });
  }
  out.rankVolumeBytes = static_cast<std::int64_t>(part.bytes());

  runPhase(comm, "setup", [&] {
    detail::fillBricks(grid, part, range.lo, &mine);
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
