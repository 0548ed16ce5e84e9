// Cell setup of the mesh reference: project every vertex once, bound every cell on screen and bin
// it, so that each pixel intersects only the cells whose bounds contain its centre.
#include <algorithm>
#include <cmath>

#include <oneapi/tbb/parallel_for.h>
#include <glm/common.hpp>
#include <glm/vec2.hpp>

#include "passes/reference/reference_passes.h"

namespace vf::detail {
namespace {

// Pixels whose centre is within this many pixels of a cell's screen bounds test the cell. The
// projection and the ray round differently (by ~1e-13 px); the margin only adds candidates.
constexpr double kBoundsMarginPx = 1e-4;

enum class Placement : uint8_t { Skip, Binned, Everywhere };

}  // namespace

CellBins binCells(const ReferenceMesh& mesh, const View& view, int binSizePx) {
  const auto& tets = mesh.mesh->tets;
  const int width = view.widthPx();
  const int height = view.heightPx();
  CellBins bins;
  bins.binSizePx = binSizePx;
  bins.binsX = (width + binSizePx - 1) / binSizePx;
  bins.binsY = (height + binSizePx - 1) / binSizePx;

  const std::size_t vertexCount = mesh.positions.size();
  std::vector<glm::dvec2> screen(vertexCount);
  std::vector<double> depth(vertexCount);
  const bool parallel = view.parallel();
  oneapi::tbb::parallel_for(std::size_t{0}, vertexCount, [&](std::size_t v) {
    depth[v] = view.depth(mesh.positions[v]);
    if (parallel || depth[v] > 0.0) screen[v] = view.project(mesh.positions[v]);
  });
  const double nearDepth = parallel ? view.nearDepth() : std::max(view.nearDepth(), 0.0);

  // Bin ranges [x0, x1] x [y0, y1] (inclusive) per cell.
  const std::size_t cellCount = tets.size();
  std::vector<std::array<int32_t, 4>> range(cellCount);
  std::vector<Placement> placement(cellCount, Placement::Skip);
  oneapi::tbb::parallel_for(std::size_t{0}, cellCount, [&](std::size_t c) {
    const Tet& tet = tets[c];
    double dMin = depth[tet[0]], dMax = dMin;
    for (int k = 1; k < 4; ++k) {
      dMin = std::min(dMin, depth[tet[k]]);
      dMax = std::max(dMax, depth[tet[k]]);
    }
    if (!(dMax >= nearDepth)) return;  // wholly in front of the near depth (or not finite)
    if (!parallel && !(dMin > 0.0)) {
      placement[c] = Placement::Everywhere;  // reaches the eye's plane: unbounded projection
      return;
    }
    glm::dvec2 lo = screen[tet[0]], hi = lo;
    for (int k = 1; k < 4; ++k) {
      lo = glm::min(lo, screen[tet[k]]);
      hi = glm::max(hi, screen[tet[k]]);
    }
    // Pixel i's centre is at i + 0.5.
    const double x0 = std::ceil(lo.x - kBoundsMarginPx - 0.5);
    const double x1 = std::floor(hi.x + kBoundsMarginPx - 0.5);
    const double y0 = std::ceil(lo.y - kBoundsMarginPx - 0.5);
    const double y1 = std::floor(hi.y + kBoundsMarginPx - 0.5);
    if (!(x1 >= 0.0 && y1 >= 0.0 && x0 <= width - 1.0 && y0 <= height - 1.0 && x0 <= x1 &&
          y0 <= y1)) {
      return;
    }
    const int px0 = static_cast<int>(std::max(x0, 0.0));
    const int px1 = static_cast<int>(std::min(x1, width - 1.0));
    const int py0 = static_cast<int>(std::max(y0, 0.0));
    const int py1 = static_cast<int>(std::min(y1, height - 1.0));
    range[c] = {px0 / binSizePx, px1 / binSizePx, py0 / binSizePx, py1 / binSizePx};
    placement[c] = Placement::Binned;
  });

  // Counting sort into bins, cells in ascending order within each bin.
  const std::size_t binCount = static_cast<std::size_t>(bins.binsX) * bins.binsY;
  bins.offsets.assign(binCount + 1, 0);
  for (std::size_t c = 0; c < cellCount; ++c) {
    if (placement[c] == Placement::Everywhere) bins.everywhere.push_back(static_cast<int32_t>(c));
    if (placement[c] != Placement::Binned) continue;
    const auto& r = range[c];
    for (int by = r[2]; by <= r[3]; ++by) {
      for (int bx = r[0]; bx <= r[1]; ++bx) ++bins.offsets[by * bins.binsX + bx + 1];
    }
  }
  for (std::size_t b = 0; b < binCount; ++b) bins.offsets[b + 1] += bins.offsets[b];
  bins.cells.resize(static_cast<std::size_t>(bins.offsets[binCount]));
  std::vector<int64_t> cursor(bins.offsets.begin(), bins.offsets.end() - 1);
  for (std::size_t c = 0; c < cellCount; ++c) {
    if (placement[c] != Placement::Binned) continue;
    const auto& r = range[c];
    for (int by = r[2]; by <= r[3]; ++by) {
      for (int bx = r[0]; bx <= r[1]; ++bx) {
        bins.cells[cursor[by * bins.binsX + bx]++] = static_cast<int32_t>(c);
      }
    }
  }
  return bins;
}

}  // namespace vf::detail
