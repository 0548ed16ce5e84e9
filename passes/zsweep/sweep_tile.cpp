// The sequential ZSWEEP on one tile (paper section 3, step (c); the original ZSWEEP's sweep with
// target-Z early compositing), clipped to the tile. The sweep visits the tile's faces in the
// order of their nearest vertex and, per face:
//  - projects it (rasterize_face.h) into the per-pixel sorted intersection lists
//    (pixel_lists.h);
//  - on reaching the target Z (the farthest vertex of the faces projected so far), walks every
//    pixel touched since the last flush up to the sweep depth (ray_walk.h): no face still to come
//    can put an intersection before it;
// and integrates the walk's segments in batches and composites each under its pixel (here). A
// final pass walks every pixel to the end.
//
// Determinism: the walk only consumes final entries and always takes the first matching one, so
// the sequence of segments composited at a pixel is the same whether compositing runs early or
// once at the end, for any tile grid, index or thread count.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <utility>

#include "engine/stats.h"
#include "passes/zsweep/pixel_lists.h"
#include "passes/zsweep/rasterize_face.h"
#include "passes/zsweep/ray_walk.h"
#include "passes/zsweep/zsweep_types.h"

namespace vf::detail {
namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();

// How many faces ahead in sweep order the sweep prefetches face records.
constexpr std::size_t kPrefetchAhead = 8;

// How many touched pixels ahead a flush prefetches pixel state.
constexpr std::size_t kPrefetchPixelsAhead = 6;

// Live pixel-list entries per tile pixel beyond which the sweep flushes even before reaching the
// target Z (a face spanning the whole depth would otherwise postpone every flush).
constexpr std::size_t kGuardEntriesPerPixel = 16;

// Face projection's sink: each covered pixel's intersection with the face of sweep item `item`
// goes into the pixel's list.
struct InsertIntoList {
  SweepScratch* scratch;
  int32_t item;
  [[gnu::always_inline]] void operator()(int32_t pixel, float depth, float scalar) const {
    insertEntry(*scratch, pixel, PixelEntry{depth, scalar, item});
  }
};

// One tile's sweep: the frame's context, the tile, and the thread's scratch and counters.
class TileSweep {
 public:
  TileSweep(const TileContext& context, const TileRect& tile, SweepScratch& scratch,
            SweepCounters& counters, std::span<glm::vec4> out)
      : ctx_(context),
        setup_(context.setup),
        tile_(tile),
        s_(scratch),
        counters_(counters),
        out_(out),
        vectorSpans_(context.vectorSpans) {}

  void run(std::span<const SweepItem> order) {
    itemCount_ = order.size();
    order_ = order;
    reset();
    float targetZ = -kInfinity;
    std::size_t i = 0;
    while (i < order.size()) {
      const uint32_t key = order[i].key;
      const float sweepZ = setup_.rankDepth[key];
      // Reaching the target Z, or holding more entries than the memory guard allows, makes the
      // touched pixels composite up to the sweep depth; any sweep depth is a valid flush point.
      bool flushed = false;
      if (ctx_.earlyCompositing && !s_.touched.empty() &&
          (sweepZ >= targetZ || s_.live > kGuardEntriesPerPixel * tile_.pixels())) {
        flushTouched(sweepZ);
        flushed = true;
      }
      float farthest = -kInfinity;
      for (; i < order.size() && order[i].key == key; ++i) {
        // Faces come in depth order, scattered in memory: fetch their records ahead.
        if (i + kPrefetchAhead < order.size()) {
          const int32_t ahead = order[i + kPrefetchAhead].face;
          __builtin_prefetch(&setup_.rasters[ahead]);
          __builtin_prefetch(&setup_.rects[ahead]);
          if (static_cast<std::size_t>(ahead) < setup_.faceCount) {
            __builtin_prefetch(&ctx_.topology.faces[ahead]);
            __builtin_prefetch(&ctx_.walk.faceCells[ahead]);
          }
        }
        if (i + kPrefetchAhead / 2 < order.size()) {
          const auto ahead = static_cast<std::size_t>(order[i + kPrefetchAhead / 2].face);
          if (ahead < setup_.faceCount) {
            for (const int32_t v : ctx_.topology.faces[ahead]) {
              __builtin_prefetch(&setup_.screenX[v]);
              __builtin_prefetch(&setup_.screenY[v]);
            }
          }
        }
        const int32_t face = order[i].face;
        project(static_cast<int32_t>(i), face);
        farthest = std::max(farthest, setup_.rasters[face].depthMax);
      }
      // The next target is the farthest vertex of the faces just projected.
      if (flushed || targetZ == -kInfinity) targetZ = farthest;
    }
    notePeak();
    const Stopwatch watch;
    const std::size_t n = tile_.pixels();
    for (std::size_t p = 0; p < n; ++p) {
      walk(static_cast<int32_t>(p), kInfinity);
      if (s_.requestCount >= kBatchSegments) compositeRequests();
    }
    compositeRequests();
    counters_.compositeSeconds += watch.seconds();
  }

 private:
  void reset() {
    const std::size_t n = tile_.pixels();
    if (s_.pixels.size() < n) s_.pixels.resize(n);
    for (std::size_t p = 0; p < n; ++p) {
      PixelList& list = s_.pixels[p];
      list.cell = -1;
      list.lastDepth = list.lastScalar = 0.f;
      list.overflowHead = list.overflowTail = -1;
      list.count = 0;
      list.touched = 0;
    }
    s_.touched.clear();
    s_.requestCount = 0;
    s_.itemCells.resize(itemCount_);
    s_.lengthPerDepth.resize(n);
    std::fill(out_.begin(), out_.end(), glm::vec4(0.f));
    s_.poolUsed = 0;
    s_.freeHead = -1;
    s_.live = 0;
    ctx_.view.lengthsPerDepth(tile_.x0, tile_.y0, tile_.width(), tile_.height(), s_.lengthPerDepth);
    if (ctx_.clipBox != nullptr) clipRays(*ctx_.clipBox);
  }

  // Each pixel's ray inside the box: the depths [near, far) (t along a ray is its view depth).
  // Neighbouring boxes divide at the same plane values, so they get the same depth there.
  void clipRays(const PartBox& box) {
    const std::size_t n = tile_.pixels();
    s_.clipNear.resize(n);
    s_.clipFar.resize(n);
    const int w = tile_.width();
    for (std::size_t p = 0; p < n; ++p) {
      const Ray ray = ctx_.view.pixelRay(tile_.x0 + static_cast<int>(p) % w,
                                         tile_.y0 + static_cast<int>(p) / w);
      constexpr double kUnbounded = std::numeric_limits<double>::infinity();
      double lo = -kUnbounded, hi = kUnbounded;
      for (int a = 0; a < 3; ++a) {
        if (box.lo[a] == -kUnbounded && box.hi[a] == kUnbounded) continue;
        const double o = ray.origin[a], d = ray.direction[a];
        if (d == 0.0) {
          // Parallel to the axis's planes: inside for every depth or for none (half-open).
          if (!(o >= box.lo[a] && o < box.hi[a])) {
            lo = kUnbounded;
            hi = -kUnbounded;
          }
          continue;
        }
        double t0 = (box.lo[a] - o) / d, t1 = (box.hi[a] - o) / d;
        if (d < 0.0) std::swap(t0, t1);
        lo = std::max(lo, t0);
        hi = std::min(hi, t1);
      }
      s_.clipNear[p] = lo;
      s_.clipFar[p] = hi;
    }
  }

  // Projects face `face`, item `item` of the sweep order, into the pixel lists.
  void project(int32_t item, int32_t face) {
    if (static_cast<std::size_t>(face) < setup_.faceCount) {
      s_.itemCells[item] = ctx_.walk.faceCells[face];
    } else {
      s_.itemCells[item] = {setup_.pseudoCell[face - setup_.faceCount], -1};
    }
    const int64_t added = rasterizeFace(setup_, ctx_.topology, face, tile_, vectorSpans_, s_.spans,
                                        InsertIntoList{&s_, item});
    counters_.intersections += added;
    s_.live += static_cast<std::size_t>(added);
  }

  // Walks the pixel's ray through its entries final below finalZ.
  [[gnu::always_inline]] void walk(int32_t pixel, float finalZ) {
    const auto nearSide = [this](int32_t stuckPixel, int32_t item) {
      return nearSideCell(ctx_, tile_, order_, s_, stuckPixel, item);
    };
    if (ctx_.clipBox == nullptr) {
      walkPixel(s_, out_, pixel, finalZ, nearSide, WholeRay{});
    } else {
      walkPixel(s_, out_, pixel, finalZ, nearSide,
                ClippedRay{s_.clipNear.data(), s_.clipFar.data()});
    }
  }

  // Entries only accumulate between flushes, so the peak is seen on entering one.
  void notePeak() {
    counters_.peakEntries = std::max(counters_.peakEntries, static_cast<int64_t>(s_.live));
  }

  void flushTouched(float sweepZ) {
    notePeak();
    const Stopwatch watch;
    const std::size_t touchedCount = s_.touched.size();
    for (std::size_t t = 0; t < touchedCount; ++t) {
      // Touched pixels come in insertion order, scattered over the tile: fetch their state ahead.
      if (t + kPrefetchPixelsAhead < touchedCount) {
        const int32_t ahead = s_.touched[t + kPrefetchPixelsAhead];
        __builtin_prefetch(&s_.pixels[ahead]);
        __builtin_prefetch(reinterpret_cast<const char*>(&s_.pixels[ahead]) + 64);
        __builtin_prefetch(&out_[ahead]);
        __builtin_prefetch(&s_.lengthPerDepth[ahead]);
      }
      const int32_t p = s_.touched[t];
      s_.pixels[p].touched = 0;
      walk(p, sweepZ);
      if (s_.requestCount >= kBatchSegments) compositeRequests();
    }
    compositeRequests();
    s_.touched.clear();
    counters_.compositeSeconds += watch.seconds();
  }

  // Integrates the pending segments and composites each under its pixel, in walk order. A pixel's
  // segments are all requested by one walk, so batch boundaries never reorder them, and
  // the opacity test is the one a segment-by-segment walk would make: the image is the same.
  void compositeRequests() {
    const std::size_t n = s_.requestCount;
    if (n == 0) return;
    if (s_.requestColors.size() < n) s_.requestColors.resize(n);
    ctx_.integrator.integrateBatch(std::span<const SegmentRequest>(s_.requests.data(), n),
                                   s_.requestColors.data());
    std::size_t composited = 0;
    for (std::size_t k = 0; k < n; ++k) {
      glm::vec4& acc = out_[s_.requestPixels[k]];
      // Once opaque, nothing behind changes the pixel (the update would add exact zeros).
      if (acc.a < 1.0f) {
        compositeUnder(acc, s_.requestColors[k]);
        ++composited;
      }
    }
    counters_.segments += static_cast<int64_t>(composited);
    s_.requestCount = 0;
  }

  const TileContext& ctx_;
  const FrameSetup& setup_;
  const TileRect tile_;
  SweepScratch& s_;
  SweepCounters& counters_;
  std::span<glm::vec4> out_;
  std::size_t itemCount_ = 0;
  std::span<const SweepItem> order_;
  const bool vectorSpans_;
};

}  // namespace

void sweepTile(const TileContext& context, const TileRect& tile, std::span<const SweepItem> order,
               SweepScratch& scratch, SweepCounters& counters, std::span<glm::vec4> out) {
  TileSweep(context, tile, scratch, counters, out).run(order);
}

}  // namespace vf::detail
