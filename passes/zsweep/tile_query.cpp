// Tile shaft query (paper section 3, "finding the leaves of the octree which project inside the
// particular tile"): the spatial index returns a superset of the faces reaching the tile; faces
// culled by face setup or whose pixel bounds miss the tile are dropped, and the rest are put in
// sweep order.
//
// The sweep visits the tile's vertices by (depth, id) and projects, at each vertex, the faces of
// its use set not projected yet. A face is therefore projected at its nearest vertex, the first of
// its three in that order, so sorting the tile's faces by the key of that vertex (face setup's
// sweepKey) yields exactly that projection order without scanning use sets per tile.
#include <algorithm>

#include "passes/zsweep/zsweep_types.h"

namespace vf::detail {
namespace {

bool overlaps(const ScreenRect& a, const TileRect& t) {
  return a.x0 < static_cast<float>(t.x1) && static_cast<float>(t.x0) < a.x1 &&
         a.y0 < static_cast<float>(t.y1) && static_cast<float>(t.y0) < a.y1;
}

// Stable LSD radix sort by key (vertex ranks <= maxKey), 11 bits a pass: ties keep the input's
// ascending face order, so the result is ordered by (key, face).
void sortByKey(std::vector<SweepItem>& items, std::size_t maxKey, SweepScratch& scratch) {
  constexpr int kDigitBits = 11;
  constexpr uint32_t kBuckets = 1u << kDigitBits;
  if (items.size() < 64) {
    std::stable_sort(items.begin(), items.end(),
                     [](const SweepItem& a, const SweepItem& b) { return a.key < b.key; });
    return;
  }
  scratch.sortBuffer.resize(items.size());
  scratch.digitCounts.resize(kBuckets);
  std::vector<SweepItem>* from = &items;
  std::vector<SweepItem>* to = &scratch.sortBuffer;
  for (int shift = 0; shift < 32 && (maxKey >> shift) != 0; shift += kDigitBits) {
    std::fill(scratch.digitCounts.begin(), scratch.digitCounts.end(), 0u);
    for (const SweepItem& item : *from) ++scratch.digitCounts[(item.key >> shift) & (kBuckets - 1)];
    uint32_t sum = 0;
    for (uint32_t& c : scratch.digitCounts) {
      const uint32_t n = c;
      c = sum;
      sum += n;
    }
    for (const SweepItem& item : *from) {
      (*to)[scratch.digitCounts[(item.key >> shift) & (kBuckets - 1)]++] = item;
    }
    std::swap(from, to);
  }
  if (from != &items) items.swap(*from);
}

}  // namespace

void queryTile(const TileContext& context, const TileRect& tile, SweepScratch& scratch,
               SweepCounters& counters, std::vector<SweepItem>& order) {
  const FrameSetup& setup = context.setup;
  const ScreenRect tileRect{static_cast<float>(tile.x0), static_cast<float>(tile.y0),
                            static_cast<float>(tile.x1), static_cast<float>(tile.y1)};
  scratch.queried.clear();
  context.index.query(ShaftQuery{context.view, tileRect, setup.realFaceRects()}, scratch.queried);
  order.clear();
  for (const int32_t f : scratch.queried) {
    if (f < 0 || static_cast<std::size_t>(f) >= setup.faceCount) continue;
    if (overlaps(setup.rects[f], tile)) {
      order.push_back({setup.sweepKey[f], f});
      counters.countProjection(static_cast<std::size_t>(f), setup.totalFaces());
    }
  }
  // Near-plane pseudo-faces are per frame, outside the view-independent index; they are few.
  for (std::size_t id = setup.faceCount; id < setup.totalFaces(); ++id) {
    if (overlaps(setup.rects[id], tile)) {
      order.push_back({setup.sweepKey[id], static_cast<int32_t>(id)});
      counters.countProjection(id, setup.totalFaces());
    }
  }
  sortByKey(order, setup.vertexRank.size(), scratch);
}

}  // namespace vf::detail
