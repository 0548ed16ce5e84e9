// The k-d split of a brick grid: the boxes partition the grid (idle ranks only when there are more
// ranks than bricks), balance the weights, and come front to back along every ray of a view.
#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "distributed/kd_split.h"
#include "passes/bricks/bricks_types.h"

namespace vf::dist {
namespace {

TEST(KdSplit, BoxesPartitionTheGridAndIdleRanksOnlyBeyondTheBrickCount) {
  for (const glm::ivec3 counts : {glm::ivec3(1, 1, 1), glm::ivec3(3, 2, 2), glm::ivec3(5, 1, 3),
                                  glm::ivec3(4, 4, 4), glm::ivec3(1, 1, 2)}) {
    const int bricks = counts.x * counts.y * counts.z;
    for (int ranks = 1; ranks <= 9; ++ranks) {
      const KdSplit split = splitBricks(counts, std::vector<double>(bricks, 1.0), ranks);
      ASSERT_EQ(split.boxes.size(), static_cast<std::size_t>(ranks));
      int idle = 0;
      for (const BrickBox& b : split.boxes) idle += b.empty() ? 1 : 0;
      EXPECT_EQ(idle, std::max(0, ranks - bricks)) << ranks << " ranks";
      for (int z = 0; z < counts.z; ++z) {
        for (int y = 0; y < counts.y; ++y) {
          for (int x = 0; x < counts.x; ++x) {
            int holders = 0;
            for (const BrickBox& b : split.boxes) holders += b.contains({x, y, z}) ? 1 : 0;
            EXPECT_EQ(holders, 1);
          }
        }
      }
    }
  }
}

TEST(KdSplit, CutsWhereTheWeightsDivide) {
  // All the weight in the last slab along x: two ranks split it off from the rest.
  std::vector<double> w(8 * 1 * 1, 0.0);
  w[7] = 10.0;
  w[6] = 10.0;
  const KdSplit split = splitBricks({8, 1, 1}, w, 2);
  EXPECT_EQ(split.boxes[0].hi.x, 7);
  EXPECT_EQ(split.boxes[1].lo.x, 7);
}

TEST(KdSplit, RankOrderIsFrontToBackAlongEveryRay) {
  Volume geometry;
  geometry.dims = {41, 33, 29};
  geometry.spacing = {1.0, 1.5, 0.7};
  const detail::BrickGrid grid = detail::layoutBricks(geometry, {4, 3, 3}, true);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int ranks : {2, 3, 5, 7}) {
    std::vector<double> weights(grid.bricks.size());
    for (double& x : weights) x = 1.0 + 0.5 * unit(rng);
    const KdSplit split = splitBricks(grid.counts, weights, ranks);
    for (int v = 0; v < 6; ++v) {
      Camera camera;
      camera.focalPoint = {20.0, 24.0, 10.0};
      // Outside the grid and (v == 5) inside it; parallel for odd v.
      const double r = v == 5 ? 3.0 : 90.0;
      camera.position = camera.focalPoint + r * glm::dvec3(unit(rng), unit(rng), unit(rng));
      camera.viewUp = {0.3, 1.0, 0.1};
      camera.parallelProjection = v % 2 == 1;
      camera.parallelScale = 40.0;
      const View view(camera, 23, 19);
      const std::vector<int> order = rankOrder(split, grid.planes, view);
      std::vector<int> place(static_cast<std::size_t>(ranks));
      for (std::size_t i = 0; i < order.size(); ++i)
        place[static_cast<std::size_t>(order[i])] = static_cast<int>(i);
      ASSERT_EQ(order.size(), static_cast<std::size_t>(ranks));
      for (int row = 0; row < view.heightPx(); ++row) {
        for (int column = 0; column < view.widthPx(); ++column) {
          detail::RayLattice lattice;
          if (!detail::rayLattice(grid, view, 0.25, column, row, lattice)) continue;
          // The ranks owning the ray's samples, in sample order, must follow the rank order.
          std::vector<std::pair<std::int64_t, int>> runs;
          for (const detail::Brick& b : grid.bricks) {
            std::int64_t k0 = 0, k1 = 0;
            detail::brickSampleRange(grid, b, view, lattice, k0, k1);
            if (k0 >= k1) continue;
            int owner = -1;
            for (int q = 0; q < ranks; ++q) {
              if (split.boxes[static_cast<std::size_t>(q)].contains(b.cell)) owner = q;
            }
            runs.push_back({k0, owner});
          }
          std::sort(runs.begin(), runs.end());
          for (std::size_t i = 1; i < runs.size(); ++i) {
            EXPECT_LE(place[static_cast<std::size_t>(runs[i - 1].second)],
                      place[static_cast<std::size_t>(runs[i].second)])
                << ranks << " ranks, view " << v << ", pixel " << column << "," << row;
          }
        }
      }
    }
  }
}

}  // namespace
}  // namespace vf::dist
