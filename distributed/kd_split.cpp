#include "distributed/kd_split.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace vf::dist {
namespace {

double boxWeight(const BrickBox& box, glm::ivec3 counts, const std::vector<double>& weights) {
  double sum = 0.0;
  for (int z = box.lo.z; z < box.hi.z; ++z) {
    for (int y = box.lo.y; y < box.hi.y; ++y) {
      for (int x = box.lo.x; x < box.hi.x; ++x) {
        sum += weights[static_cast<std::size_t>(x + counts.x * (y + counts.y * z))];
      }
    }
  }
  return sum;
}

int build(KdSplit& split, const BrickBox& box, int firstRank, int ranks, glm::ivec3 counts,
          const std::vector<double>& weights) {
  const int id = static_cast<int>(split.nodes.size());
  split.nodes.emplace_back();
  const glm::ivec3 extent = box.hi - box.lo;
  int axis = 0;
  for (int a = 1; a < 3; ++a) {
    if (extent[a] > extent[axis]) axis = a;
  }
  if (ranks == 1 || extent[axis] < 2) {
    KdSplit::Node& leaf = split.nodes[static_cast<std::size_t>(id)];
    for (int r = 0; r < ranks; ++r) leaf.ranks.push_back(firstRank + r);
    split.boxes[static_cast<std::size_t>(firstRank)] = box;
    return id;
  }
  const int lowRanks = ranks / 2;
  const double total = boxWeight(box, counts, weights);
  const double target = total * lowRanks / ranks;
  // The cut whose low side's weight comes closest to the target; each side keeps a slab.
  int bestCut = box.lo[axis] + extent[axis] / 2;
  double bestMiss = std::numeric_limits<double>::infinity();
  for (int cut = box.lo[axis] + 1; cut < box.hi[axis]; ++cut) {
    BrickBox low = box;
    low.hi[axis] = cut;
    const double miss = std::fabs(boxWeight(low, counts, weights) - target);
    if (miss < bestMiss) {
      bestMiss = miss;
      bestCut = cut;
    }
  }
  BrickBox low = box, high = box;
  low.hi[axis] = bestCut;
  high.lo[axis] = bestCut;
  const int lowId = build(split, low, firstRank, lowRanks, counts, weights);
  const int highId = build(split, high, firstRank + lowRanks, ranks - lowRanks, counts, weights);
  KdSplit::Node& node = split.nodes[static_cast<std::size_t>(id)];
  node.axis = axis;
  node.cut = bestCut;
  node.low = lowId;
  node.high = highId;
  return id;
}

void visit(const KdSplit& split, int id, const std::array<std::vector<double>, 3>& planes,
           const View& view, std::vector<int>& out) {
  const KdSplit::Node& node = split.nodes[static_cast<std::size_t>(id)];
  if (node.axis < 0) {
    out.insert(out.end(), node.ranks.begin(), node.ranks.end());  // idle ranks hold nothing
    return;
  }
  const int a = node.axis;
  const double plane = planes[static_cast<std::size_t>(a)][static_cast<std::size_t>(node.cut)];
  // No ray crosses the plane from the far side to the near side; an eye on the plane (or a view
  // direction parallel to it) crosses it with no ray, so either order is right there.
  const bool lowFirst = view.parallel() ? view.forward()[a] >= 0.0 : view.eye()[a] < plane;
  visit(split, lowFirst ? node.low : node.high, planes, view, out);
  visit(split, lowFirst ? node.high : node.low, planes, view, out);
}

}  // namespace

KdSplit splitBricks(glm::ivec3 counts, const std::vector<double>& weights, int ranks) {
  if (ranks < 1) throw std::logic_error("splitBricks: at least one rank");
  if (weights.size() != static_cast<std::size_t>(counts.x) * counts.y * counts.z) {
    throw std::logic_error("splitBricks: one weight per brick");
  }
  KdSplit split;
  split.boxes.resize(static_cast<std::size_t>(ranks));
  build(split, BrickBox{glm::ivec3(0), counts}, 0, ranks, counts, weights);
  return split;
}

std::vector<int> rankOrder(const KdSplit& split, const std::array<std::vector<double>, 3>& planes,
                           const View& view) {
  std::vector<int> out;
  visit(split, 0, planes, view, out);
  return out;
}

}  // namespace vf::dist
