// The sorted overflow of a pixel's intersection list (pixel_lists.h): out of line, since most
// insertions go to the inline slots.
#include "passes/zsweep/pixel_lists.h"

namespace vf::detail {

void insertOverflow(SweepScratch& s, PixelList& list, const PixelEntry& e) {
  const int32_t node = allocateNode(s);
  OverflowEntry* pool = s.pool.data();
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

}  // namespace vf::detail
