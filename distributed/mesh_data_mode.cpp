// Data mode for tetrahedral meshes: every rank loads a share of the cells (the pieces of a .pvtu
// dealt to it, or rank 0 the whole of a single file), the ranks split space by a k-d tree over
// the cells' centroids into one convex box per rank and send every cell to each rank whose box its
// bounds meet (a cell crossing a box face is duplicated, never cut). Each rank renders its cells
// with ZSWEEP, every ray counted only inside its box (passes/zsweep/zsweep_part.h), and the
// sub-images are composited in the boxes' visibility order (exact or sepia).
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>

#include <glm/common.hpp>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "datasets/scene_loader.h"
#include "distributed/compositor.h"
#include "distributed/mesh_partition.h"
#include "distributed/rank_renderers.h"
#include "engine/ascii_case.h"
#include "engine/error.h"
#include "engine/memory_budget.h"
#include "passes/zsweep/zsweep_part.h"

namespace vf::dist {
namespace {

// A cell's cost in the frame, in pixels of face projection: its silhouette's pixels (the four
// faces' projected areas cover it twice), and a fixed part for its faces' setup.
constexpr double kCellSetupPixels = 8.0;

double cellCost(const TetMesh& mesh, const Tet& t, const View& view) {
  glm::dvec2 s[4];
  const double w = view.widthPx(), h = view.heightPx();
  for (int k = 0; k < 4; ++k) {
    const glm::dvec3 p(mesh.positions[static_cast<std::size_t>(t[k])]);
    if (!view.parallel() && !(view.depth(p) > 0.0))
      return kCellSetupPixels + w * h;  // around the eye
    s[k] = view.project(p);
  }
  glm::dvec2 lo = glm::min(glm::min(s[0], s[1]), glm::min(s[2], s[3]));
  glm::dvec2 hi = glm::max(glm::max(s[0], s[1]), glm::max(s[2], s[3]));
  lo = glm::max(lo, glm::dvec2(0.0));
  hi = glm::min(hi, glm::dvec2(w, h));
  if (!(hi.x > lo.x && hi.y > lo.y)) return 1.0;  // off the frame: culled
  double faces = 0.0;
  const int corners[4][3] = {{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}};
  for (const auto& f : corners) {
    const glm::dvec2 a = s[f[1]] - s[f[0]], b = s[f[2]] - s[f[0]];
    faces += 0.5 * std::fabs(a.x * b.y - a.y * b.x);
  }
  return kCellSetupPixels + std::min(0.5 * faces, (hi.x - lo.x) * (hi.y - lo.y));
}

// Centroids each rank contributes to the split, in all (each then stands for the cells between
// it and the next): enough for a balanced split at thousands of ranks, a few MB to gather.
constexpr std::size_t kSplitSamples = 1 << 17;

glm::dvec3 centroidOf(const TetMesh& mesh, const Tet& t) {
  glm::dvec3 c(0.0);
  for (const int32_t v : t) c += glm::dvec3(mesh.positions[static_cast<std::size_t>(v)]);
  return 0.25 * c;
}

void cellBounds(const TetMesh& mesh, const Tet& t, glm::dvec3& lo, glm::dvec3& hi) {
  lo = hi = glm::dvec3(mesh.positions[static_cast<std::size_t>(t[0])]);
  for (int k = 1; k < 4; ++k) {
    const glm::dvec3 p(mesh.positions[static_cast<std::size_t>(t[k])]);
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
}

// The cells `cells` of `mesh` with their vertices (first use order) and one field, as a message.
Bytes packCells(const TetMesh& mesh, const std::vector<int32_t>& cells,
                std::vector<int32_t>& remap) {
  std::vector<int32_t> used;
  std::vector<Tet> tets;
  tets.reserve(cells.size());
  for (const int32_t c : cells) {
    Tet t = mesh.tets[static_cast<std::size_t>(c)];
    for (int32_t& v : t) {
      int32_t& slot = remap[static_cast<std::size_t>(v)];
      if (slot < 0) {
        slot = static_cast<int32_t>(used.size());
        used.push_back(v);
      }
      v = slot;
    }
    tets.push_back(t);
  }
  std::vector<glm::vec3> positions;
  std::vector<float> values;
  positions.reserve(used.size());
  values.reserve(used.size());
  for (const int32_t v : used) {
    positions.push_back(mesh.positions[static_cast<std::size_t>(v)]);
    values.push_back(mesh.fields.front().values[static_cast<std::size_t>(v)]);
    remap[static_cast<std::size_t>(v)] = -1;
  }
  ByteWriter w;
  w.putArray(positions.data(), positions.size());
  w.putArray(values.data(), values.size());
  w.putArray(tets.data(), tets.size());
  return w.take();
}

TetMesh unpackCells(const Bytes& message, const std::string& fieldName) {
  ByteReader r(message);
  TetMesh mesh;
  mesh.positions = r.getArray<glm::vec3>();
  mesh.fields.push_back({fieldName, r.getArray<float>()});
  mesh.tets = r.getArray<Tet>();
  return mesh;
}

// The frame's tiles (the options' grid) that meet the rectangle, cut to it.
std::vector<ImageTile> tilesInside(int widthPx, int heightPx, const TileOptions& options,
                                   const ScreenRect& rect) {
  std::vector<ImageTile> tiles;
  for (const ImageTile& grid : frameTileGrid(widthPx, heightPx, options)) {
    const ImageTile t{std::max(grid.x0, rect.x0), std::max(grid.y0, rect.y0),
                      std::min(grid.x1, rect.x1), std::min(grid.y1, rect.y1)};
    if (t.x1 > t.x0 && t.y1 > t.y0) tiles.push_back(t);
  }
  return tiles;
}

// The pixels whose centres' rays may meet the region: the bounding rectangle of its corners'
// projections, one pixel wider; the whole frame when a corner is not in front of the eye.
ScreenRect footprint(const View& view, const Bounds3& region) {
  const int w = view.widthPx(), h = view.heightPx();
  double minX = std::numeric_limits<double>::infinity(), minY = minX, maxX = -minX, maxY = -minX;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 p((c & 1) ? region.hi.x : region.lo.x, (c & 2) ? region.hi.y : region.lo.y,
                       (c & 4) ? region.hi.z : region.lo.z);
    if (!view.parallel() && !(view.depth(p) > 0.0)) return {0, 0, w, h};
    const glm::dvec2 s = view.project(p);
    minX = std::min(minX, s.x);
    minY = std::min(minY, s.y);
    maxX = std::max(maxX, s.x);
    maxY = std::max(maxY, s.y);
  }
  auto clampTo = [](double v, int limit) {
    return static_cast<int>(std::clamp(v, 0.0, static_cast<double>(limit)));
  };
  return {clampTo(std::floor(minX) - 1.0, w), clampTo(std::floor(minY) - 1.0, h),
          clampTo(std::ceil(maxX) + 1.0, w), clampTo(std::ceil(maxY) + 1.0, h)};
}

class MeshDataModeRenderer final : public RankRenderer {
 public:
  MeshDataModeRenderer(int rank, std::shared_ptr<const Renderer> renderer, CellSplit split,
                       Bounds3 region, const RenderOptions& options)
      : rank_(rank),
        renderer_(std::move(renderer)),
        split_(std::move(split)),
        region_(region),
        options_(options),
        compositor_(makeCompositor(options.composite)) {}

  void renderShare(const View& view, RunStats& stats) override {
    order_ = rankOrder(split_, view);
    width_ = view.widthPx();
    height_ = view.heightPx();
    rect_ = renderer_ ? footprint(view, region_) : ScreenRect{};
    image_ = Image();
    if (rect_.empty()) return;
    const std::vector<ImageTile> tiles = tilesInside(width_, height_, options_.tiles, rect_);
    stats.count("rank_tiles", static_cast<std::int64_t>(tiles.size()));
    RunStats frame;
    image_ = renderer_->renderTiles(view, tiles, frame);
    frame.workItemSeconds.clear();
    stats.merge(frame);
  }

  Image assemble(Communicator& comm, RunStats& stats) override {
    const Stopwatch watch;
    CompositeFrame frame;
    frame.widthPx = width_;
    frame.heightPx = height_;
    frame.rankOrder = order_;
    if (!rect_.empty()) {
      layer_.resize(static_cast<std::size_t>(rect_.width()) * rect_.height());
      for (int y = rect_.y0; y < rect_.y1; ++y) {
        std::copy_n(&image_.at(rect_.x0, y), rect_.width(),
                    layer_.begin() + static_cast<std::ptrdiff_t>(y - rect_.y0) * rect_.width());
      }
      const int position =
          static_cast<int>(std::find(order_.begin(), order_.end(), rank_) - order_.begin());
      frame.layers.push_back({position, rect_, layer_.data()});
    }
    Image image = compositor_->composite(comm, frame);
    image_ = Image();
    stats.add("composite", watch.seconds());
    return image;
  }

 private:
  int rank_;
  std::shared_ptr<const Renderer> renderer_;  // null: no cells in this rank's box
  CellSplit split_;
  Bounds3 region_;  // the held cells' bounds inside the box
  RenderOptions options_;
  std::unique_ptr<Compositor> compositor_;
  std::vector<int> order_;
  ScreenRect rect_;
  int width_ = 0, height_ = 0;
  Image image_;
  std::vector<glm::vec4> layer_;
};

// What every rank tells the others about its share before the split.
struct ShareSummary {
  Bounds3 bounds;
  double valueLo = 0.0, valueHi = 0.0;
  std::uint64_t cells = 0;
  std::uint64_t points = 0;
};

}  // namespace

TetMesh loadMeshShare(const Communicator& comm, const Scene& scene, bool builtInScene,
                      const RenderOptions& options) {
  checkOptionsRead(options, DataKind::Mesh);
  TetMesh share;
  const bool partitioned = !builtInScene && lowerExtension(scene.meshPath) == std::string(".pvtu");
  if (partitioned) {
    const PvtuIndex index = readPvtuIndex(scene.meshPath);
    const std::size_t pieces = index.pieces.size();
    const auto ranks = static_cast<std::size_t>(comm.size());
    const auto me = static_cast<std::size_t>(comm.rank());
    std::vector<TetMesh> mine;
    std::size_t fileBytes = 0;
    for (std::size_t p = pieces * me / ranks; p < pieces * (me + 1) / ranks; ++p) {
      std::error_code error;
      const std::uintmax_t size = std::filesystem::file_size(index.pieces[p], error);
      if (!error) fileBytes += static_cast<std::size_t>(size);
      checkMemoryBudget(
          fileBytes, options.maxMemoryBytes,
          "rank " + std::to_string(me) + ": its pieces of " + scene.meshPath.string());
      mine.push_back(readPvtuPiece(index, p));
    }
    share = joinPieces(std::move(mine));
  } else if (comm.rank() == 0) {
    if (builtInScene) {
      share = makeSpxStyleMesh();  // the built-in scene's mesh (datasets/scene_loader.cpp)
    } else {
      std::error_code error;
      const std::uintmax_t size = std::filesystem::file_size(scene.meshPath, error);
      if (!error) {
        checkMemoryBudget(static_cast<std::size_t>(size), options.maxMemoryBytes,
                          scene.meshPath.string());
      }
      share = readMesh(scene.meshPath);
    }
  }
  // Only the field rendered travels and is kept.
  if (!share.fields.empty() || !share.positions.empty()) {
    const ScalarField* chosen = nullptr;
    try {
      chosen = &share.field(scene.field);
    } catch (const DataError& e) {
      throw DataError(scene.sourceName + ": " + e.what());
    }
    ScalarField kept = *chosen;
    share.fields.clear();
    share.fields.push_back(std::move(kept));
  }
  return share;
}

MeshDataModeSetup setUpMeshDataMode(Communicator& comm, TetMesh share, const Scene& scene,
                                    const RenderOptions& options,
                                    const std::function<View(const Bounds3&)>& firstView,
                                    RunStats& setupStats) {
  const int me = comm.rank();
  const int ranks = comm.size();
  const Stopwatch watch;
  MeshDataModeSetup out;

  // Every rank's bounds, value range, counts and centroid samples, to all.
  ShareSummary mine;
  if (!share.positions.empty()) {
    mine.bounds = meshBounds(share);
    const auto [lo, hi] =
        std::minmax_element(share.fields[0].values.begin(), share.fields[0].values.end());
    mine.valueLo = *lo;
    mine.valueHi = *hi;
  }
  mine.cells = share.tets.size();
  mine.points = share.positions.size();
  ByteWriter w;
  w.put(mine);
  w.putString(share.fields.empty() ? std::string() : share.fields[0].name);
  const std::vector<Bytes> all = allGather(comm, w.take());
  Bounds3 whole{glm::dvec3(std::numeric_limits<double>::infinity()),
                glm::dvec3(-std::numeric_limits<double>::infinity())};
  double valueLo = std::numeric_limits<double>::infinity(), valueHi = -valueLo;
  std::uint64_t totalCells = 0;
  std::string fieldName;  // the field's name where any rank has it (ranks without cells do not)
  for (const Bytes& b : all) {
    ByteReader r(b);
    const ShareSummary s = r.get<ShareSummary>();
    const std::string name = r.getString();
    if (fieldName.empty()) fieldName = name;
    totalCells += s.cells;
    if (s.points == 0) continue;
    whole.lo = glm::min(whole.lo, s.bounds.lo);
    whole.hi = glm::max(whole.hi, s.bounds.hi);
    valueLo = std::min(valueLo, s.valueLo);
    valueHi = std::max(valueHi, s.valueHi);
  }

  // Centroid samples weighted by the cells' cost in the first frame's view, to all.
  std::optional<View> view;
  runPhase(comm, "distribute", [&] {
    if (totalCells == 0) {
      throw DataError((scene.meshPath.empty() ? scene.sourceName : scene.meshPath.string()) +
                      ": the mesh has no tetrahedra");
    }
    view.emplace(firstView(whole));
  });
  std::vector<glm::dvec3> samples;
  std::vector<double> sampleWeights;
  const std::size_t stride =
      std::max<std::size_t>(1, share.tets.size() * static_cast<std::size_t>(ranks) / kSplitSamples);
  for (std::size_t c = 0; c < share.tets.size(); c += stride) {
    samples.push_back(centroidOf(share, share.tets[c]));
    const double cells = static_cast<double>(std::min(stride, share.tets.size() - c));
    sampleWeights.push_back(cells * cellCost(share, share.tets[c], *view));
  }
  ByteWriter sw;
  sw.putArray(samples.data(), samples.size());
  sw.putArray(sampleWeights.data(), sampleWeights.size());
  const std::vector<Bytes> allSamples = allGather(comm, sw.take());
  samples.clear();
  sampleWeights.clear();
  for (const Bytes& b : allSamples) {
    ByteReader r(b);
    const std::vector<glm::dvec3> points = r.getArray<glm::dvec3>();
    const std::vector<double> weights = r.getArray<double>();
    samples.insert(samples.end(), points.begin(), points.end());
    sampleWeights.insert(sampleWeights.end(), weights.begin(), weights.end());
  }
  const CellSplit split = splitCells(samples, sampleWeights, ranks);
  samples = {};
  sampleWeights = {};

  // Every cell to each rank whose box its bounds meet; the share is freed before receiving.
  std::vector<Bytes> outgoing(static_cast<std::size_t>(ranks));
  {
    std::vector<std::vector<int32_t>> cellsFor(static_cast<std::size_t>(ranks));
    std::vector<int> touched;
    glm::dvec3 lo, hi;
    for (std::size_t c = 0; c < share.tets.size(); ++c) {
      cellBounds(share, share.tets[c], lo, hi);
      ranksTouching(split, lo, hi, touched);
      for (const int r : touched)
        cellsFor[static_cast<std::size_t>(r)].push_back(static_cast<int32_t>(c));
    }
    std::vector<int32_t> remap(share.positions.size(), -1);
    for (int r = 0; r < ranks; ++r) {
      if (share.fields.empty()) {
        ByteWriter empty;
        empty.putArray(static_cast<const glm::vec3*>(nullptr), 0);
        empty.putArray(static_cast<const float*>(nullptr), 0);
        empty.putArray(static_cast<const Tet*>(nullptr), 0);
        outgoing[static_cast<std::size_t>(r)] = empty.take();
      } else {
        outgoing[static_cast<std::size_t>(r)] =
            packCells(share, cellsFor[static_cast<std::size_t>(r)], remap);
      }
    }
  }
  share = TetMesh();
  for (int r = 0; r < ranks; ++r) {
    if (r != me) comm.send(r, kTagCells, std::move(outgoing[static_cast<std::size_t>(r)]));
  }
  std::vector<TetMesh> received;
  std::int64_t bytesReceived = 0;
  for (int r = 0; r < ranks; ++r) {
    Bytes message =
        r == me ? std::move(outgoing[static_cast<std::size_t>(r)]) : comm.receive(r, kTagCells);
    if (r != me) bytesReceived += static_cast<std::int64_t>(message.size());
    received.push_back(unpackCells(message, fieldName));
  }
  comm.flush();
  outgoing.clear();

  runPhase(comm, "setup", [&] {
    auto part = std::make_shared<TetMesh>(joinPieces(std::move(received)));
    checkMemoryBudget(part->bytes() + estimatedTopologyBytes(part->tetCount(), part->vertexCount()),
                      options.maxMemoryBytes,
                      "rank " + std::to_string(me) + ": its cells and their topology");
    const PartBox& box = split.boxes[static_cast<std::size_t>(me)];
    std::int64_t owned = 0;
    Bounds3 region{glm::dvec3(std::numeric_limits<double>::infinity()),
                   glm::dvec3(-std::numeric_limits<double>::infinity())};
    for (const Tet& t : part->tets) {
      if (rankHolding(split, centroidOf(*part, t)) == me) ++owned;
    }
    if (!part->tets.empty()) {
      const Bounds3 held = meshBounds(*part);
      region.lo = glm::max(held.lo, box.lo);
      region.hi = glm::min(held.hi, box.hi);
    }
    out.cellsOwned = owned;
    out.cellsHeld = static_cast<std::int64_t>(part->tetCount());
    out.bytesReceived = bytesReceived;
    out.totalCells = static_cast<std::int64_t>(totalCells);
    out.shared.bounds = whole;
    out.shared.transferFunction = sceneTransferFunction(scene, valueLo, valueHi, whole);
    setupStats.count("rank_cells_owned", owned);
    setupStats.count("rank_cells_held", out.cellsHeld);
    std::shared_ptr<const Renderer> renderer;
    if (!part->tets.empty()) {
      SceneData data;
      data.topology = std::make_shared<const MeshTopology>(buildTopology(*part));
      data.scalars = &part->fields.front();
      data.mesh = part;
      data.bounds = whole;
      data.transferFunction = out.shared.transferFunction;
      renderer = makeZSweepPartRenderer(data, options, MeshPart{box, whole}, setupStats);
    }
    out.renderer =
        std::make_unique<MeshDataModeRenderer>(me, std::move(renderer), split, region, options);
  });
  setupStats.add("data_distribution", watch.seconds());
  return out;
}

}  // namespace vf::dist
