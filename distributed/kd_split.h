#pragma once
// The k-d split of a brick grid into one box of whole bricks per rank (data mode), and the
// boxes' front-to-back order for a view.
#include <array>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/camera.h"

namespace vf::dist {

// Bricks [lo, hi) of the grid along each axis; empty when some hi <= lo (an idle rank).
struct BrickBox {
  glm::ivec3 lo{0};
  glm::ivec3 hi{0};
  bool empty() const { return hi.x <= lo.x || hi.y <= lo.y || hi.z <= lo.z; }
  bool contains(const glm::ivec3& cell) const {
    return cell.x >= lo.x && cell.x < hi.x && cell.y >= lo.y && cell.y < hi.y && cell.z >= lo.z &&
           cell.z < hi.z;
  }
};

struct KdSplit {
  struct Node {
    int axis = -1;  // -1: a leaf
    int cut = 0;    // brick plane index along axis: low child below it, high child above
    int low = -1, high = -1;
    std::vector<int> ranks;  // a leaf's ranks: the first holds the box, any others are idle
  };
  std::vector<Node> nodes;      // nodes[0] is the root
  std::vector<BrickBox> boxes;  // per rank
};

// Splits the grid of `counts` bricks into `ranks` boxes: each split halves the ranks and cuts the
// box's longest axis (in bricks) where the weights (per brick, x fastest; e.g. the cost of its
// non-empty samples) divide in the ranks' proportion. A box of one brick that still has several
// ranks keeps the brick on its first rank; the others get empty boxes and stay idle.
KdSplit splitBricks(glm::ivec3 counts, const std::vector<double>& weights, int ranks);

// Every rank once, front to back for the view: at each split the side nearer the eye (for
// parallel views, the side the view direction enters first) comes first. planes[a] are the world
// coordinates of the brick planes along axis a (the grid's planes).
std::vector<int> rankOrder(const KdSplit& split, const std::array<std::vector<double>, 3>& planes,
                           const View& view);

}  // namespace vf::dist
