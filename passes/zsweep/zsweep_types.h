#pragma once
// Types shared by the ZSWEEP passes (private to passes/zsweep). See README.md for the data flow.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include <glm/vec4.hpp>

#include "engine/camera.h"
#include "engine/image.h"
#include "engine/integrator.h"
#include "engine/mesh.h"
#include "engine/spatial_index.h"
#include "passes/zsweep/zsweep_part.h"

namespace vf::detail {

// Sort key of a vertex: its float view depth in the high word (as an order-preserving unsigned
// integer), its id in the low word, so that keys order by (depth, id) and ties are deterministic.
inline uint64_t vertexSortKey(float depth, int32_t vertex) {
  uint32_t bits = 0;
  std::memcpy(&bits, &depth, sizeof bits);
  bits = (bits & 0x80000000u) ? ~bits : (bits | 0x80000000u);
  return (static_cast<uint64_t>(bits) << 32) | static_cast<uint32_t>(vertex);
}

inline float sortKeyDepth(uint64_t key) {
  uint32_t bits = static_cast<uint32_t>(key >> 32);
  bits = (bits & 0x80000000u) ? (bits & 0x7fffffffu) : ~bits;
  float depth = 0;
  std::memcpy(&depth, &bits, sizeof depth);
  return depth;
}

// Up to four screen points of a polygon that is not simply a face's own three projected
// vertices: faces clipped by the near plane and near-plane cross-sections of cells.
struct ScreenPolygon {
  int count = 0;
  std::array<double, 4> x{};
  std::array<double, 4> y{};
  std::array<float, 4> a{}, b{};  // per point, for edge-on faces only (FaceRaster::edgeOn)
};

// Everything rasterization needs about one projected face (or near-plane pseudo-face).
// Depth and scalar are affine in pixel coordinates relative to the anchor (faceAnchor): for
// perspective views a = 1/depth and b = scalar/depth (perspective-correct), for parallel views
// a = depth, b = scalar.
struct FaceRaster {
  float a0, ax, ay;
  float b0, bx, by;
  float depthMin, depthMax;    // clamp range of the interpolated depth (and the target Z)
  float scalarMin, scalarMax;  // clamp range of the interpolated scalar
  int32_t polygon;             // -1: the face's own vertices; else index into polygons
  int8_t orientation;          // sign of the projected polygon's exact signed area
  // The face's plane contains the view rays it covers (edge-on in 3D, a sliver on screen by
  // rounding): no affine interpolation exists, so a and b are given per point instead (a0, ax,
  // ay and b0, bx, by for the face's own three vertices, else the polygon's a and b) and each
  // pixel takes the middle of the ray's chord through the face (edgeOnChordMiddle).
  int8_t edgeOn;
};

// The pixel centre nearest the middle of a face's pixel bounds: the origin of its interpolation,
// so that the float terms stay small over the pixels it covers. The bounds are pixel indices
// (0 to the image side), so floor is a truncation (std::floor is a call on the baseline x86-64).
inline float anchorOf(float lo, float hi) {
  return static_cast<float>(static_cast<int>(0.5f * (lo + hi))) + 0.5f;
}

// Output of face setup: read-only for every tile of the frame.
struct FrameSetup {
  bool perspective = true;
  double nearDepth = 0;  // effective near depth (> 0 for perspective views)
  int widthPx = 0, heightPx = 0;
  std::size_t faceCount = 0;  // real faces; pseudo-faces have ids faceCount + k

  std::vector<double> vertexDepth;         // per vertex
  std::vector<double> screenX, screenY;    // per vertex (undefined behind the near plane)
  std::vector<uint64_t> vertexKey;         // per vertex: vertexSortKey
  std::vector<uint32_t> vertexRank;        // per vertex: 1 + its place in (depth, id) order
  std::vector<float> rankDepth;            // per rank: the vertex's float depth (rank 0: -inf)
  std::vector<uint64_t> sortedVertexKeys;  // scratch of the rank computation

  // Per face id (real faces first, then pseudo-faces).
  std::vector<ScreenRect> rects;  // pixel index ranges, empty when culled
  std::vector<FaceRaster> rasters;
  std::vector<uint32_t> sweepKey;  // rank of the face's nearest vertex (pseudo-faces: 0)
  std::vector<ScreenPolygon> polygons;
  std::vector<int32_t> pseudoCell;  // the cell of each pseudo-face

  std::size_t totalFaces() const { return rects.size(); }
  std::span<const ScreenRect> realFaceRects() const {
    return std::span<const ScreenRect>(rects.data(), faceCount);
  }
};

// The cells the rays walk through. Cells whose light is negligible (walk_cells.cpp: every pixel
// channel moves by at most a given error, none at all for error 0) are left out of the walk like
// the space outside the mesh: per face, MeshTopology::faceCells with those cells replaced by -1
// and the remaining cell first; a face with none left is not projected at all. A ray then
// crosses such a region as it crosses a gap of a non-convex mesh.
struct WalkCells {
  std::span<const std::array<int32_t, 2>> faceCells;  // per face
  std::span<const uint8_t> leftOut;                   // per cell, 1 when left out; empty: none
  bool cellLeftOut(std::size_t cell) const { return !leftOut.empty() && leftOut[cell] != 0; }
};

// Builds the walk's cells into `faceCells` (left empty, and the topology's used, when no cell is
// left out) and `leftOut`; returns the walk over whichever applies. maxError is the most any
// pixel channel may move along a ray through `bounds` (the mesh's, or the whole mesh's for a part).
WalkCells makeWalkCells(const TetMesh& mesh, const MeshTopology& topology,
                        const std::vector<float>& scalars, const Integrator& integrator,
                        double maxError, const Bounds3& bounds,
                        std::vector<std::array<int32_t, 2>>& faceCells,
                        std::vector<uint8_t>& leftOut);

struct FaceSetupInput {
  const TetMesh& mesh;
  const MeshTopology& topology;
  const std::vector<float>& scalars;
  const View& view;
  const WalkCells& walk;
};

// Face setup as the frame graph's steps (face_setup.cpp); they fill `out`, reusing its storage
// from an earlier frame. Each reads what the steps before it wrote: vertexDepths first (view
// depths, near depth, sort keys); then vertexProjection and vertexRanks, independent of each
// other; faceGeometry (screen bounds, interpolation) after vertexProjection, faceKeys (sweep keys)
// after vertexRanks; nearPlane (clipped faces and pseudo-faces, serial) after both.
class FaceSetup {
 public:
  FaceSetup(const FaceSetupInput& input, FrameSetup& out);
  ~FaceSetup();
  FaceSetup(const FaceSetup&) = delete;
  FaceSetup& operator=(const FaceSetup&) = delete;
  void vertexDepths();
  void vertexProjection();
  void vertexRanks();
  void faceGeometry();
  void faceKeys();
  void nearPlane();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One face in a tile's sweep order.
struct SweepItem {
  uint32_t key;  // FrameSetup::sweepKey
  int32_t face;
};

// Tiles: half-open pixel ranges.
struct TileRect {
  int x0, y0, x1, y1;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  std::size_t pixels() const { return static_cast<std::size_t>(width()) * height(); }
};

// One intersection of a pixel's ray with a face (or pseudo-face). `item` is the face's position
// in the tile's sweep order, which sorts by (key, face id) in every tile alike, so it breaks depth
// ties deterministically and indexes the tile's compact copy of the face's cells.
struct PixelEntry {
  float depth;
  float scalar;
  int32_t item;
};

// Entries beyond a pixel's inline slots, in a per-thread pool: a doubly linked sorted list, so
// that insertions near its end (the common case) walk back from the tail.
struct OverflowEntry {
  PixelEntry entry;
  int32_t prev, next;  // -1 at the ends
};

// A pixel's sweep state and its depth-sorted pending intersections: the first kInlineEntries in
// place (two cache lines, no pointer chasing), the rest in a sorted overflow list, every overflow
// entry after every inline one. The accumulated colour lives in the tile's output buffer.
inline constexpr int kInlineEntries = 8;
struct alignas(64) PixelList {
  int32_t cell;     // the cell the ray is in after the last consumed entry, -1 outside
  float lastDepth;  // depth and scalar of the last consumed entry
  float lastScalar;
  int32_t overflowHead;  // -1 when none
  int32_t overflowTail;
  uint16_t count;    // inline entries in use; kInlineEntries whenever overflow is in use
  uint16_t touched;  // listed in the touched pixels since the last flush
  PixelEntry inlineEntries[kInlineEntries];
};
static_assert(sizeof(PixelList) == 128);

// Per-thread counters of one frame.
struct SweepCounters {
  int64_t facesProjected = 0;
  int64_t intersections = 0;
  int64_t segments = 0;
  int64_t peakEntries = 0;
  double compositeSeconds = 0;
  std::vector<uint8_t> projections;  // per face id: tiles this thread projected it in (saturated)
  void countProjection(std::size_t face, std::size_t faceCount) {
    if (projections.size() < faceCount) projections.resize(faceCount, 0);
    ++facesProjected;
    if (projections[face] < 255) ++projections[face];
  }
};

// A face's row spans [lo[r], hi[r]] in a tile (rasterize_face.h: rowSpans), reused across faces.
struct RowSpanBuffers {
  std::vector<int> lo, hi;
};

// Per-thread scratch reused across tiles and frames (no per-pixel heap allocation).
struct SweepScratch {
  std::vector<int32_t> queried;
  std::vector<SweepItem> sortBuffer;
  std::vector<uint32_t> digitCounts;
  std::vector<PixelList> pixels;
  std::vector<OverflowEntry> pool;
  int32_t freeHead = -1;
  std::size_t poolUsed = 0;  // bump pointer into pool
  std::size_t live = 0;      // entries currently pending in the tile's pixel lists
  std::vector<int32_t> touched;
  RowSpanBuffers spans;  // a face's row spans in the tile (rasterizeFace)
  std::vector<double> lengthPerDepth;
  std::vector<std::array<int32_t, 2>> itemCells;  // cells of each face of the sweep order
  // Segments found by the walk and not yet composited, with their pixels, in walk order: the
  // first requestCount entries (the vectors only grow).
  std::vector<SegmentRequest> requests;
  std::vector<int32_t> requestPixels;
  std::vector<glm::vec4> requestColors;
  std::size_t requestCount = 0;
  // Per tile pixel, with a clip box: the depths [near, far) of its ray inside the box.
  std::vector<double> clipNear, clipFar;
};

// Frame-wide context of the tile passes.
struct TileContext {
  const FrameSetup& setup;
  const TetMesh& mesh;
  const MeshTopology& topology;
  const WalkCells& walk;
  const View& view;
  const SpatialIndex& index;
  const Integrator& integrator;
  bool earlyCompositing;
  bool vectorSpans;        // rows' spans four at a time (AVX2); the same spans as the scalar loop
  const PartBox* clipBox;  // null: every ray whole; else each ray only inside the box
};

// Tile shaft query: the tile's faces in sweep order (by the key of their nearest vertex).
void queryTile(const TileContext& context, const TileRect& tile, SweepScratch& scratch,
               SweepCounters& counters, std::vector<SweepItem>& order);

// The sequential ZSWEEP on one tile; writes the tile's premultiplied RGBA, row by row, to out.
void sweepTile(const TileContext& context, const TileRect& tile, std::span<const SweepItem> order,
               SweepScratch& scratch, SweepCounters& counters, std::span<glm::vec4> out);

// Copies a tile's pixels into the frame.
void writeTile(const TileRect& tile, std::span<const glm::vec4> pixels, Image& image);

// Exact sign of the orientation determinant (bx-ax)(cy-ay) - (by-ay)(cx-ax) for finite doubles.
int exactOrientSign(double ax, double ay, double bx, double by, double cx, double cy);

inline int orientSign(double ax, double ay, double bx, double by, double cx, double cy) {
  // The filter bound is Shewchuk's orient2d error bound (3 + 16 eps) eps, widened tenfold.
  constexpr double kFilter = 3.4e-15;
  const double left = (bx - ax) * (cy - ay);
  const double right = (by - ay) * (cx - ax);
  const double det = left - right;
  const double bound = kFilter * (std::fabs(left) + std::fabs(right));
  if (det > bound) return 1;
  if (-det > bound) return -1;
  return exactOrientSign(ax, ay, bx, by, cx, cy);
}

// Whether the point (cx, cy) is on the inner side of the directed edge a->b of a polygon of the
// given orientation. Points exactly on the edge line are decided as if moved by (e, e^2) for an
// infinitesimal e: every face sharing the edge decides the same way, so a pixel centre on a shared
// edge or vertex is covered exactly once per layer (watertight), with no epsilon.
inline bool insideEdge(double ax, double ay, double bx, double by, double cx, double cy,
                       int orientation) {
  int s = orientSign(ax, ay, bx, by, cx, cy);
  if (s == 0) s = (ay != by) ? (ay > by ? 1 : -1) : (bx > ax ? 1 : (bx < ax ? -1 : 0));
  return s == orientation;
}

// a and b at the middle of the chord along which a ray in the plane of an edge-on face crosses
// it, the ray's screen point being (cx, cy): the chord's ends are where the face's edges pass
// that point along the sliver's direction. Which point of the chord the rounded geometry would
// give is ill-conditioned, but any of them lies within the depths the ray spends in the face's
// two cells, which the walk (never moving a segment start back) then counts once; the mean of
// the vertices, the only other choice without a plane, may lie beyond the ray's exit from them.
// Returns false when the point is beyond the sliver's ends.
inline bool edgeOnChordMiddle(const double* px, const double* py, const float* pa, const float* pb,
                              int count, double cx, double cy, double& a, double& b) {
  double dx = 0, dy = 0, longest = -1;
  for (int k = 0; k < count; ++k) {
    const double ex = px[(k + 1) % count] - px[k], ey = py[(k + 1) % count] - py[k];
    if (ex * ex + ey * ey > longest) {
      longest = ex * ex + ey * ey;
      dx = ex;
      dy = ey;
    }
  }
  double aLo = std::numeric_limits<double>::infinity(), aHi = -aLo, bLo = 0, bHi = 0;
  auto add = [&](double av, double bv) {
    if (av < aLo) {
      aLo = av;
      bLo = bv;
    }
    if (av > aHi) {
      aHi = av;
      bHi = bv;
    }
  };
  for (int k = 0; k < count; ++k) {
    const int n = (k + 1) % count;
    const double u0 = (px[k] - cx) * dx + (py[k] - cy) * dy;
    const double u1 = (px[n] - cx) * dx + (py[n] - cy) * dy;
    if ((u0 > 0 && u1 > 0) || (u0 < 0 && u1 < 0)) continue;
    if (u0 == u1) {
      add(pa[k], pb[k]);
      add(pa[n], pb[n]);
      continue;
    }
    const double t = u0 / (u0 - u1);
    add(pa[k] + t * (static_cast<double>(pa[n]) - pa[k]),
        pb[k] + t * (static_cast<double>(pb[n]) - pb[k]));
  }
  if (!(aLo <= aHi)) return false;
  a = 0.5 * (aLo + aHi);
  b = 0.5 * (bLo + bHi);
  return true;
}

// ceil(y) for |y| < 2^52 through an integer conversion: the baseline x86-64 has no rounding
// instruction, and std::ceil is then a call on the rasterizer's hottest path (once per edge per
// pixel row).
inline double ceilSmall(double y) {
  const double t = static_cast<double>(static_cast<int64_t>(y));  // toward zero
  return t < y ? t + 1.0 : t;
}

// First pixel index i with i + 0.5 >= x (x finite), exactly.
inline double firstCentreAtOrAfter(double x) {
  constexpr double kExactIntegers = 4503599627370496.0;  // 2^52
  double c = std::fabs(x) < kExactIntegers ? ceilSmall(x - 0.5) : std::ceil(x - 0.5);
  if (c - 0.5 >= x) c -= 1.0;
  if (c + 0.5 < x) c += 1.0;
  return c;
}

// floor(y) for |y| < 2^52, as ceilSmall.
inline double floorSmall(double y) {
  const double t = static_cast<double>(static_cast<int64_t>(y));  // toward zero
  return t > y ? t - 1.0 : t;
}

// Last pixel index i with i + 0.5 <= x (x finite), exactly.
inline double lastCentreAtOrBefore(double x) {
  constexpr double kExactIntegers = 4503599627370496.0;  // 2^52
  double c = std::fabs(x) < kExactIntegers ? floorSmall(x - 0.5) : std::floor(x - 0.5);
  if (c + 1.5 <= x) c += 1.0;
  if (c + 0.5 > x) c -= 1.0;
  return c;
}

}  // namespace vf::detail
