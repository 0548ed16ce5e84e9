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
  std::sort(order.begin(), order.end(), [](const SweepItem& a, const SweepItem& b) {
    return a.key != b.key ? a.key < b.key : a.face < b.face;
  });
}

}  // namespace vf::detail
