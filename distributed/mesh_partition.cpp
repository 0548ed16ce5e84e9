#include "distributed/mesh_partition.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <tuple>

#include <glm/common.hpp>

namespace vf::dist {
namespace {

// A leaf for ranks [firstRank, firstRank + ranks): the first holds the box.
int makeLeaf(CellSplit& split, int id, const PartBox& box, int firstRank, int ranks) {
  CellSplit::Node& leaf = split.nodes[static_cast<std::size_t>(id)];
  for (int r = 0; r < ranks; ++r) leaf.ranks.push_back(firstRank + r);
  split.boxes[static_cast<std::size_t>(firstRank)] = box;
  return id;
}

int splitNode(CellSplit& split, const std::vector<glm::dvec3>& points,
              const std::vector<double>& weights, std::vector<int>& ids, std::size_t begin,
              std::size_t end, const PartBox& box, int firstRank, int ranks) {
  const int id = static_cast<int>(split.nodes.size());
  split.nodes.emplace_back();
  if (ranks == 1 || end - begin < 2) return makeLeaf(split, id, box, firstRank, ranks);
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
  for (std::size_t i = begin; i < end; ++i) {
    lo = glm::min(lo, points[static_cast<std::size_t>(ids[i])]);
    hi = glm::max(hi, points[static_cast<std::size_t>(ids[i])]);
  }
  const glm::dvec3 extent = hi - lo;
  const int axis =
      extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
  if (!(extent[axis] > 0.0)) return makeLeaf(split, id, box, firstRank, ranks);
  const auto first = ids.begin() + static_cast<std::ptrdiff_t>(begin);
  const auto last = ids.begin() + static_cast<std::ptrdiff_t>(end);
  std::sort(first, last, [&](int a, int b) {
    const double ca = points[static_cast<std::size_t>(a)][axis];
    const double cb = points[static_cast<std::size_t>(b)][axis];
    return ca < cb || (ca == cb && a < b);
  });
  const int lowRanks = ranks / 2;
  double total = 0.0;
  for (std::size_t i = begin; i < end; ++i) total += weights[static_cast<std::size_t>(ids[i])];
  const double target = total * lowRanks / ranks;
  // The cut at a point's coordinate (that point and those above go high) whose low weight comes
  // closest to the target; only between distinct coordinates, so that the cut divides the points.
  std::size_t best = end;
  double bestMiss = std::numeric_limits<double>::infinity();
  double below = 0.0;
  for (std::size_t k = begin + 1; k < end; ++k) {
    below += weights[static_cast<std::size_t>(ids[k - 1])];
    const double here = points[static_cast<std::size_t>(ids[k])][axis];
    if (!(points[static_cast<std::size_t>(ids[k - 1])][axis] < here)) continue;
    const double miss = std::fabs(below - target);
    if (miss < bestMiss) {
      bestMiss = miss;
      best = k;
    }
  }
  if (best == end) return makeLeaf(split, id, box, firstRank, ranks);
  const double cut = points[static_cast<std::size_t>(ids[best])][axis];
  PartBox low = box, high = box;
  low.hi[axis] = cut;
  high.lo[axis] = cut;
  const int lowId = splitNode(split, points, weights, ids, begin, best, low, firstRank, lowRanks);
  const int highId = splitNode(split, points, weights, ids, best, end, high, firstRank + lowRanks,
                               ranks - lowRanks);
  CellSplit::Node& node = split.nodes[static_cast<std::size_t>(id)];
  std::tie(node.axis, node.cut, node.low, node.high) = std::tuple(axis, cut, lowId, highId);
  return id;
}

void touching(const CellSplit& split, int id, const glm::dvec3& lo, const glm::dvec3& hi,
              std::vector<int>& out) {
  const CellSplit::Node& node = split.nodes[static_cast<std::size_t>(id)];
  if (node.axis < 0) {
    out.push_back(node.ranks.front());
    return;
  }
  // Closed on both sides: a cell that only touches the plane is kept on both (a ray running in
  // the plane belongs to the high side, and its segment lies in the cell's closure).
  if (lo[node.axis] <= node.cut) touching(split, node.low, lo, hi, out);
  if (hi[node.axis] >= node.cut) touching(split, node.high, lo, hi, out);
}

void visitInOrder(const CellSplit& split, int id, const View& view, std::vector<int>& out) {
  const CellSplit::Node& node = split.nodes[static_cast<std::size_t>(id)];
  if (node.axis < 0) {
    out.insert(out.end(), node.ranks.begin(), node.ranks.end());  // idle ranks hold nothing
    return;
  }
  const int a = node.axis;
  // No ray crosses the plane from the far side to the near side; an eye on the plane crosses it
  // with no ray (each ray lies on one side), so either order is right there.
  const bool lowFirst = view.parallel() ? view.forward()[a] >= 0.0 : view.eye()[a] < node.cut;
  visitInOrder(split, lowFirst ? node.low : node.high, view, out);
  visitInOrder(split, lowFirst ? node.high : node.low, view, out);
}

}  // namespace

CellSplit splitCells(const std::vector<glm::dvec3>& points, const std::vector<double>& weights,
                     int ranks) {
  if (ranks < 1) throw std::logic_error("splitCells: at least one rank");
  if (weights.size() != points.size()) throw std::logic_error("splitCells: one weight per point");
  CellSplit split;
  split.boxes.resize(static_cast<std::size_t>(ranks));  // empty until a leaf is given it
  std::vector<int> ids(points.size());
  std::iota(ids.begin(), ids.end(), 0);
  const double inf = std::numeric_limits<double>::infinity();
  splitNode(split, points, weights, ids, 0, ids.size(), PartBox{glm::dvec3(-inf), glm::dvec3(inf)},
            0, ranks);
  return split;
}

void ranksTouching(const CellSplit& split, const glm::dvec3& lo, const glm::dvec3& hi,
                   std::vector<int>& out) {
  out.clear();
  touching(split, 0, lo, hi, out);
  std::sort(out.begin(), out.end());
}

int rankHolding(const CellSplit& split, const glm::dvec3& point) {
  int id = 0;
  for (;;) {
    const CellSplit::Node& node = split.nodes[static_cast<std::size_t>(id)];
    if (node.axis < 0) return node.ranks.front();
    id = point[node.axis] < node.cut ? node.low : node.high;
  }
}

std::vector<int> rankOrder(const CellSplit& split, const View& view) {
  std::vector<int> out;
  visitInOrder(split, 0, view, out);
  return out;
}

}  // namespace vf::dist
