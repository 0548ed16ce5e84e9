// The sequential ZSWEEP on one tile (paper section 3, step (c); the original ZSWEEP's sweep with
// target-Z early compositing), clipped to the tile.
//
// Each pixel keeps a list of its ray's intersections sorted by (depth, face id). The ray's walk
// through the mesh is topological: inside cell c the next intersection consumed is the first
// pending one on a face of c (c's exit face), outside the mesh it is the first one on a boundary
// face (or a near-plane pseudo-face). A segment is integrated only between the entry and the exit
// of one cell, so non-convex gaps and disconnected parts stay empty, and intersections that round
// to one depth (rays through shared edges and vertices) cannot lose or double a segment whatever
// their order. Coverage is exact (see insideEdge), so the set of faces a ray hits is that of a
// ray in general position.
//
// Determinism: the walk only consumes an entry once it is final (depth below the sweep depth, so
// no entry can be inserted before it any more), and it always takes the first matching entry of
// the sorted list. The sequence of segments composited at a pixel is therefore the same whether
// compositing runs early or once at the end, for any tile grid, index or thread count.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <immintrin.h>

#include <glm/geometric.hpp>

#include "engine/stats.h"
#include "passes/zsweep/zsweep_types.h"

namespace vf::detail {
namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();

// Slack on the double-precision crossing abscissa of an edge with a pixel row, relative to the
// magnitudes involved; within it the exact predicate decides (a few thousand ulps: generous).
constexpr double kRootSlack = 1e-12;

// How many faces ahead in sweep order the sweep prefetches face records.
constexpr std::size_t kPrefetchAhead = 8;

// How many touched pixels ahead a flush prefetches pixel state.
constexpr std::size_t kPrefetchPixelsAhead = 6;

// Live pixel-list entries per tile pixel beyond which the sweep flushes even before reaching the
// target Z (a face spanning the whole depth would otherwise postpone every flush).
constexpr std::size_t kGuardEntriesPerPixel = 16;

// Segments integrated in one batch: enough to keep the integrator's loop busy, few enough to stay
// in L1 with their results.
constexpr std::size_t kBatchSegments = 512;

// The first pixel centre at or after x, for x in [-0.5, 2^30) (a row edge's root past the early
// outs, which put it at least half a pixel minus the slack right of 0): floor(x + 0.5) by
// truncation, one conversion instead of firstCentreAtOrAfter's exact rounding. It is one off only
// when x + 0.5 rounds to an integer, x then lying within rounding of the centre it reports or of
// the one before, so the rasterizer's slack test hands the row edge to the exact predicate.
inline int centreNear(double x) {
  return static_cast<int>(x + 0.5);
}

struct Edge {
  double ax, ay, bx, by;
  double slope;  // (bx - ax) / (by - ay), unused for horizontal edges
  // kRootSlack relative to the largest magnitudes of the face's rows; not finite when the rows'
  // crossings are not (never for finite polygons), and then the edge is tested pixel by pixel.
  double slack;
  // 0.5 - slack: a root farther than this from its nearest pixel index lies within the slack of a
  // centre (k + 0.5), where the exact predicate decides.
  double exactBeyond;
  enum Kind { kLower, kUpper, kHorizontal } kind;
};

// Row spans four rows at a time (rowSpans): each lane does what the scalar row loop in rasterize
// does for its row (the root's nearest centre, the slack test, the exact predicate where it
// fails), so the spans are the same whichever computes them. Lanes beyond the polygon's rows are
// computed and ignored.
using RowLanes = double __attribute__((vector_size(32)));
using RowMask = int64_t __attribute__((vector_size(32)));

// The lanes of rowSpans whose root lies within the slack of a centre: the exact predicate moves
// the guess (clamped into the lane's span, as the scalar loop's) to the first pixel inside a lower
// edge, or the last one inside an upper edge. The inside of an edge along a row is one half-line
// (the fill rule keeps it so on the edge itself), so any guess in [lo - 1, hi + 2] ends there.
// A lane already empty stays so whatever this edge does, and its bounds may lie far outside the
// tile (roots of edges extrapolated to rows beyond the polygon's): it keeps its bound.
[[gnu::noinline, gnu::cold]] void exactBounds(const Edge& e, bool lower, int lanes, int o,
                                              const double* cy, const double* lo, const double* hi,
                                              double* bound) {
  for (int r = 0; r < 4; ++r) {
    if (!(lanes & (1 << r))) continue;
    if (lo[r] > hi[r]) {
      bound[r] = lower ? lo[r] : hi[r];
      continue;
    }
    const int l = static_cast<int>(lo[r]), h = static_cast<int>(hi[r]);
    const double y = cy[r];
    int f = static_cast<int>(std::clamp(bound[r], lo[r] - 1.0, hi[r] + 2.0));
    if (lower) {
      while (f > l && insideEdge(e.ax, e.ay, e.bx, e.by, f - 0.5, y, o)) --f;
      while (f <= h && !insideEdge(e.ax, e.ay, e.bx, e.by, f + 0.5, y, o)) ++f;
    } else {
      while (f < h && insideEdge(e.ax, e.ay, e.bx, e.by, f + 1.5, y, o)) ++f;
      while (f >= l && !insideEdge(e.ax, e.ay, e.bx, e.by, f + 0.5, y, o)) --f;
    }
    bound[r] = f;
  }
}

// The lanes of rowSpans' groups whose root lies within the slack of a centre, via exactBounds.
__attribute__((target("avx2,fma"))) inline void exactLanes(const Edge& e, bool lower, int lanes,
                                                           int o, const RowLanes& cy,
                                                           const RowLanes& lo, const RowLanes& hi,
                                                           RowLanes& bound) {
  double cyLanes[4], loLanes[4], hiLanes[4], boundLanes[4];
  std::memcpy(cyLanes, &cy, sizeof cyLanes);
  std::memcpy(loLanes, &lo, sizeof loLanes);
  std::memcpy(hiLanes, &hi, sizeof hiLanes);
  std::memcpy(boundLanes, &bound, sizeof boundLanes);
  exactBounds(e, lower, lanes, o, cyLanes, loLanes, hiLanes, boundLanes);
  std::memcpy(&bound, boundLanes, sizeof bound);
}

// The spans [spanLo[r], spanHi[r]] of rows rowBegin + r < rowEnd, four rows at a time (each
// array holds rowEnd - rowBegin rounded up to a multiple of 4 entries).
__attribute__((target("avx2,fma"))) void rowSpans(const Edge* const* lowerEdges, int lowerCount,
                                                  const Edge* const* upperEdges, int upperCount,
                                                  int rowBegin, int rowEnd, int c0, int c1, int o,
                                                  int* spanLo, int* spanHi) {
  const RowMask magnitude = RowMask{} + 0x7fffffffffffffff;
  const __m256d loMost = _mm256_set1_pd(static_cast<double>(c1) + 1.0);
  const __m256d hiLeast = _mm256_set1_pd(static_cast<double>(c0) - 1.0);
  for (int j = rowBegin; j < rowEnd; j += 4) {
    const RowLanes cy = static_cast<double>(j) + RowLanes{0.5, 1.5, 2.5, 3.5};
    RowLanes lo = static_cast<double>(c0) - RowLanes{};
    RowLanes hi = static_cast<double>(c1) - RowLanes{};
    for (int k = 0; k < lowerCount; ++k) {
      // Inside from the first centre at or after the root: the centre nearest the root.
      const Edge& e = *lowerEdges[k];
      const RowLanes root = e.ax + (cy - e.ay) * e.slope;
      RowLanes bound =
          reinterpret_cast<RowLanes>(_mm256_floor_pd(reinterpret_cast<__m256d>(root + 0.5)));
      const RowLanes distance =
          reinterpret_cast<RowLanes>(reinterpret_cast<RowMask>(root - bound) & magnitude);
      const int exact = _mm256_movemask_pd(reinterpret_cast<__m256d>(distance >= e.exactBeyond));
      if (exact != 0) [[unlikely]]
        exactLanes(e, true, exact, o, cy, lo, hi, bound);
      lo = reinterpret_cast<RowLanes>(
          _mm256_max_pd(reinterpret_cast<__m256d>(lo), reinterpret_cast<__m256d>(bound)));
    }
    for (int k = 0; k < upperCount; ++k) {
      // Inside up to the last centre strictly before the root: the one before the nearest.
      const Edge& e = *upperEdges[k];
      const RowLanes root = e.ax + (cy - e.ay) * e.slope;
      const RowLanes nearest =
          reinterpret_cast<RowLanes>(_mm256_floor_pd(reinterpret_cast<__m256d>(root + 0.5)));
      const RowLanes distance =
          reinterpret_cast<RowLanes>(reinterpret_cast<RowMask>(root - nearest) & magnitude);
      RowLanes bound = nearest - 1.0;
      const int exact = _mm256_movemask_pd(reinterpret_cast<__m256d>(distance >= e.exactBeyond));
      if (exact != 0) [[unlikely]]
        exactLanes(e, false, exact, o, cy, lo, hi, bound);
      hi = reinterpret_cast<RowLanes>(
          _mm256_min_pd(reinterpret_cast<__m256d>(hi), reinterpret_cast<__m256d>(bound)));
    }
    // Roots far beyond the span leave bounds far beyond it: back into int range, still empty.
    const __m256d loInRange = _mm256_min_pd(reinterpret_cast<__m256d>(lo), loMost);
    const __m256d hiInRange = _mm256_max_pd(reinterpret_cast<__m256d>(hi), hiLeast);
    const int r = j - rowBegin;
    _mm_storeu_si128(reinterpret_cast<__m128i*>(spanLo + r), _mm256_cvttpd_epi32(loInRange));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(spanHi + r), _mm256_cvttpd_epi32(hiInRange));
  }
}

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
        rasterize(static_cast<int32_t>(i), face);
        farthest = std::max(farthest, setup_.rasters[face].depthMax);
      }
      // The next target is the farthest vertex of the faces just projected.
      if (flushed || targetZ == -kInfinity) targetZ = farthest;
    }
    notePeak();
    const Stopwatch watch;
    const std::size_t n = tile_.pixels();
    for (std::size_t p = 0; p < n; ++p) {
      advance(static_cast<int32_t>(p), kInfinity);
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
  }

  // Whether a new entry sorts before a pending one in (depth, item) order. Faces are projected in
  // item order, so a new entry's item exceeds every pending one's: depth alone decides (depths
  // are never NaN, see insertSpan).
  static bool sortsBefore(const PixelEntry& added, const PixelEntry& pending) {
    return added.depth < pending.depth;
  }

  int32_t allocateNode() {
    if (s_.freeHead >= 0) {
      const int32_t n = s_.freeHead;
      s_.freeHead = s_.pool[n].next;
      return n;
    }
    if (s_.poolUsed == s_.pool.size()) s_.pool.emplace_back();
    return static_cast<int32_t>(s_.poolUsed++);
  }

  void releaseNode(int32_t n) {
    s_.pool[n].next = s_.freeHead;
    s_.freeHead = n;
  }

  // Sorted insertion into the overflow list, walking back from its tail.
  void insertOverflow(PixelList& list, const PixelEntry& e) {
    const int32_t node = allocateNode();
    OverflowEntry* pool = s_.pool.data();
    int32_t after = list.overflowTail;
    while (after >= 0 && sortsBefore(e, pool[after].entry)) after = pool[after].prev;
    const int32_t before = after >= 0 ? pool[after].next : list.overflowHead;
    pool[node] = OverflowEntry{e, after, before};
    if (after >= 0) {
      pool[after].next = node;
    } else {
      list.overflowHead = node;
    }
    if (before >= 0) {
      pool[before].prev = node;
    } else {
      list.overflowTail = node;
    }
  }

  void pushOverflowFront(PixelList& list, const PixelEntry& e) {
    const int32_t node = allocateNode();
    s_.pool[node] = OverflowEntry{e, -1, list.overflowHead};
    if (list.overflowHead >= 0) s_.pool[list.overflowHead].prev = node;
    list.overflowHead = node;
    if (list.overflowTail < 0) list.overflowTail = node;
  }

  // (The caller counts the entry in s_.live.)
  [[gnu::always_inline]] void insert(int32_t pixel, const PixelEntry& e) {
    PixelList& list = s_.pixels[pixel];
    if (!list.touched) {
      list.touched = 1;
      s_.touched.push_back(pixel);
    }
    int k = list.count;
    if (k == kInlineEntries) {
      if (!sortsBefore(e, list.inlineEntries[k - 1])) {
        insertOverflow(list, e);
        return;
      }
      pushOverflowFront(list, list.inlineEntries[k - 1]);
      --k;
    } else {
      ++list.count;
    }
    while (k > 0 && sortsBefore(e, list.inlineEntries[k - 1])) {
      list.inlineEntries[k] = list.inlineEntries[k - 1];
      --k;
    }
    list.inlineEntries[k] = e;
  }

  void removeOverflow(PixelList& list, int32_t n) {
    const int32_t prev = s_.pool[n].prev, next = s_.pool[n].next;
    if (prev >= 0) {
      s_.pool[prev].next = next;
    } else {
      list.overflowHead = next;
    }
    if (next >= 0) {
      s_.pool[next].prev = prev;
    } else {
      list.overflowTail = prev;
    }
    releaseNode(n);
  }

  // Entries only accumulate between flushes, so the peak is seen on entering one.
  void notePeak() {
    counters_.peakEntries = std::max(counters_.peakEntries, static_cast<int64_t>(s_.live));
  }

  // (Rarely: a batch fills between pixels, unless one pixel's walk requests more.)
  [[gnu::noinline]] void growRequests() {
    const std::size_t size = std::max<std::size_t>(2 * kBatchSegments, 2 * s_.requests.size());
    s_.requests.resize(size);
    s_.requestPixels.resize(size);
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
      advance(p, sweepZ);
      if (s_.requestCount >= kBatchSegments) compositeRequests();
    }
    compositeRequests();
    s_.touched.clear();
    counters_.compositeSeconds += watch.seconds();
  }

  // Integrates the pending segments and composites each under its pixel, in walk order. A pixel's
  // segments are all requested by one advance call, so batch boundaries never reorder them, and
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

  // The cell of the face of sweep item `item` that the pixel's ray crosses it from (the one on
  // the eye's side of its plane), or -1 (outside) when that is no cell, the face is a
  // pseudo-face, or the ray runs in its plane.
  int32_t nearSideCell(int32_t pixel, int32_t item) const {
    if (item < 0) return -1;
    const auto& cells = s_.itemCells[item];
    const int32_t face = order_[item].face;
    if (cells[0] < 0 || static_cast<std::size_t>(face) >= setup_.faceCount) return -1;
    const TriFace& tri = ctx_.topology.faces[face];
    const glm::dvec3 p0(ctx_.mesh.positions[tri[0]]);
    const glm::dvec3 normal = glm::cross(glm::dvec3(ctx_.mesh.positions[tri[1]]) - p0,
                                         glm::dvec3(ctx_.mesh.positions[tri[2]]) - p0);
    const int w = tile_.width();
    const Ray ray = ctx_.view.pixelRay(tile_.x0 + pixel % w, tile_.y0 + pixel / w);
    const double along = glm::dot(normal, ray.direction);
    if (along == 0.0) return -1;
    for (const int32_t cell : cells) {
      if (cell < 0) continue;
      for (const int32_t v : ctx_.mesh.tets[cell]) {
        if (v == tri[0] || v == tri[1] || v == tri[2]) continue;
        const double side = glm::dot(normal, glm::dvec3(ctx_.mesh.positions[v]) - p0);
        // The ray leaves the cell lying against its direction.
        if (side * along < 0.0) return cell;
      }
    }
    return -1;
  }

  // Whether an entry whose item has `cells` continues the walk from `cell`. Inside a cell: an
  // entry on one of its faces (its exit). Outside: a boundary face or a pseudo-face (whose one
  // cell makes it look like a boundary face). Outside is cell -1, as is a face's missing cell, so
  // matching either slot decides both cases, in whichever slot the missing cell is, without a
  // branch: the outcomes are the mesh's data, which the branch predictor cannot learn.
  static bool continuesWalk(const std::array<int32_t, 2>& cells, int32_t cell) {
    return static_cast<int>(cells[0] == cell) | static_cast<int>(cells[1] == cell);
  }

  // The cell the walk enters through an entry that continues it (`cells` being its item's).
  static int32_t cellBeyond(const std::array<int32_t, 2>& cells, int32_t cell) {
    return cells[0] == cell ? cells[1] : cells[0];
  }

  // Walks the pixel's ray through every entry that is final below finalZ: always the first
  // pending entry (in (depth, face) order) that continues the walk. The walk state lives in locals
  // and consumed leading inline entries are only counted (head), so the list is compacted and
  // refilled from its overflow once per call rather than once per entry.
  [[gnu::always_inline]] void advance(int32_t pixel, float finalZ) {
    PixelList& list = s_.pixels[pixel];
    // Nothing pending (most pixels in the final pass): the walk would change nothing.
    if (list.count == 0 && list.overflowHead < 0) return;
    // Opaque before this flush: its segments need not even be integrated.
    const bool opaque = !(out_[pixel].a < 1.0f);
    const double lengthPerDepth = s_.lengthPerDepth[pixel];
    int32_t cell = list.cell;
    float lastDepth = list.lastDepth, lastScalar = list.lastScalar;
    int head = 0;  // inline entries [0, head) are consumed
    int count = list.count;
    // Consumes entry e, after which the ray is in nextCell.
    std::size_t consumed = 0;
    std::size_t requested = s_.requestCount;
    SegmentRequest* requests = s_.requests.data();
    int32_t* requestPixels = s_.requestPixels.data();
    auto consume = [&](const PixelEntry& e, int32_t nextCell) {
      ++consumed;
      if (cell >= 0) {
        const double length =
            (static_cast<double>(e.depth) - static_cast<double>(lastDepth)) * lengthPerDepth;
        if (length > 0.0 && !opaque) {
          if (requested == s_.requests.size()) [[unlikely]] {
            growRequests();
            requests = s_.requests.data();
            requestPixels = s_.requestPixels.data();
          }
          requests[requested] = SegmentRequest{lastScalar, e.scalar, length};
          requestPixels[requested] = pixel;
          ++requested;
        }
      }
      // Inside the mesh the ray's depth never goes back: an entry that sorts behind the last
      // one only by an ill-conditioned depth (rounding at shared edges, or a face whose plane
      // contains the ray) adds no length and does not move the segment start back, so the
      // segments sum to the depth span the walk has reached and nothing is counted twice.
      if (cell < 0 || e.depth > lastDepth) {
        lastDepth = e.depth;
        lastScalar = e.scalar;
      }
      cell = nextCell;
    };
    for (;;) {
      // The common case first, without the search's bookkeeping: the first pending entry is
      // final and continues the walk (what the search below would find first).
      while (head < count) {
        const PixelEntry& e = list.inlineEntries[head];
        const auto& cells = s_.itemCells[e.item];
        const int32_t beyond = cellBeyond(cells, cell);
        if (!(e.depth < finalZ) | !continuesWalk(cells, cell)) break;
        ++head;
        consume(e, beyond);
      }
      if (head == count && list.overflowHead < 0) break;
      PixelEntry e{};
      bool found = false;
      bool exhausted = false;  // reached an entry that is not final yet
      int k = head;
      for (; k < count; ++k) {
        const PixelEntry& candidate = list.inlineEntries[k];
        if (!(candidate.depth < finalZ)) {
          exhausted = true;
          break;
        }
        if (continuesWalk(s_.itemCells[candidate.item], cell)) {
          found = true;
          break;
        }
      }
      if (found) {
        e = list.inlineEntries[k];
        if (k == head) {
          ++head;
        } else {
          for (int j = k + 1; j < count; ++j) list.inlineEntries[j - 1] = list.inlineEntries[j];
          --count;
        }
      } else if (!exhausted) {
        for (int32_t n = list.overflowHead; n >= 0 && s_.pool[n].entry.depth < finalZ;
             n = s_.pool[n].next) {
          if (continuesWalk(s_.itemCells[s_.pool[n].entry.item], cell)) {
            e = s_.pool[n].entry;
            removeOverflow(list, n);
            found = true;
            break;
          }
        }
      }
      if (!found) {
        // Stuck in a cell whose exit was never hit: the start and the faces behind disagree on
        // which side of a face containing the ray it runs (an eye in the plane of interior
        // faces, where rounding decides the side of each face separately), or the input is
        // inconsistent. Once every entry is final, the walk goes on from the cell that the
        // first pending entry's face has on the ray's near side: the ray runs in the closure of
        // both, so its chord and scalars are the same.
        if (finalZ == kInfinity && cell >= 0) {
          const int32_t firstPending =
              head < count ? list.inlineEntries[head].item : s_.pool[list.overflowHead].entry.item;
          cell = nearSideCell(pixel, firstPending);
          continue;
        }
        break;
      }
      consume(e, cellBeyond(s_.itemCells[e.item], cell));
    }
    // Every overflow entry stays behind every inline one, and the inline slots are full whenever
    // the overflow is in use (insert relies on both).
    if (head > 0) {
      for (int j = head; j < count; ++j) list.inlineEntries[j - head] = list.inlineEntries[j];
      count -= head;
    }
    while (count < kInlineEntries && list.overflowHead >= 0) {
      const int32_t n = list.overflowHead;
      list.inlineEntries[count++] = s_.pool[n].entry;
      removeOverflow(list, n);
    }
    s_.live -= consumed;
    s_.requestCount = requested;
    list.count = static_cast<uint16_t>(count);
    list.cell = cell;
    list.lastDepth = lastDepth;
    list.lastScalar = lastScalar;
  }

  // Depth and scalar of the pixels [lo, hi] of a row and their insertion. interpolate(i, a, b)
  // gives a and b (FaceRaster) at pixel i.
  template <class Interpolate>
  [[gnu::always_inline]] void insertSpan(const FaceRaster& r, int32_t item, int32_t rowBase, int lo,
                                         int hi, bool perspective, const Interpolate& interpolate) {
    for (int i = lo; i <= hi; ++i) {
      float depth = 0.f, scalar = 0.f;
      interpolate(i, depth, scalar);
      if (perspective) {
        depth = 1.0f / depth;
        scalar = scalar * depth;
      }
      // Clamped to the face's ranges; NaN (a = 0 on a degenerate face) becomes the minimum.
      depth = depth > r.depthMin ? depth : r.depthMin;
      depth = depth < r.depthMax ? depth : r.depthMax;
      scalar = scalar > r.scalarMin ? scalar : r.scalarMin;
      scalar = scalar < r.scalarMax ? scalar : r.scalarMax;
      insert(rowBase + i, PixelEntry{depth, scalar, item});
    }
  }

  void rasterize(int32_t item, int32_t face) {
    const FaceRaster& r = setup_.rasters[face];
    const ScreenRect& rect = setup_.rects[face];
    if (static_cast<std::size_t>(face) < setup_.faceCount) {
      s_.itemCells[item] = ctx_.walk.faceCells[face];
    } else {
      s_.itemCells[item] = {setup_.pseudoCell[face - setup_.faceCount], -1};
    }

    double px[4], py[4];
    float pa[4] = {r.a0, r.ax, r.ay, 0.f}, pb[4] = {r.b0, r.bx, r.by, 0.f};
    int count = 3;
    if (r.polygon < 0) {
      const TriFace& tri = ctx_.topology.faces[face];
      for (int k = 0; k < 3; ++k) {
        px[k] = setup_.screenX[tri[k]];
        py[k] = setup_.screenY[tri[k]];
      }
    } else {
      const ScreenPolygon& poly = setup_.polygons[r.polygon];
      count = poly.count;
      for (int k = 0; k < count; ++k) {
        px[k] = poly.x[k];
        py[k] = poly.y[k];
        pa[k] = poly.a[k];
        pb[k] = poly.b[k];
      }
    }
    const int o = r.orientation;
    Edge edges[4];
    for (int k = 0; k < count; ++k) {
      Edge& e = edges[k];
      e.ax = px[k];
      e.ay = py[k];
      e.bx = px[(k + 1) % count];
      e.by = py[(k + 1) % count];
      if (e.ay == e.by) {
        e.kind = Edge::kHorizontal;
        e.slope = 0;
      } else {
        e.slope = (e.bx - e.ax) / (e.by - e.ay);
        // Inside means o * orient > 0, and orient grows with x at rate (ay - by).
        e.kind = (o > 0) == (e.ay > e.by) ? Edge::kLower : Edge::kUpper;
      }
    }

    const int c0 = std::max(static_cast<int>(rect.x0), tile_.x0);
    const int c1 = std::min(static_cast<int>(rect.x1), tile_.x1) - 1;
    const int j0 = std::max(static_cast<int>(rect.y0), tile_.y0);
    const int j1 = std::min(static_cast<int>(rect.y1), tile_.y1);
    if (c0 > c1) return;
    const bool perspective = setup_.perspective;
    const int w = tile_.width();
    const float anchorX = anchorOf(rect.x0, rect.x1);
    const float anchorY = anchorOf(rect.y0, rect.y1);
    // Edges sorted by what they do to a row: a horizontal edge keeps the rows on one side of it
    // (decided once here), a lower edge bounds each row's span from the left, an upper edge from
    // the right, and an edge whose crossings are not finite pixel by pixel. A row's span is the
    // intersection of every edge's inside, so the order in which the edges cut it is free.
    int rowBegin = j0, rowEnd = j1;
    const Edge* lowerEdges[4];
    const Edge* upperEdges[4];
    const Edge* pixelEdges[4];
    int lowerCount = 0, upperCount = 0, pixelCount = 0;
    for (int k = 0; k < count; ++k) {
      Edge& e = edges[k];
      if (e.kind == Edge::kHorizontal) {
        // Rows at or below the edge (cy >= ay) see it with the sign of its direction, rows above
        // with the other; a zero-length edge has neither and covers nothing.
        const int sx = e.bx > e.ax ? 1 : (e.bx < e.ax ? -1 : 0);
        if (sx == 0) return;
        const int firstAtOrBelow = static_cast<int>(std::clamp(
            firstCentreAtOrAfter(e.ay), static_cast<double>(j0), static_cast<double>(j1)));
        if (sx == o) {
          rowBegin = std::max(rowBegin, firstAtOrBelow);
        } else {
          rowEnd = std::min(rowEnd, firstAtOrBelow);
        }
        continue;
      }
      // One slack per edge, for its farthest row from its start: a wider zone of exact decisions
      // than each row's own would be, so every decision stays exact.
      const double rowsReach = std::max(std::fabs(j0 + 0.5 - e.ay), std::fabs(j1 - 0.5 - e.ay));
      e.slack = kRootSlack * (1.0 + std::fabs(e.ax) + rowsReach * std::fabs(e.slope));
      e.exactBeyond = 0.5 - e.slack;
      if (!std::isfinite(e.slack)) {
        pixelEdges[pixelCount++] = &e;
      } else if (e.kind == Edge::kLower) {
        lowerEdges[lowerCount++] = &e;
      } else {
        upperEdges[upperCount++] = &e;
      }
    }

    // Depth and scalar of the row's covered pixels [lo, hi] and their insertion. (Locals rather
    // than members: the list stores might alias those, which would be reloaded for every row.)
    const int tileX0 = tile_.x0, tileY0 = tile_.y0;
    int64_t added = 0;
    auto emitRow = [&](int j, int lo, int hi) __attribute__((always_inline)) {
      if (lo > hi) return;
      const double cy = j + 0.5;

      const float dy = static_cast<float>(cy) - anchorY;
      const float rowA = r.a0 + r.ay * dy;
      const float rowB = r.b0 + r.by * dy;
      const int32_t rowBase = (j - tileY0) * w - tileX0;
      added += hi - lo + 1;
      if (!r.edgeOn) {
        insertSpan(r, item, rowBase, lo, hi, perspective, [&](int i, float& a, float& b) {
          const float dx = (static_cast<float>(i) + 0.5f) - anchorX;
          a = rowA + r.ax * dx;
          b = rowB + r.bx * dx;
        });
        return;
      }
      // Edge-on: each pixel takes the middle of its ray's chord through the face.
      insertSpan(r, item, rowBase, lo, hi, perspective, [&](int i, float& a, float& b) {
        double chordA = 0, chordB = 0;
        if (edgeOnChordMiddle(px, py, pa, pb, count, i + 0.5, cy, chordA, chordB)) {
          a = static_cast<float>(chordA);
          b = static_cast<float>(chordB);
        } else {
          a = b = 0.f;
          for (int v = 0; v < count; ++v) {
            a += pa[v] / static_cast<float>(count);
            b += pb[v] / static_cast<float>(count);
          }
        }
      });
    };
    if (vectorSpans_ && pixelCount == 0 && rowBegin < rowEnd) {
      const std::size_t rows = static_cast<std::size_t>(rowEnd - rowBegin);
      if (s_.spanLo.size() < rows + 4) {
        s_.spanLo.resize(rows + 4);
        s_.spanHi.resize(rows + 4);
      }
      const int* spanLo = s_.spanLo.data();
      const int* spanHi = s_.spanHi.data();
      rowSpans(lowerEdges, lowerCount, upperEdges, upperCount, rowBegin, rowEnd, c0, c1, o,
               s_.spanLo.data(), s_.spanHi.data());
      for (int j = rowBegin; j < rowEnd; ++j)
        emitRow(j, spanLo[j - rowBegin], spanHi[j - rowBegin]);
      countAdded(added);
      return;
    }
    for (int j = rowBegin; j < rowEnd; ++j) {
      const double cy = j + 0.5;
      int lo = c0, hi = c1;
      for (int k = 0; k < lowerCount && lo <= hi; ++k) {
        // Inside from the first centre at or after the root.
        const Edge& e = *lowerEdges[k];
        const double root = e.ax + (cy - e.ay) * e.slope;
        if (lo + 0.5 > root + e.slack) continue;
        if (hi + 0.5 < root - e.slack) {
          lo = hi + 1;
          break;
        }
        int first = centreNear(std::clamp(root, lo - 1.0, hi + 2.0));
        // Within the slack of the centre first or of the one before: decided exactly.
        if (std::fabs(root - first) >= e.exactBeyond) {
          while (first > lo && insideEdge(e.ax, e.ay, e.bx, e.by, first - 0.5, cy, o)) --first;
          while (first <= hi && !insideEdge(e.ax, e.ay, e.bx, e.by, first + 0.5, cy, o)) ++first;
        }
        lo = std::max(lo, first);
      }
      for (int k = 0; k < upperCount && lo <= hi; ++k) {
        // Inside up to the last centre strictly before the root.
        const Edge& e = *upperEdges[k];
        const double root = e.ax + (cy - e.ay) * e.slope;
        if (hi + 0.5 < root - e.slack) continue;
        if (lo + 0.5 > root + e.slack) {
          hi = lo - 1;
          break;
        }
        int last = centreNear(std::clamp(root, lo - 1.0, hi + 2.0)) - 1;
        if (std::fabs(root - (last + 1)) >= e.exactBeyond) {
          while (last < hi && insideEdge(e.ax, e.ay, e.bx, e.by, last + 1.5, cy, o)) ++last;
          while (last >= lo && !insideEdge(e.ax, e.ay, e.bx, e.by, last + 0.5, cy, o)) --last;
        }
        hi = std::min(hi, last);
      }
      for (int k = 0; k < pixelCount; ++k) {
        const Edge& e = *pixelEdges[k];
        while (lo <= hi && !insideEdge(e.ax, e.ay, e.bx, e.by, lo + 0.5, cy, o)) ++lo;
        while (hi >= lo && !insideEdge(e.ax, e.ay, e.bx, e.by, hi + 0.5, cy, o)) --hi;
      }
      emitRow(j, lo, hi);
    }
    countAdded(added);
  }

  void countAdded(int64_t added) {
    counters_.intersections += added;
    s_.live += static_cast<std::size_t>(added);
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
