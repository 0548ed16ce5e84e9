#pragma once
// The k-d split of a tetrahedral mesh's cells into one convex box per rank (data mode for
// meshes): half-open boxes that tile all of space, so that every point lies in exactly one, and
// their front-to-back order for a view.
#include <vector>

#include <glm/vec3.hpp>

#include "engine/camera.h"
#include "passes/zsweep/zsweep_part.h"

namespace vf::dist {

struct CellSplit {
  struct Node {
    int axis = -1;     // -1: a leaf
    double cut = 0.0;  // low child: coordinate < cut; high child: coordinate >= cut
    int low = -1, high = -1;
    std::vector<int> ranks;  // a leaf's ranks: the first holds the box, any others are idle
  };
  std::vector<Node> nodes;     // nodes[0] is the root
  std::vector<PartBox> boxes;  // per rank; the outermost faces are infinite; idle ranks: empty
};

// Splits space by the weighted points (cell centroids, each weighing the cells it stands for) into
// `ranks` boxes: each split halves the ranks and cuts the longest axis of its points' extent at a
// point coordinate where the weights divide closest to the ranks' proportion. A node whose points
// all coincide keeps its box on its first rank; the others get empty boxes and stay idle.
CellSplit splitCells(const std::vector<glm::dvec3>& points, const std::vector<double>& weights,
                     int ranks);

// The ranks whose boxes the closed box [lo, hi] (a cell's bounds) meets, ascending.
void ranksTouching(const CellSplit& split, const glm::dvec3& lo, const glm::dvec3& hi,
                   std::vector<int>& out);

// The rank whose box holds the point.
int rankHolding(const CellSplit& split, const glm::dvec3& point);

// Every rank once, front to back for the view: at each split the side holding the eye (for
// parallel views, the side the view direction enters first) comes first.
std::vector<int> rankOrder(const CellSplit& split, const View& view);

}  // namespace vf::dist
