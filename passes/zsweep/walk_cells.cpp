// The cells the rays walk through (zsweep_types.h, WalkCells): built once per mesh and transfer
// function, beside the spatial index.
//
// A cell is left out when the integrator's contribution bound B over the range of its four vertex
// scalars is at most maxError / (2 D), D the diagonal of the mesh's bounding box. The scalar is
// linear in a cell, so that range holds every scalar a segment in it can have (pixel entries clamp
// to their face's range, within the cell's). The cells a ray crosses do not overlap, so the
// lengths it spends in left-out cells sum to at most D, and each pixel channel moves by at most
// 2 B D <= maxError (Integrator::contributionBound): with maxError = 0 only cells of exactly zero
// extinction go, and no bit moves.
#include <algorithm>
#include <cmath>
#include <limits>

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_reduce.h>
#include <glm/geometric.hpp>

#include "passes/zsweep/zsweep_types.h"

namespace vf::detail {

WalkCells makeWalkCells(const TetMesh& mesh, const MeshTopology& topology,
                        const std::vector<float>& scalars, const Integrator& integrator,
                        double maxError, const Bounds3& bounds,
                        std::vector<std::array<int32_t, 2>>& faceCells,
                        std::vector<uint8_t>& leftOut) {
  const double diagonal = glm::length(bounds.hi - bounds.lo);
  const double maxBound = diagonal > 0.0 && std::isfinite(diagonal) && maxError > 0.0
                              ? maxError / (2.0 * diagonal)
                              : 0.0;
  const std::size_t cellCount = mesh.tetCount();
  leftOut.assign(cellCount, 0);
  const std::size_t leftOutCount = oneapi::tbb::parallel_reduce(
      oneapi::tbb::blocked_range<std::size_t>(0, cellCount, 4096), std::size_t{0},
      [&](const oneapi::tbb::blocked_range<std::size_t>& r, std::size_t n) {
        for (std::size_t c = r.begin(); c < r.end(); ++c) {
          double sLo = std::numeric_limits<double>::infinity(), sHi = -sLo;
          bool finite = true;  // (min and max would hide a NaN)
          for (const int32_t v : mesh.tets[c]) {
            const double s = scalars[v];
            finite = finite && std::isfinite(s);
            sLo = std::min(sLo, s);
            sHi = std::max(sHi, s);
          }
          if (finite && integrator.contributionBound(sLo, sHi) <= maxBound) {
            leftOut[c] = 1;
            ++n;
          }
        }
        return n;
      },
      [](std::size_t a, std::size_t b) { return a + b; });
  if (leftOutCount == 0) {
    leftOut.clear();
    faceCells.clear();
    return WalkCells{topology.faceCells, {}};
  }
  faceCells.resize(topology.faceCells.size());
  oneapi::tbb::parallel_for(oneapi::tbb::blocked_range<std::size_t>(0, faceCells.size(), 4096),
                            [&](const oneapi::tbb::blocked_range<std::size_t>& r) {
                              for (std::size_t f = r.begin(); f < r.end(); ++f) {
                                std::array<int32_t, 2> cells = topology.faceCells[f];
                                for (int32_t& c : cells) {
                                  if (c >= 0 && leftOut[static_cast<std::size_t>(c)]) c = -1;
                                }
                                if (cells[0] < 0) std::swap(cells[0], cells[1]);
                                faceCells[f] = cells;
                              }
                            });
  return WalkCells{faceCells, leftOut};
}

}  // namespace vf::detail
