#pragma once
// The passes of `--method raycast` (see README.md in this folder); private to passes/raycast and
// its tests.
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "engine/camera.h"
#include "engine/embree.h"
#include "engine/image.h"
#include "engine/integrator.h"
#include "engine/mesh.h"
#include "engine/render_options.h"
#include "engine/renderer.h"

namespace vf::detail {

// What a hit needs of its face, in one place: its cells (MeshTopology::faceCells) and the scalars
// at its vertices (MeshTopology::faces order), so that a hit costs one memory access.
struct FaceRecord {
  std::array<int32_t, 2> cells;
  std::array<float, 3> scalars;
};

// A face whose plane is this close to parallel to the ray (the sine of the angle) holds the ray
// as far as float can tell: the float ray is within ~1e-7 of the double one, and a face in the
// double ray's plane (a ray along a face or an edge) is off by that much. Embree's depth for
// such a face is noise over noise, anywhere along the face, so castTile drops such hits when a
// ray's spans look irregular (see integrateSpans); the cells on both sides are then joined by
// joinCoplanarSpans, whose tolerance (this, over the mesh extent) takes in every face dropped.
inline constexpr double kCoplanarSine = 1e-5;

// View-independent state of the ray caster: the Embree face scene and what the per-pixel work
// reads. Immutable after setup; shared by every frame and thread.
struct RaycastScene {
  std::shared_ptr<const TetMesh> mesh;
  std::shared_ptr<const MeshTopology> topology;
  const float* scalars = nullptr;  // per vertex, points into *mesh
  std::vector<FaceRecord> faceRecords;
  Bounds3 bounds;       // of the mesh vertices
  double extent = 0.0;  // bounds diagonal, the scale of every tolerance
  EmbreeDevice device;
  std::unique_ptr<EmbreeFaceScene> faces;
  std::unique_ptr<Integrator> integrator;
};

// Pass 1 (scene_setup.cpp): builds the face scene and the integrator once per scene. Records
// "raycast_setup" seconds and the Embree scene bytes in setupStats.
std::unique_ptr<RaycastScene> setupRaycastScene(const SceneData& data, BvhQuality bvhQuality,
                                                const IntegratorOptions& integrator,
                                                RunStats& setupStats);

// One ray-face hit in double precision: view depth t along the pixel ray, the scalar there and
// the face's cells (the second is -1 on the boundary).
struct HitPoint {
  double t;
  double scalar;
  std::array<int32_t, 2> cells;
};

// The part of a ray inside one cell: from its first to its last hit on the cell's faces.
struct CellSpan {
  int32_t cell;
  double tFront;
  double tBack;
  double scalarFront;
  double scalarBack;
};

// Cell id -> span index for one ray at a time: an open-addressing table whose entries are
// stamped with the ray they belong to, so starting a new ray costs nothing. Per-thread scratch.
class CellSpanIndex {
 public:
  // Starts a new ray that will touch at most maxCells cells.
  void reset(std::size_t maxCells);
  // The span index stored for cell; a new entry holds -1.
  // The span index stored for cell in the current ray, or -1; unlike slot() it adds no entry.
  int32_t find(int32_t cell) const {
    const std::size_t mask = entries_.size() - 1;
    std::size_t i = (static_cast<uint32_t>(cell) * 2654435769u) >> shift_;
    for (;; i = (i + 1) & mask) {
      const Entry& e = entries_[i];
      if (e.stamp != stamp_) return -1;
      if (e.cell == cell) return e.span;
    }
  }
  int32_t& slot(int32_t cell) {
    // Fibonacci hashing: the top bits of the product spread consecutive ids.
    const std::size_t mask = entries_.size() - 1;
    std::size_t i = (static_cast<uint32_t>(cell) * 2654435769u) >> shift_;
    for (;; i = (i + 1) & mask) {
      Entry& e = entries_[i];
      if (e.stamp != stamp_) {
        e = Entry{stamp_, cell, -1};
        return e.span;
      }
      if (e.cell == cell) return e.span;
    }
  }

 private:
  struct Entry {
    uint32_t stamp;
    int32_t cell;
    int32_t span;
  };
  std::vector<Entry> entries_;
  uint32_t stamp_ = 0;
  int shift_ = 32;
};

// Pass 2a (cell_spans.cpp): turns depth-sorted hits into the spans of the cells they bound, in
// front-to-back order of their fronts. A convex cell meets the ray in one interval whose ends are
// hits on its faces, so each span is the range of its cell's hits: ties at shared edges and
// vertices (several faces at one depth, in any order) and rays lying in a face need no tolerance
// to pair up. Cells hit once (the ray touches an edge, or starts inside) get an empty span,
// dropped later.
void buildCellSpans(std::span<const HitPoint> hits, CellSpanIndex& index,
                    std::vector<CellSpan>& spans);

// Pass 2a' (cell_spans.cpp): a ray lying in the plane of a face F (along a face, or along an
// edge) meets both cells of F in the same segment of F. The float ray is then exactly or nearly
// in that plane, so Embree reports F itself for neither side (it is edge-on) and each end of the
// segment, an edge crossing, on the faces of either side, or both: one cell may get only the
// entry and the other only the exit, and the segment between is lost. Every span of at most
// tieTolerance length therefore joins the cells connected to its cell through faces whose plane
// holds the ray (within planeTolerance over reach, both in world units; the ray is origin + t *
// direction), and all of them get the hull of their hits. Exact for a ray in the plane: a tet
// meets the plane of one of its faces in that face, so each of these cells meets the ray in the
// same segment. Spans of other rays never change. Returns whether any span changed; the spans
// are then re-sorted by their fronts and index no longer matches them.
bool joinCoplanarSpans(const glm::dvec3& origin, const glm::dvec3& direction, const TetMesh& mesh,
                       const MeshTopology& topology, double tieTolerance, double planeTolerance,
                       double reach, const CellSpanIndex& index, std::vector<int32_t>& cells,
                       std::vector<CellSpan>& spans);

// Pass 2b (cell_spans.cpp): when the ray starts inside a cell (camera inside the mesh, or the
// near plane cutting a cell), extends that cell's span to start at the ray's first point. The
// start cell is the one, among the spans beginning at the first two distinct depths, that
// contains the start point and reaches farthest; it is moved to the front. Returns whether one
// was found.
bool extendStartSpan(const glm::dvec3& startPoint, double startT, const TetMesh& mesh,
                     const float* scalars, double tieTolerance, std::vector<CellSpan>& spans);

// Pass 2c (cell_spans.cpp): integrates the spans front to back into premultiplied RGBA, never
// counting a stretch of the ray twice (a ray lying in a face shared by two cells would otherwise
// pass through both). Stops once alpha reaches stopAlpha. lengthPerDepth converts depth to world
// length. Returns the number of segments integrated. When irregular is given it tells whether,
// before the stop, a span was at most tieLength long or began more than tieLength before the
// depth already covered: on a generic ray, spans follow each other end to start, so either is
// the sign of ties (a touched edge) or of a ray in a face's plane (castTile then redoes the ray
// with edge-on faces dropped and coplanar spans joined).
int integrateSpans(std::span<const CellSpan> spans, double startT, double lengthPerDepth,
                   const Integrator& integrator, double stopAlpha, glm::dvec4& rgba,
                   double tieLength = -1.0, bool* irregular = nullptr);

// Per-thread scratch of the tile pass, reused across tiles and frames.
struct RaycastScratch {
  std::vector<std::vector<FaceHit>> faceHits;
  std::vector<HitPoint> hits;
  std::vector<CellSpan> spans;
  std::vector<int32_t> coplanarCells;
  CellSpanIndex spanIndex;
};

// What the tile pass counts, per thread and frame.
struct RaycastCounts {
  int64_t rays = 0;  // rays that reach the mesh box
  int64_t intersections = 0;
  int64_t segments = 0;
};

// Pixels traced together as one packet: square blocks on a lattice fixed to the image, so that a
// pixel's packet (and so its bits) never depends on the tiling.
inline constexpr int kBlockSidePx = 4;
static_assert(kBlockSidePx * kBlockSidePx <= static_cast<int>(EmbreeFaceScene::kMaxPacketRays));

// A pixel rectangle, half open: columns [x0, x1), rows [y0, y1).
struct PixelRect {
  int x0, y0, x1, y1;
};

// Pass 2 (cast_tile.cpp): casts every pixel of one tile and writes it into image (tiles are
// disjoint, so tiles may run concurrently). The tile's corner must lie on the packet lattice
// (multiples of kBlockSidePx). stopAlpha is the early-termination threshold.
void castTile(const RaycastScene& scene, const View& view, PixelRect tile, double stopAlpha,
              Image& image, RaycastScratch& scratch, RaycastCounts& counts);

}  // namespace vf::detail
