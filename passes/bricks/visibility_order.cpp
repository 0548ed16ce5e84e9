// Visibility order (volume frame, step 2): a front-to-back order of the bricks for one view.
//
// Along a ray every coordinate moves monotonically away from the ray's origin side. So if a ray
// meets brick A before brick B, then along each axis A's slab lies between the eye's slab and B's
// slab (inclusive), and A is strictly nearer along at least one axis. Summing, per axis, the slab
// distance from the eye's slab gives a key that is strictly smaller for A: sorting by it is a
// valid front-to-back order for perspective views from anywhere, inside the grid included.
// Parallel views put the eye at infinity behind the view plane: the first slab along an axis is
// the one the view direction enters first, and an axis the direction is parallel to never
// separates an occluder from what it occludes (key 0). Of two bricks with equal keys neither can
// occlude the other, so ties are broken by index only to make the order deterministic.
#include <algorithm>
#include <numeric>

#include "passes/bricks/bricks_types.h"

namespace vf::detail {
namespace {

// The brick slab along one axis that contains coordinate x (clamped to the grid).
int slabOf(const std::vector<double>& planes, double x) {
  const int slabs = static_cast<int>(planes.size()) - 1;
  // Planes 1 .. slabs-1 separate slabs; count those at or below x.
  const auto it = std::upper_bound(planes.begin() + 1, planes.end() - 1, x);
  return std::clamp(static_cast<int>(it - (planes.begin() + 1)), 0, slabs - 1);
}

}  // namespace

int visibilityKey(const BrickGrid& grid, const View& view, const glm::ivec3& cell) {
  int key = 0;
  for (int a = 0; a < 3; ++a) {
    const int slabs = grid.counts[a];
    if (view.parallel()) {
      const double d = view.forward()[a];
      if (d > 0.0)
        key += cell[a];
      else if (d < 0.0)
        key += slabs - 1 - cell[a];
    } else {
      const int eye = slabOf(grid.planes[static_cast<std::size_t>(a)], view.eye()[a]);
      key += std::abs(cell[a] - eye);
    }
  }
  return key;
}

std::vector<int> visibilityOrder(const BrickGrid& grid, const View& view) {
  const int count = static_cast<int>(grid.bricks.size());
  std::vector<int> keys(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    keys[static_cast<std::size_t>(i)] =
        visibilityKey(grid, view, grid.bricks[static_cast<std::size_t>(i)].cell);
  }
  std::vector<int> order(static_cast<std::size_t>(count));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return keys[static_cast<std::size_t>(a)] < keys[static_cast<std::size_t>(b)];
  });
  return order;
}

}  // namespace vf::detail
