#pragma once
// The walk of a pixel's ray through its intersection list, which early compositing runs on every
// pixel touched since the last flush (ZSWEEP: "compositing is performed as the target Z plane is
// reached"), and the sweep's final pass on every pixel. Private to passes/zsweep.
//
// The walk is topological: inside cell c the next intersection consumed is the first pending one
// on a face of c (c's exit face), outside the mesh it is the first one on a boundary face (or a
// near-plane pseudo-face). A segment is integrated only between the entry and the exit of one
// cell, so non-convex gaps and disconnected parts stay empty, and intersections that round to one
// depth (rays through shared edges and vertices) cannot lose or double a segment whatever their
// order. The walk only consumes an entry once it is final (depth below the sweep depth, so no
// entry can be inserted before it any more) and always takes the first matching entry of the
// sorted list: the sequence of segments of a pixel is the same whether compositing runs early or
// once at the end, for any tile grid, index or thread count.
//
// The segments found are requested (SweepScratch::requests) for the sweep to integrate and
// composite in batches (sweep_tile.cpp).
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>

#include <glm/vec4.hpp>

#include "passes/zsweep/pixel_lists.h"
#include "passes/zsweep/zsweep_types.h"

namespace vf::detail {

// Segments integrated in one batch: enough to keep the integrator's loop busy, few enough to stay
// in L1 with their results.
inline constexpr std::size_t kBatchSegments = 512;

// Makes room for more segment requests (rarely: a batch fills between pixels, unless one pixel's
// walk requests more).
[[gnu::noinline]] void growRequests(SweepScratch& s);

// The cell of the face of sweep item `item` that the pixel's ray crosses it from (the one on
// the eye's side of its plane), or -1 (outside) when that is no cell, the face is a
// pseudo-face, or the ray runs in its plane.
int32_t nearSideCell(const TileContext& ctx, const TileRect& tile, std::span<const SweepItem> order,
                     const SweepScratch& s, int32_t pixel, int32_t item);

// Whether an entry whose item has `cells` continues the walk from `cell`. Inside a cell: an
// entry on one of its faces (its exit). Outside: a boundary face or a pseudo-face (whose one
// cell makes it look like a boundary face). Outside is cell -1, as is a face's missing cell, so
// matching either slot decides both cases, in whichever slot the missing cell is, without a
// branch: the outcomes are the mesh's data, which the branch predictor cannot learn.
inline bool continuesWalk(const std::array<int32_t, 2>& cells, int32_t cell) {
  return static_cast<int>(cells[0] == cell) | static_cast<int>(cells[1] == cell);
}

// The cell the walk enters through an entry that continues it (`cells` being its item's).
inline int32_t cellBeyond(const std::array<int32_t, 2>& cells, int32_t cell) {
  return cells[0] == cell ? cells[1] : cells[0];
}

// The segment of a cell between depths d0 and d1 (scalars s0, s1) as the integrator's request;
// false when it adds no length. The whole ray:
struct WholeRay {
  [[gnu::always_inline]] bool operator()(int32_t, float d0, float s0, float d1, float s1,
                                         double lengthPerDepth, SegmentRequest& out) const {
    const double length = (static_cast<double>(d1) - static_cast<double>(d0)) * lengthPerDepth;
    out = SegmentRequest{s0, s1, length};
    return length > 0.0;
  }
};

// Only the stretch of each pixel's ray inside a box, [near[pixel], far[pixel]) in depth (a part of
// a mesh split across ranks, zsweep_part.h): a segment wholly inside is the whole ray's, one that
// crosses the box's faces is cut there, its scalars interpolated linearly in depth (as along the
// segment), so that the stretches of neighbouring boxes sum to the segment.
struct ClippedRay {
  const double* near;
  const double* far;
  [[gnu::always_inline]] bool operator()(int32_t pixel, float d0, float s0, float d1, float s1,
                                         double lengthPerDepth, SegmentRequest& out) const {
    const double lo = near[pixel], hi = far[pixel];
    const double front = d0, back = d1;
    if (front >= lo && back <= hi) return WholeRay{}(pixel, d0, s0, d1, s1, lengthPerDepth, out);
    const double a = front > lo ? front : lo;
    const double b = back < hi ? back : hi;
    if (!(b > a)) return false;
    const double span = back - front;
    const double change = static_cast<double>(s1) - static_cast<double>(s0);
    out = SegmentRequest{s0 + change * ((a - front) / span), s0 + change * ((b - front) / span),
                         (b - a) * lengthPerDepth};
    return out.lengthWorld > 0.0;
  }
};

// Walks the pixel's ray through every entry that is final below finalZ: always the first
// pending entry (in (depth, face) order) that continues the walk; out holds the tile's colours so
// far, nearSide(pixel, item) is nearSideCell for a walk that is stuck at the end, and segment
// (WholeRay or ClippedRay) turns a cell's stretch into a request. The walk
// state lives in locals and consumed leading inline entries are only counted (head), so the list is
// compacted and refilled from its overflow once per call rather than once per entry.
template <class NearSide, class Segment>
[[gnu::always_inline]] inline void walkPixel(SweepScratch& s, std::span<const glm::vec4> out,
                                             int32_t pixel, float finalZ, const NearSide& nearSide,
                                             const Segment& segment) {
  PixelList& list = s.pixels[pixel];
  // Nothing pending (most pixels in the final pass): the walk would change nothing.
  if (list.count == 0 && list.overflowHead < 0) return;
  // Opaque before this flush: its segments need not even be integrated.
  const bool opaque = !(out[pixel].a < 1.0f);
  const double lengthPerDepth = s.lengthPerDepth[pixel];
  int32_t cell = list.cell;
  float lastDepth = list.lastDepth, lastScalar = list.lastScalar;
  int head = 0;  // inline entries [0, head) are consumed
  int count = list.count;
  // Consumes entry e, after which the ray is in nextCell.
  std::size_t consumed = 0;
  std::size_t requested = s.requestCount;
  SegmentRequest* requests = s.requests.data();
  int32_t* requestPixels = s.requestPixels.data();
  auto consume = [&](const PixelEntry& e, int32_t nextCell) {
    ++consumed;
    SegmentRequest request;
    if (cell >= 0 &&
        segment(pixel, lastDepth, lastScalar, e.depth, e.scalar, lengthPerDepth, request) &&
        !opaque) {
      if (requested == s.requests.size()) [[unlikely]] {
        growRequests(s);
        requests = s.requests.data();
        requestPixels = s.requestPixels.data();
      }
      requests[requested] = request;
      requestPixels[requested] = pixel;
      ++requested;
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
      const auto& cells = s.itemCells[e.item];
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
      if (continuesWalk(s.itemCells[candidate.item], cell)) {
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
      for (int32_t n = list.overflowHead; n >= 0 && s.pool[n].entry.depth < finalZ;
           n = s.pool[n].next) {
        if (continuesWalk(s.itemCells[s.pool[n].entry.item], cell)) {
          e = s.pool[n].entry;
          removeOverflow(s, list, n);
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
      if (finalZ == std::numeric_limits<float>::infinity() && cell >= 0) {
        const int32_t firstPending =
            head < count ? list.inlineEntries[head].item : s.pool[list.overflowHead].entry.item;
        cell = nearSide(pixel, firstPending);
        continue;
      }
      break;
    }
    consume(e, cellBeyond(s.itemCells[e.item], cell));
  }
  // Every overflow entry stays behind every inline one, and the inline slots are full whenever
  // the overflow is in use (insert relies on both).
  if (head > 0) {
    for (int j = head; j < count; ++j) list.inlineEntries[j - head] = list.inlineEntries[j];
    count -= head;
  }
  while (count < kInlineEntries && list.overflowHead >= 0) {
    const int32_t n = list.overflowHead;
    list.inlineEntries[count++] = s.pool[n].entry;
    removeOverflow(s, list, n);
  }
  s.live -= consumed;
  s.requestCount = requested;
  list.count = static_cast<uint16_t>(count);
  list.cell = cell;
  list.lastDepth = lastDepth;
  list.lastScalar = lastScalar;
}

}  // namespace vf::detail
