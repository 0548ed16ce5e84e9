// Where a perspective camera stands: the cells containing the eye start every ray's cell sequence
// (the ray leaves the eye inside them), so a camera inside the mesh sees the cell around it.
#include <algorithm>
#include <mutex>

#include <oneapi/tbb/parallel_for.h>
#include <glm/geometric.hpp>
#include <glm/vector_relational.hpp>

#include "passes/reference/reference_passes.h"

namespace vf::detail {
namespace {

// Barycentric slack: an eye this close to a face counts as inside both cells around it; the
// first segment then picks the one the ray actually enters (trace_rays.cpp).
constexpr double kInsideSlack = 1e-12;

double det3(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  return glm::dot(a, glm::cross(b, c));
}

}  // namespace

EyeCells locateEye(const ReferenceMesh& mesh, const View& view) {
  EyeCells out;
  if (view.parallel()) return out;
  const glm::dvec3 eye = view.eye();
  const glm::dvec3 pad = 1e-9 * (mesh.boundsHi - mesh.boundsLo);
  if (glm::any(glm::lessThan(eye, mesh.boundsLo - pad)) ||
      glm::any(glm::greaterThan(eye, mesh.boundsHi + pad))) {
    return out;
  }
  const auto& tets = mesh.mesh->tets;
  std::mutex mutex;
  std::vector<std::pair<int32_t, double>> found;
  oneapi::tbb::parallel_for(std::size_t{0}, tets.size(), [&](std::size_t t) {
    const Tet& tet = tets[t];
    const glm::dvec3& p0 = mesh.positions[tet[0]];
    const glm::dvec3 e1 = mesh.positions[tet[1]] - p0;
    const glm::dvec3 e2 = mesh.positions[tet[2]] - p0;
    const glm::dvec3 e3 = mesh.positions[tet[3]] - p0;
    const glm::dvec3 q = eye - p0;
    const double volume = det3(e1, e2, e3);
    if (volume == 0.0) return;
    const double b1 = det3(q, e2, e3) / volume;
    const double b2 = det3(e1, q, e3) / volume;
    const double b3 = det3(e1, e2, q) / volume;
    const double b0 = 1.0 - b1 - b2 - b3;
    if (std::min({b0, b1, b2, b3}) < -kInsideSlack) return;
    const double s = b0 * mesh.scalars[tet[0]] + b1 * mesh.scalars[tet[1]] +
                     b2 * mesh.scalars[tet[2]] + b3 * mesh.scalars[tet[3]];
    std::lock_guard lock(mutex);
    found.emplace_back(static_cast<int32_t>(t), s);
  });
  std::sort(found.begin(), found.end());  // deterministic, whatever the thread schedule
  for (const auto& [cell, scalar] : found) {
    out.cells.push_back(cell);
    out.scalars.push_back(scalar);
  }
  return out;
}

}  // namespace vf::detail
