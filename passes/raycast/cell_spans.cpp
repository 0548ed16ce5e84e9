#include <algorithm>
#include <limits>

#include <glm/geometric.hpp>

#include "passes/raycast/raycast_passes.h"

namespace vf::detail {
namespace {

// Barycentric slack for "the start point lies in this cell": the point comes from a ray in double
// and the cell's float vertices, so anything beyond rounding means outside.
constexpr double kInsideSlack = 1e-9;

}  // namespace

void CellSpanIndex::reset(std::size_t maxCells) {
  ++stamp_;
  // At most half full keeps probe sequences short.
  if (entries_.size() < 2 * maxCells || stamp_ == 0) {
    std::size_t size = 64;
    int bits = 6;
    while (size < 2 * maxCells) {
      size *= 2;
      ++bits;
    }
    entries_.assign(std::max(size, entries_.size()), Entry{0, 0, 0});
    while ((std::size_t{1} << bits) < entries_.size()) ++bits;
    shift_ = 32 - bits;
    stamp_ = 1;
  }
}

void buildCellSpans(std::span<const HitPoint> hits, CellSpanIndex& index,
                    std::vector<CellSpan>& spans) {
  spans.clear();
  index.reset(2 * hits.size());
  for (const HitPoint& hit : hits) {
    for (const int32_t cell : hit.cells) {
      if (cell < 0) continue;
      // Usually the ray leaves the cell it entered last; only other cells need the table.
      CellSpan* span = !spans.empty() && spans.back().cell == cell ? &spans.back() : nullptr;
      if (span == nullptr) {
        int32_t& slot = index.slot(cell);
        if (slot >= 0) {
          span = &spans[slot];
        } else {
          slot = static_cast<int32_t>(spans.size());
          spans.push_back(CellSpan{cell, hit.t, hit.t, hit.scalar, hit.scalar});
          continue;
        }
      }
      // Hits come in depth order, so this one is the cell's farthest so far.
      span->tBack = hit.t;
      span->scalarBack = hit.scalar;
    }
  }
}

bool extendStartSpan(const glm::dvec3& startPoint, double startT, const TetMesh& mesh,
                     const float* scalars, double tieTolerance, std::vector<CellSpan>& spans) {
  if (spans.empty()) return false;
  const double firstT = spans.front().tFront;
  std::size_t best = spans.size();
  double bestMargin = -kInsideSlack;
  double bestScalar = 0.0;
  for (std::size_t j = 0; j < spans.size() && spans[j].tFront <= firstT + tieTolerance; ++j) {
    const Tet& tet = mesh.tets[spans[j].cell];
    const glm::dvec3 a = mesh.positions[tet[0]];
    const glm::dvec3 ab = glm::dvec3(mesh.positions[tet[1]]) - a;
    const glm::dvec3 ac = glm::dvec3(mesh.positions[tet[2]]) - a;
    const glm::dvec3 ad = glm::dvec3(mesh.positions[tet[3]]) - a;
    const glm::dvec3 ap = startPoint - a;
    const double det = glm::dot(ab, glm::cross(ac, ad));
    if (det == 0.0) continue;
    const double l1 = glm::dot(ap, glm::cross(ac, ad)) / det;
    const double l2 = glm::dot(ab, glm::cross(ap, ad)) / det;
    const double l3 = glm::dot(ab, glm::cross(ac, ap)) / det;
    const double l0 = 1.0 - l1 - l2 - l3;
    const double margin = std::min(std::min(l0, l1), std::min(l2, l3));
    // On a face shared by two cells both qualify; the field is continuous, so either is right.
    if (margin > bestMargin) {
      bestMargin = margin;
      best = j;
      bestScalar =
          l0 * scalars[tet[0]] + l1 * scalars[tet[1]] + l2 * scalars[tet[2]] + l3 * scalars[tet[3]];
    }
  }
  if (best == spans.size()) return false;
  CellSpan start = spans[best];
  start.tFront = startT;
  start.scalarFront = bestScalar;
  spans.erase(spans.begin() + static_cast<std::ptrdiff_t>(best));
  spans.insert(spans.begin(), start);
  return true;
}

int integrateSpans(std::span<const CellSpan> spans, double startT, double lengthPerDepth,
                   const Integrator& integrator, double stopAlpha, glm::dvec4& rgba) {
  int segments = 0;
  double covered = startT;  // the ray before this depth is accounted for
  for (const CellSpan& span : spans) {
    const double front = std::max(span.tFront, covered);
    if (!(span.tBack > front)) continue;
    double scalarFront = span.scalarFront;
    if (front > span.tFront) {
      // The scalar is linear along the ray inside a cell.
      const double w = (front - span.tFront) / (span.tBack - span.tFront);
      scalarFront += w * (span.scalarBack - span.scalarFront);
    }
    const glm::dvec4 piece =
        integrator.integrate(scalarFront, span.scalarBack, (span.tBack - front) * lengthPerDepth);
    rgba += (1.0 - rgba.a) * piece;
    covered = span.tBack;
    ++segments;
    if (rgba.a >= stopAlpha) break;
  }
  return segments;
}

}  // namespace vf::detail
