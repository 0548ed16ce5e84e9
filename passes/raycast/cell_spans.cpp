#include <algorithm>
#include <array>
#include <cmath>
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

namespace {

// Whether the line origin + t * direction stays within tolerance of the face's plane over reach
// around point (a point of the line).
bool lineInFacePlane(const TetMesh& mesh, const TriFace& face, const glm::dvec3& point,
                     const glm::dvec3& direction, double tolerance, double reach) {
  const glm::dvec3 a(mesh.positions[face[0]]);
  const glm::dvec3 n =
      glm::cross(glm::dvec3(mesh.positions[face[1]]) - a, glm::dvec3(mesh.positions[face[2]]) - a);
  const double nLength = glm::length(n);
  if (!(nLength > 0.0)) return false;  // a degenerate face bounds no volume either way
  return std::abs(glm::dot(n, point - a)) <= tolerance * nLength &&
         std::abs(glm::dot(n, direction)) * reach <= tolerance * nLength * glm::length(direction);
}

}  // namespace

bool joinCoplanarSpans(const glm::dvec3& origin, const glm::dvec3& direction, const TetMesh& mesh,
                       const MeshTopology& topology, double tieTolerance, double planeTolerance,
                       double reach, const CellSpanIndex& index, std::vector<int32_t>& cells,
                       std::vector<CellSpan>& spans) {
  bool changed = false;
  for (std::size_t i = 0; i < spans.size(); ++i) {
    if (spans[i].tBack - spans[i].tFront > tieTolerance) continue;
    const glm::dvec3 point = origin + spans[i].tFront * direction;
    CellSpan hull = spans[i];
    cells.assign(1, spans[i].cell);
    for (std::size_t k = 0; k < cells.size(); ++k) {
      for (const int32_t face : topology.cellFaces[cells[k]]) {
        const auto& faceCells = topology.faceCells[face];
        const int32_t other = faceCells[0] == cells[k] ? faceCells[1] : faceCells[0];
        if (other < 0 || std::find(cells.begin(), cells.end(), other) != cells.end()) continue;
        if (!lineInFacePlane(mesh, topology.faces[face], point, direction, planeTolerance, reach)) {
          continue;
        }
        cells.push_back(other);
        const int32_t s = index.find(other);
        if (s < 0) continue;
        if (spans[s].tFront < hull.tFront) {
          hull.tFront = spans[s].tFront;
          hull.scalarFront = spans[s].scalarFront;
        }
        if (spans[s].tBack > hull.tBack) {
          hull.tBack = spans[s].tBack;
          hull.scalarBack = spans[s].scalarBack;
        }
      }
    }
    if (hull.tBack - hull.tFront <= spans[i].tBack - spans[i].tFront) continue;
    for (const int32_t cell : cells) {
      const int32_t s = index.find(cell);
      if (s < 0) continue;
      spans[s] = CellSpan{cell, hull.tFront, hull.tBack, hull.scalarFront, hull.scalarBack};
    }
    changed = true;
  }
  if (changed) {
    std::stable_sort(spans.begin(), spans.end(),
                     [](const CellSpan& a, const CellSpan& b) { return a.tFront < b.tFront; });
  }
  return changed;
}

bool extendStartSpan(const glm::dvec3& startPoint, double startT, const TetMesh& mesh,
                     const float* scalars, double tieTolerance, std::vector<CellSpan>& spans) {
  if (spans.empty()) return false;
  // A start point on an edge or face lies in several cells. Those the ray does not enter are
  // touched at once (hits at the start, the first depth); the one it enters has only its exit
  // hit, at the first depth beyond those touches. So the candidates begin at the first two
  // depths, and the entered cell is the one that contains the start point and reaches farthest.
  std::size_t candidates = 0;
  for (int depth = 0; depth < 2 && candidates < spans.size(); ++depth) {
    const double t = spans[candidates].tFront;
    while (candidates < spans.size() && spans[candidates].tFront <= t + tieTolerance) ++candidates;
  }
  std::size_t best = spans.size();
  double bestMargin = -kInsideSlack;
  double bestScalar = 0.0;
  for (std::size_t j = 0; j < candidates; ++j) {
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
    if (margin < -kInsideSlack) continue;
    // Cells sharing the ray's stretch (it runs along their common face) reach equally far; the
    // field is continuous there, so either is right.
    if (best == spans.size() || spans[j].tBack > spans[best].tBack ||
        (spans[j].tBack == spans[best].tBack && margin > bestMargin)) {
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
                   const Integrator& integrator, double stopAlpha, glm::dvec4& rgba,
                   double tieLength, bool* irregular) {
  // The ray's segments go to the integrator in batches (no virtual call per segment, and the
  // exact kind works on several at once), then are composited in order; a batch is short so that
  // little is integrated in vain beyond an early stop.
  constexpr std::size_t kBatch = 32;
  std::array<SegmentRequest, kBatch> requests;
  std::array<glm::vec4, kBatch> colors;
  // Whether a span at or before each request's was irregular, for the flag up to the stop.
  std::array<bool, kBatch> irregularSoFar;
  int segments = 0;
  bool sawIrregular = false;
  bool stopped = false;
  std::size_t queued = 0;
  auto composite = [&] {
    integrator.integrateBatch(std::span<const SegmentRequest>(requests.data(), queued),
                              colors.data());
    for (std::size_t k = 0; k < queued; ++k) {
      rgba += (1.0 - rgba.a) * glm::dvec4(colors[k]);
      ++segments;
      if (rgba.a >= stopAlpha) {
        sawIrregular = irregularSoFar[k];
        stopped = true;
        break;
      }
    }
    queued = 0;
  };
  double covered = startT;  // the ray before this depth is accounted for
  for (const CellSpan& span : spans) {
    // Bitwise, not logical: no branch in the loop of every ray.
    sawIrregular |= (span.tBack - span.tFront <= tieLength) | (span.tFront < covered - tieLength);
    const double front = std::max(span.tFront, covered);
    if (!(span.tBack > front)) continue;
    double scalarFront = span.scalarFront;
    if (front > span.tFront) {
      // The scalar is linear along the ray inside a cell.
      const double w = (front - span.tFront) / (span.tBack - span.tFront);
      scalarFront += w * (span.scalarBack - span.scalarFront);
    }
    requests[queued] =
        SegmentRequest{scalarFront, span.scalarBack, (span.tBack - front) * lengthPerDepth};
    irregularSoFar[queued++] = sawIrregular;
    covered = span.tBack;
    if (queued == kBatch) {
      composite();
      if (stopped) break;
    }
  }
  if (!stopped && queued > 0) composite();
  if (irregular != nullptr) *irregular = sawIrregular;
  return segments;
}

}  // namespace vf::detail
