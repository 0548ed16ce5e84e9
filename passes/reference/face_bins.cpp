// Face setup of the reference renderer: project every vertex once, bound every face on screen and
// bin it, so that each pixel tests only the faces whose bounds contain its centre.
#include <algorithm>
#include <cmath>

#include <oneapi/tbb/parallel_for.h>
#include <glm/common.hpp>
#include <glm/vec2.hpp>

#include "passes/reference/reference_passes.h"

namespace vf::detail {
namespace {

// Pixels whose centre is within this many pixels of a face's screen bounds test the face. The
// projection and the ray test round differently (by ~1e-13 px); the margin only adds candidates.
constexpr double kBoundsMarginPx = 1e-4;

enum class Placement : uint8_t { Skip, Binned, Everywhere };

}  // namespace

FaceBins binFaces(const ReferenceMesh& mesh, const View& view, int binSizePx) {
  const auto& faces = mesh.topology->faces;
  const int width = view.widthPx();
  const int height = view.heightPx();
  FaceBins bins;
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

  // Bin ranges [x0, x1] x [y0, y1] (inclusive) per face.
  const std::size_t faceCount = faces.size();
  std::vector<std::array<int32_t, 4>> range(faceCount);
  std::vector<Placement> placement(faceCount, Placement::Skip);
  oneapi::tbb::parallel_for(std::size_t{0}, faceCount, [&](std::size_t f) {
    const TriFace& face = faces[f];
    if (!parallel) {
      const double dMin = std::min({depth[face[0]], depth[face[1]], depth[face[2]]});
      const double dMax = std::max({depth[face[0]], depth[face[1]], depth[face[2]]});
      if (!(dMax > 0.0)) return;  // wholly behind the eye: rays (t > 0) cannot reach it
      if (!(dMin > 0.0)) {
        placement[f] = Placement::Everywhere;
        return;
      }
    }
    glm::dvec2 lo = screen[face[0]], hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = glm::min(lo, screen[face[k]]);
      hi = glm::max(hi, screen[face[k]]);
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
    range[f] = {px0 / binSizePx, px1 / binSizePx, py0 / binSizePx, py1 / binSizePx};
    placement[f] = Placement::Binned;
  });

  // Counting sort into bins, faces in ascending order within each bin.
  const std::size_t binCount = static_cast<std::size_t>(bins.binsX) * bins.binsY;
  bins.offsets.assign(binCount + 1, 0);
  for (std::size_t f = 0; f < faceCount; ++f) {
    if (placement[f] == Placement::Everywhere) bins.everywhere.push_back(static_cast<int32_t>(f));
    if (placement[f] != Placement::Binned) continue;
    const auto& r = range[f];
    for (int by = r[2]; by <= r[3]; ++by) {
      for (int bx = r[0]; bx <= r[1]; ++bx) ++bins.offsets[by * bins.binsX + bx + 1];
    }
  }
  for (std::size_t b = 0; b < binCount; ++b) bins.offsets[b + 1] += bins.offsets[b];
  bins.faces.resize(static_cast<std::size_t>(bins.offsets[binCount]));
  std::vector<int64_t> cursor(bins.offsets.begin(), bins.offsets.end() - 1);
  for (std::size_t f = 0; f < faceCount; ++f) {
    if (placement[f] != Placement::Binned) continue;
    const auto& r = range[f];
    for (int by = r[2]; by <= r[3]; ++by) {
      for (int bx = r[0]; bx <= r[1]; ++bx) {
        bins.faces[cursor[by * bins.binsX + bx]++] = static_cast<int32_t>(f);
      }
    }
  }
  return bins;
}

}  // namespace vf::detail
