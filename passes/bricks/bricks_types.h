#pragma once
// Private types of the bricks method, shared by its passes (one file each, see README.md) and by
// the tests and benchmarks that check the passes one at a time.
//
// Geometry: voxel (i, j, k) is the point origin + (i, j, k) * spacing; the volume is the box from
// the first voxel to the last. A brick is the box between two planes of the voxel lattice along
// each axis. Along a ray every brick owns the half-open interval [tEnter, tExit) of view depth
// (axis slabs are half-open in the direction of travel), so the bricks of a grid partition the
// volume's interval of every ray exactly, in floating point too: the t of a plane is computed by
// one expression from the plane's coordinate, and that expression is monotone.
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "engine/camera.h"
#include "engine/image.h"
#include "engine/render_options.h"
#include "engine/stats.h"
#include "engine/transfer_function.h"
#include "engine/volume.h"

namespace vf::detail {

// Half-open pixel rectangle [x0, x1) x [y0, y1).
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

// One brick: its region of the voxel lattice and its own copy of the voxels it may sample.
struct Brick {
  glm::ivec3 cell{0};  // position in the brick grid
  glm::ivec3 lo{0};    // region [lo, hi] in voxel coordinates (lattice planes)
  glm::ivec3 hi{0};
  glm::ivec3 dataLo{0};  // voxels held: dataLo .. dataLo + dataDims - 1 (volume indices)
  glm::ivec3 dataDims{0};
  std::vector<float> voxels;  // x fastest; non-finite values are kept (they sample transparent)
  // Range of the finite voxels held, widened by a few ulps so that a trilinear value rounded just
  // outside it still counts as inside; lo > hi when no held voxel is finite.
  float minValue = 1.0f;
  float maxValue = 0.0f;
};

// The bricks of a volume, x fastest. With the halo a brick holds one voxel beyond its region on
// every side (clipped to the volume), so that trilinear sampling anywhere in the region (and a
// rounding error beyond it) reads the same voxels as the unbricked volume. Without it (a debug
// switch) a brick holds only the voxels it owns, [lo, hi) per axis ([lo, hi] for the last brick),
// and samples in the cells between bricks clamp: the seam the halo exists to remove.
struct BrickGrid {
  glm::ivec3 dims{0};
  glm::dvec3 origin{0.0};
  glm::dvec3 spacing{1.0};
  glm::ivec3 counts{1};                  // bricks per axis after clamping to the cell count
  std::array<std::vector<int>, 3> cuts;  // voxel index of each brick plane, counts + 1 per axis
  std::array<std::vector<double>, 3> planes;  // world coordinate of each brick plane
  bool halo = true;
  bool emptyBox = false;  // some axis has fewer than 2 voxels: zero thickness, renders transparent
  std::vector<Brick> bricks;

  int index(const glm::ivec3& c) const { return c.x + counts.x * (c.y + counts.y * c.z); }
};

// brick_setup.cpp. Bricks by count per axis; a count above the number of cells along an axis
// (dims - 1) is clamped to it (at least 1). Throws DataError for an inconsistent volume (voxel
// count, non-positive spacing) and UsageError for a count < 1.
BrickGrid buildBricks(const Volume& volume, glm::ivec3 counts, bool halo);
// The two steps of buildBricks, for a volume held in parts (one per rank). layoutBricks: the grid
// of the volume's geometry (dims, spacing, origin; its voxels are not read), every brick's region
// and the voxels it will hold, no voxels yet. fillBricks: copies into each brick with wanted[i]
// (every brick when wanted is null) its voxels and value range from `part`, which holds the
// volume's voxels [partLo, partLo + part.dims) and must hold every voxel those bricks hold; the
// other bricks stay without voxels and with an empty range. Throws as buildBricks.
BrickGrid layoutBricks(const Volume& geometry, glm::ivec3 counts, bool halo);
void fillBricks(BrickGrid& grid, const Volume& part, glm::ivec3 partLo,
                const std::vector<char>* wanted);

// visibility_order.cpp. Every brick index once, front to back for this view: a brick that any ray
// meets before another comes first. Perspective and parallel, eye inside the grid too.
std::vector<int> visibilityOrder(const BrickGrid& grid, const View& view);
// The sort key: for each axis, the number of brick slabs between the brick and the eye's slab
// (for parallel views: from the slab the view direction enters first); summed over the axes.
// A brick that occludes another has a strictly smaller key.
int visibilityKey(const BrickGrid& grid, const View& view, const glm::ivec3& cell);

// A piecewise-linear RGBA transfer function in float for the inner loop: the color and opacity of
// a TransferFunction merged on their common breakpoints, stored by segment (structure of arrays,
// padded to at least kPermuteSegments entries so that a vector kernel can look segments up in
// registers), with a uniform bin table to find the segment of a scalar.
struct FloatTransfer {
  static constexpr int kPermuteSegments = 8;

  FloatTransfer() = default;
  explicit FloatTransfer(const TransferFunction& tf);

  // The segment holding s (clamped to [lo, hi]): starts[seg] <= s < starts[seg + 1], the last
  // segment for s == hi.
  int segmentOf(float s) const {
    int bin = static_cast<int>((s - lo) * binScale);
    bin = bin < 0 ? 0 : (bin >= binCount ? binCount - 1 : bin);
    int seg = bins[static_cast<std::size_t>(bin)];
    while (seg + 1 < segments && s >= starts[static_cast<std::size_t>(seg) + 1]) ++seg;
    while (seg > 0 && s < starts[static_cast<std::size_t>(seg)]) --seg;
    return seg;
  }

  // Returns (r, g, b, opacity) at s, opacity clamped to [0, 1]; premultiplication is the caller's.
  glm::vec4 rgba(float s) const {
    s = s < lo ? lo : (s > hi ? hi : s);
    const std::size_t i = static_cast<std::size_t>(segmentOf(s));
    const float ds = s - starts[i];
    const float a = baseA[i] + ds * slopeA[i];
    return {baseR[i] + ds * slopeR[i], baseG[i] + ds * slopeG[i], baseB[i] + ds * slopeB[i],
            a > 0.0f ? (a < 1.0f ? a : 1.0f) : 0.0f};
  }

  float lo = 0.0f, hi = 0.0f, binScale = 0.0f;
  int binCount = 1;
  int segments = 1;
  std::vector<int> bins;      // a segment at or before each bin's start
  std::vector<float> starts;  // segments + 1 entries (the last is hi), then +inf padding
  std::vector<float> baseR, baseG, baseB, baseA;      // value at each segment start
  std::vector<float> slopeR, slopeG, slopeB, slopeA;  // change per unit scalar
};

// Trilinear sampling of one brick's voxels, indices clamped to the voxels the brick holds.
struct BrickSampler {
  const float* voxels;
  int lo[3];
  int lastBase[3];  // largest lower-corner index along each axis
  int nx, nxy;
  int sx, sy, sz;  // neighbour strides (0 along an axis one voxel thick)

  explicit BrickSampler(const Brick& b) : voxels(b.voxels.data()) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = b.dataLo[a];
      lastBase[a] = b.dataLo[a] + (b.dataDims[a] > 2 ? b.dataDims[a] - 2 : 0);
    }
    nx = b.dataDims.x;
    nxy = b.dataDims.x * b.dataDims.y;
    sx = b.dataDims.x > 1 ? 1 : 0;
    sy = b.dataDims.y > 1 ? nx : 0;
    sz = b.dataDims.z > 1 ? nxy : 0;
  }

  float sample(float ux, float uy, float uz) const {
    // Truncation equals floor here: a negative u only occurs within rounding of 0 and is clamped.
    int ix = static_cast<int>(ux);
    int iy = static_cast<int>(uy);
    int iz = static_cast<int>(uz);
    ix = ix < lo[0] ? lo[0] : (ix > lastBase[0] ? lastBase[0] : ix);
    iy = iy < lo[1] ? lo[1] : (iy > lastBase[1] ? lastBase[1] : iy);
    iz = iz < lo[2] ? lo[2] : (iz > lastBase[2] ? lastBase[2] : iz);
    float fx = ux - static_cast<float>(ix);
    float fy = uy - static_cast<float>(iy);
    float fz = uz - static_cast<float>(iz);
    fx = fx < 0.0f ? 0.0f : (fx > 1.0f ? 1.0f : fx);
    fy = fy < 0.0f ? 0.0f : (fy > 1.0f ? 1.0f : fy);
    fz = fz < 0.0f ? 0.0f : (fz > 1.0f ? 1.0f : fz);
    const float* p = voxels + (ix - lo[0]) + nx * (iy - lo[1]) + nxy * (iz - lo[2]);
    const float c00 = p[0] + fx * (p[sx] - p[0]);
    const float c10 = p[sy] + fx * (p[sy + sx] - p[sy]);
    const float c01 = p[sz] + fx * (p[sz + sx] - p[sz]);
    const float c11 = p[sz + sy] + fx * (p[sz + sy + sx] - p[sz + sy]);
    const float c0 = c00 + fy * (c10 - c00);
    const float c1 = c01 + fy * (c11 - c01);
    return c0 + fz * (c1 - c0);
  }
};

// View-independent state of the method (brick setup, transfer function, step).
struct BricksSetup {
  BrickGrid grid;
  FloatTransfer transfer;
  std::vector<char> empty;       // per brick: the transfer function maps its range to opacity 0
  double stepWorld = 1.0;        // sample spacing along every ray, world units
  float opacityExponent = 1.0f;  // stepWorld / unit_distance (structured opacity correction)
  // Use the AVX2 kernel when the CPU has AVX2 and FMA; false forces the portable kernel (tests
  // run both). Every pixel of a frame goes through the same kernel, so bricking stays exact.
  bool vectorKernel = true;
};

// brick_setup.cpp. Throws DataError / UsageError as buildBricks.
BricksSetup makeBricksSetup(const Volume& volume, const TransferFunction& tf,
                            const BrickOptions& options);
// The same for a grid already built (layoutBricks + fillBricks); a brick without voxels is empty.
BricksSetup makeBricksSetup(BrickGrid grid, const TransferFunction& tf,
                            const BrickOptions& options);
// Bytes the setup holds: every brick's voxels (with halos), the per-brick flags and the float
// transfer tables.
std::size_t bricksSetupBytes(const BricksSetup& setup);

// One ray's sample lattice, a function of the pixel only (never of the bricking): samples at
// t_k = t0 + k * dt for k = 0 .. count - 1 (the t_k < t1), where [t0, t1) is the ray's interval in
// the whole volume (clipped to t >= nearDepth) and dt = stepWorld / |direction|. Sample k stands
// for the segment [t_k, min(t_k + dt, t1)): every segment is a full step except the last, whose
// opacity correction uses its true length (lastFraction of a step), so the segments tile the
// ray's interval exactly and a homogeneous slab of length L gets exactly 1 - (1 - a)^(L / d).
// Voxel coordinates of sample k are uBase + k * du, evaluated in float by every brick alike.
struct RayLattice {
  Ray ray;
  double t0 = 0.0, t1 = 0.0, dt = 1.0;
  std::int64_t count = 0;
  float lastFraction = 1.0f;  // (t1 - t_{count-1}) / dt, in (0, 1]
  glm::vec3 uBase{0.0f};
  glm::vec3 du{0.0f};
};

// cast_brick.cpp. False when the ray misses the volume (or meets it in an empty interval).
bool rayLattice(const BrickGrid& grid, const View& view, double stepWorld, int column, int row,
                RayLattice& out);
// The ray's sample range [kBegin, kEnd) inside one brick.
void brickSampleRange(const BrickGrid& grid, const Brick& brick, const View& view,
                      const RayLattice& lattice, std::int64_t& kBegin, std::int64_t& kEnd);
// Pixels whose centre ray can meet the brick (a conservative superset; clipped to the image).
PixelRect brickFootprint(const BrickGrid& grid, const Brick& brick, const View& view);

// A brick's premultiplied RGBA image over its footprint.
struct SubImage {
  int brick = -1;
  PixelRect rect;
  std::unique_ptr<glm::vec4[]> pixels;  // rect.width() x rect.height(), row-major
  const glm::vec4* row(int y) const {
    return pixels.get() + static_cast<std::size_t>(y - rect.y0) * rect.width();
  }
  glm::vec4* row(int y) {
    return pixels.get() + static_cast<std::size_t>(y - rect.y0) * rect.width();
  }
};

// Up to kPacketRays rays of one brick, set up for the marching kernels: lane i marches samples
// [kBegin[i], kEnd[i]) of its lattice; sample kLast[i] (the ray's last) uses lastExponent[i].
inline constexpr int kPacketRays = 8;
struct RayPacket {
  alignas(32) float ubx[kPacketRays], uby[kPacketRays], ubz[kPacketRays];
  alignas(32) float dux[kPacketRays], duy[kPacketRays], duz[kPacketRays];
  alignas(32) std::int32_t kBegin[kPacketRays], kEnd[kPacketRays], kLast[kPacketRays];
  alignas(32) float lastExponent[kPacketRays];
  alignas(32) float r[kPacketRays], g[kPacketRays], b[kPacketRays], a[kPacketRays];  // results
  std::int64_t taken = 0;  // samples evaluated (fewer than the ranges hold once lanes saturate)
};

// 1 - (1 - a)^e for a in [0, 1] and e > 0, without pow: log2 through atanh, exp2 through expm1,
// both as polynomials, the small-a branch computed from a itself so that thin samples keep their
// relative precision (at most 4.5e-7 relative error over a in [1e-8, 1], e in [1e-3, 50]).
float correctedAlpha(float a, float e);

// cast_brick.cpp: the portable kernel. march_avx2.cpp: the AVX2 kernel (same contract, compiled
// for AVX2 + FMA and called only when the CPU has them). Both march every lane front to back and
// stop a lane once its alpha reaches 1 (nothing more can show through).
void marchPacketPortable(const BrickSampler& sampler, const FloatTransfer& tf, float exponent,
                         RayPacket& packet);
void marchPacketAvx2(const BrickSampler& sampler, const FloatTransfer& tf, float exponent,
                     RayPacket& packet);
bool cpuHasAvx2Fma();

// cast_brick.cpp. Casts the rows [y0, y1) of sub's footprint; returns the samples evaluated.
std::int64_t castBrickRows(const BricksSetup& setup, const View& view, SubImage& sub, int y0,
                           int y1);

// cast_brick.cpp. The sub-images of the bricks in `order` that can show, in that order, their
// pixels allocated but not cast: bricks marked empty are skipped when skipEmpty, and bricks
// without footprint left out. Counts "bricks_cast" and "bricks_skipped" into stats. With clips
// (disjoint rectangles), a brick gets one sub-image per clip its footprint meets, holding only
// the footprint inside the clip; cast, its pixels are those of the unclipped sub-image.
std::vector<SubImage> allocateSubImages(const BricksSetup& setup, const View& view,
                                        const std::vector<int>& order, bool skipEmpty,
                                        RunStats& stats,
                                        const std::vector<PixelRect>* clips = nullptr);

// cast_brick.cpp. The brick casting pass on its own: allocates and casts the sub-image of every
// brick in `order` (skipping bricks marked empty when skipEmpty), in parallel over bands of
// footprint rows. Returns the sub-images in `order`. Adds "brick_casting" time and "samples" etc.
// to stats.
std::vector<SubImage> castBricks(const BricksSetup& setup, const View& view,
                                 const std::vector<int>& order, bool skipEmpty, RunStats& stats,
                                 const std::vector<PixelRect>* clips = nullptr);

// The associative premultiplied over: front over back (Porter-Duff; Sepia-2 section 3.2).
inline glm::vec4 over(const glm::vec4& front, const glm::vec4& back) {
  return front + (1.0f - front.a) * back;
}

// Rows per strip of the blending passes: a strip of a 1024-pixel frame is 128 KiB, so a strip and
// the sub-image rows it meets stay in the L2 cache while a stage works on them.
inline constexpr int kStripRows = 8;

// blend_pipeline.cpp. One pipeline stage on one strip: composites the rows [y0, y1) of sub under
// the same rows of frame.
void blendUnder(const SubImage& sub, int y0, int y1, Image& frame);

// blend_pipeline.cpp. Strips of the frame flow through one serial stage per sub-image, in the
// given (front-to-back) order; each stage composites its sub-image under the strip.
Image blendPipeline(const std::vector<const SubImage*>& ordered, int widthPx, int heightPx,
                    RunStats* stats);
// blend_tree.cpp. The same composite as a balanced tree of overs in the same order, parallel
// over strips.
Image blendTree(const std::vector<const SubImage*>& ordered, int widthPx, int heightPx,
                RunStats* stats);

// bricks_method.cpp. One frame. Pipeline: one graph in which the sub-images' rows are cast strip
// by strip and each strip blends a sub-image as soon as it and every sub-image in front of it in
// that strip are cast; the same image, bit for bit, as castBricks followed by blendPipeline.
// Tree: castBricks, then blendTree. With clips, only the pixels inside them are cast and blended
// (allocateSubImages), the others stay transparent; with the pipeline schedule those pixels are
// bit for bit the whole frame's.
Image renderBricksFrame(const BricksSetup& setup, const View& view, BlendSchedule schedule,
                        RunStats& stats, const std::vector<PixelRect>* clips = nullptr);

}  // namespace vf::detail
