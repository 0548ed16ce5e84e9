#pragma once
// The sweep's per-pixel intersection lists (ZSWEEP: "store their z-value, and other auxiliary
// information, in sorted order in a list of intersections for the given pixel"). Private to
// passes/zsweep. A pixel keeps its first kInlineEntries entries in place (PixelList) and the rest
// in a sorted, doubly linked overflow list in the thread's pool; every overflow entry sorts after
// every inline one, and the inline slots are full whenever the overflow is in use.
#include <cstdint>

#include "passes/zsweep/zsweep_types.h"

namespace vf::detail {

// Whether a new entry sorts before a pending one in (depth, item) order. Faces are projected in
// item order, so a new entry's item exceeds every pending one's: depth alone decides (depths
// are never NaN, see emitSpan in rasterize_face.h).
inline bool sortsBefore(const PixelEntry& added, const PixelEntry& pending) {
  return added.depth < pending.depth;
}

inline int32_t allocateNode(SweepScratch& s) {
  if (s.freeHead >= 0) {
    const int32_t n = s.freeHead;
    s.freeHead = s.pool[n].next;
    return n;
  }
  if (s.poolUsed == s.pool.size()) s.pool.emplace_back();
  return static_cast<int32_t>(s.poolUsed++);
}

inline void releaseNode(SweepScratch& s, int32_t n) {
  s.pool[n].next = s.freeHead;
  s.freeHead = n;
}

// Sorted insertion into the overflow list, walking back from its tail (pixel_lists.cpp).
void insertOverflow(SweepScratch& s, PixelList& list, const PixelEntry& e);

inline void pushOverflowFront(SweepScratch& s, PixelList& list, const PixelEntry& e) {
  const int32_t node = allocateNode(s);
  s.pool[node] = OverflowEntry{e, -1, list.overflowHead};
  if (list.overflowHead >= 0) s.pool[list.overflowHead].prev = node;
  list.overflowHead = node;
  if (list.overflowTail < 0) list.overflowTail = node;
}

// Inserts e into the pixel's sorted list, listing the pixel as touched since the last flush.
// (The caller counts the entry in s.live.)
[[gnu::always_inline]] inline void insertEntry(SweepScratch& s, int32_t pixel,
                                               const PixelEntry& e) {
  PixelList& list = s.pixels[pixel];
  if (!list.touched) {
    list.touched = 1;
    s.touched.push_back(pixel);
  }
  int k = list.count;
  if (k == kInlineEntries) {
    if (!sortsBefore(e, list.inlineEntries[k - 1])) {
      insertOverflow(s, list, e);
      return;
    }
    pushOverflowFront(s, list, list.inlineEntries[k - 1]);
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

inline void removeOverflow(SweepScratch& s, PixelList& list, int32_t n) {
  const int32_t prev = s.pool[n].prev, next = s.pool[n].next;
  if (prev >= 0) {
    s.pool[prev].next = next;
  } else {
    list.overflowHead = next;
  }
  if (next >= 0) {
    s.pool[next].prev = prev;
  } else {
    list.overflowTail = prev;
  }
  releaseNode(s, n);
}

}  // namespace vf::detail
