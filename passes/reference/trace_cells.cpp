// The trace pass of the mesh reference: per pixel, every candidate cell is intersected with the ray
// on its own (no adjacency walk), each chord split at the transfer function's breakpoints, and
// the pieces integrated front to back, overlapping media adding (README "Definition").
#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "passes/reference/reference_passes.h"

namespace vf::detail {
namespace {

// A face's plane computed from its three corners in lexicographic order of their coordinates, so
// that every cell holding the face (or a face at the same coordinates: tet soups) computes the
// same plane function bit for bit, up to the sign.
struct FacePlane {
  glm::dvec3 corner;
  glm::dvec3 normal;
  double size;  // the lengths of the two edges from the corner
};

bool lexicographicLess(const glm::dvec3& a, const glm::dvec3& b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  return a.z < b.z;
}

FacePlane facePlane(glm::dvec3 a, glm::dvec3 b, glm::dvec3 c) {
  if (lexicographicLess(b, a)) std::swap(a, b);
  if (lexicographicLess(c, b)) std::swap(b, c);
  if (lexicographicLess(b, a)) std::swap(a, b);
  return {a, glm::cross(b - a, c - a), glm::length(b - a) + glm::length(c - a)};
}

// The tie rule for a ray in a face's plane: the point belongs to the cell whose inward normal is
// lexicographically positive, the cell holding the point moved by an infinitesimal
// (1, e, e^2). Of two cells sharing a face exactly one has it, and the rule is one perturbation
// for every face at once, so around an edge or a vertex exactly one cell takes the point.
bool ownsPlanePoints(const glm::dvec3& inwardNormal) {
  if (inwardNormal.x != 0.0) return inwardNormal.x > 0.0;
  if (inwardNormal.y != 0.0) return inwardNormal.y > 0.0;
  return inwardNormal.z > 0.0;
}

// A ray within this relative distance and angle of a face's plane lies in it: its plane function
// along the ray is rounding (a few dozen roundings of 2^-53 of the magnitudes involved).
constexpr double kInPlane = 1e-12;
// Cells with |6 V| at most this fraction of the cube of their longest edge are degenerate (flat up
// to rounding): they hold no volume, and a ray in their plane would find a chord of noise.
constexpr double kFlatVolume = 1e-13;
// Relative padding of a cell's bounding box for the rejection test: far above rounding.
constexpr double kBoxPad = 1e-9;

}  // namespace

bool cellChord(const ReferenceMesh& mesh, int32_t cell, const Ray& ray, double startDepth,
               CellChord& chord) {
  const Tet& tet = mesh.mesh->tets[static_cast<std::size_t>(cell)];
  glm::dvec3 p[4];
  double s[4];
  for (int k = 0; k < 4; ++k) {
    p[k] = mesh.positions[static_cast<std::size_t>(tet[k])];
    s[k] = mesh.scalars[static_cast<std::size_t>(tet[k])];
    if (!std::isfinite(s[k]) || !std::isfinite(p[k].x) || !std::isfinite(p[k].y) ||
        !std::isfinite(p[k].z)) {
      return false;
    }
  }
  // A cheap rejection first: the ray against the cell's bounding box, padded so that rounding
  // never rejects a ray that meets the cell (most candidates of a bin miss it).
  glm::dvec3 boxLo = glm::min(glm::min(p[0], p[1]), glm::min(p[2], p[3]));
  glm::dvec3 boxHi = glm::max(glm::max(p[0], p[1]), glm::max(p[2], p[3]));
  const glm::dvec3 pad = kBoxPad * (boxHi - boxLo + glm::abs(boxLo) + glm::abs(boxHi));
  boxLo -= pad;
  boxHi += pad;
  double enter = startDepth, leave = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (ray.direction[a] == 0.0) {
      if (ray.origin[a] < boxLo[a] || ray.origin[a] > boxHi[a]) return false;
      continue;
    }
    const double inv = 1.0 / ray.direction[a];
    const double ta = (boxLo[a] - ray.origin[a]) * inv;
    const double tb = (boxHi[a] - ray.origin[a]) * inv;
    enter = std::max(enter, std::min(ta, tb));
    leave = std::min(leave, std::max(ta, tb));
  }
  if (!(enter <= leave)) return false;

  double longest2 = 0.0;
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) {
      const glm::dvec3 e = p[i] - p[j];
      longest2 = std::max(longest2, glm::dot(e, e));
    }
  }
  const double volume6 = glm::dot(p[1] - p[0], glm::cross(p[2] - p[0], p[3] - p[0]));
  if (!(volume6 * volume6 > kFlatVolume * kFlatVolume * longest2 * longest2 * longest2)) {
    return false;
  }

  const double direction2 = glm::dot(ray.direction, ray.direction);
  double lo = startDepth;
  double hi = std::numeric_limits<double>::infinity();
  double atOrigin[4], perDepth[4], atVertex[4];
  for (int k = 0; k < 4; ++k) {
    const FacePlane plane = facePlane(p[(k + 1) % 4], p[(k + 2) % 4], p[(k + 3) % 4]);
    const double vertex = glm::dot(plane.normal, p[k] - plane.corner);
    if (vertex == 0.0) return false;
    const double sign = vertex > 0.0 ? 1.0 : -1.0;
    const glm::dvec3 fromCorner = ray.origin - plane.corner;
    double fo = sign * glm::dot(plane.normal, fromCorner);
    double fd = sign * glm::dot(plane.normal, ray.direction);
    const double normal2 = glm::dot(plane.normal, plane.normal);
    if (fd * fd <= kInPlane * kInPlane * normal2 * direction2) {
      // The same decision in every cell holding the face: all of it is computed from the plane.
      if (std::abs(fo) <= kInPlane * std::sqrt(normal2) * (glm::length(fromCorner) + plane.size)) {
        fo = 0.0;
        fd = 0.0;
      }
    }
    if (fd > 0.0) {
      lo = std::max(lo, -fo / fd);
    } else if (fd < 0.0) {
      hi = std::min(hi, -fo / fd);
    } else if (fo < 0.0 || (fo == 0.0 && !ownsPlanePoints(sign * plane.normal))) {
      return false;
    }
    if (!(lo < hi)) return false;
    atOrigin[k] = fo;
    perDepth[k] = fd;
    atVertex[k] = std::abs(vertex);
  }
  if (!std::isfinite(hi)) return false;
  // Barycentric weight k is the plane function of face k over its value at vertex k.
  const auto scalarAt = [&](double t) {
    double sum = 0.0;
    for (int k = 0; k < 4; ++k) sum += s[k] * ((atOrigin[k] + t * perDepth[k]) / atVertex[k]);
    return sum;
  };
  chord = {lo, hi, scalarAt(lo), scalarAt(hi)};
  return true;
}

void appendPieces(const ReferenceTransfer& transfer, const CellChord& chord,
                  std::vector<MediumPiece>& pieces) {
  const double invUnit = 1.0 / transfer.unitDistance();
  const auto add = [&](double t0, double s0, double t1, double s1) {
    if (!(t1 > t0)) return;
    const double tau0 = transfer.opacity(s0) * invUnit;
    const double tau1 = transfer.opacity(s1) * invUnit;
    if (tau0 == 0.0 && tau1 == 0.0) return;
    pieces.push_back({t0, t1, tau0, tau1, transfer.color(s0), transfer.color(s1)});
  };
  const std::vector<double>& breaks = transfer.breakpoints();
  const double lo = std::min(chord.s0, chord.s1);
  const double hi = std::max(chord.s0, chord.s1);
  auto first = std::upper_bound(breaks.begin(), breaks.end(), lo);
  auto last = std::lower_bound(breaks.begin(), breaks.end(), hi);
  if (!(hi > lo) || first >= last) {
    add(chord.t0, chord.s0, chord.t1, chord.s1);
    return;
  }
  // Breakpoints strictly inside the scalar range, in ray order.
  double t = chord.t0;
  double s = chord.s0;
  const double perScalar = (chord.t1 - chord.t0) / (chord.s1 - chord.s0);
  const auto cross = [&](double b) {
    const double tb = std::clamp(chord.t0 + (b - chord.s0) * perScalar, t, chord.t1);
    add(t, s, tb, b);
    t = tb;
    s = b;
  };
  if (chord.s1 > chord.s0) {
    for (auto it = first; it != last; ++it) cross(*it);
  } else {
    for (auto it = last; it != first;) cross(*--it);
  }
  add(t, s, chord.t1, chord.s1);
}

glm::dvec4 integratePieces(std::vector<MediumPiece>& pieces, double worldPerDepth,
                           TraceScratch& scratch) {
  RayLight light;
  if (pieces.empty()) return glm::dvec4(0.0);
  std::sort(pieces.begin(), pieces.end(), [](const MediumPiece& a, const MediumPiece& b) {
    return a.t0 < b.t0 || (a.t0 == b.t0 && a.t1 < b.t1);
  });
  std::vector<double>& depths = scratch.depths;
  depths.clear();
  for (const MediumPiece& m : pieces) {
    depths.push_back(m.t0);
    depths.push_back(m.t1);
  }
  std::sort(depths.begin(), depths.end());
  depths.erase(std::unique(depths.begin(), depths.end()), depths.end());
  std::vector<int32_t>& active = scratch.active;
  active.clear();
  std::size_t next = 0;
  // Between two consecutive end depths the same pieces are present throughout.
  for (std::size_t i = 0; i + 1 < depths.size() && light.transmittance > 1e-20L; ++i) {
    const double x = depths[i];
    const double y = depths[i + 1];
    active.erase(
        std::remove_if(active.begin(), active.end(), [&](int32_t m) { return pieces[m].t1 <= x; }),
        active.end());
    while (next < pieces.size() && pieces[next].t0 <= x) {
      if (pieces[next].t1 > x) active.push_back(static_cast<int32_t>(next));
      ++next;
    }
    if (active.empty()) continue;
    double tau[3] = {0, 0, 0};
    glm::dvec3 emit[3] = {glm::dvec3(0.0), glm::dvec3(0.0), glm::dvec3(0.0)};
    const double at[3] = {x, 0.5 * (x + y), y};
    for (const int32_t index : active) {
      const MediumPiece& m = pieces[static_cast<std::size_t>(index)];
      for (int k = 0; k < 3; ++k) {
        const double w = (at[k] - m.t0) / (m.t1 - m.t0);
        const double tauK = m.tau0 + w * (m.tau1 - m.tau0);
        tau[k] += tauK;
        emit[k] += tauK * (m.color0 + w * (m.color1 - m.color0));
      }
    }
    addPolynomialInterval((y - x) * worldPerDepth, tau[0], tau[2], emit[0], emit[1], emit[2],
                          light);
    ++scratch.intervals;
  }
  return glm::dvec4(static_cast<double>(light.r), static_cast<double>(light.g),
                    static_cast<double>(light.b), static_cast<double>(1.0L - light.transmittance));
}

void traceBin(const TraceContext& context, int binX, int binY, TraceScratch& scratch,
              Image& image) {
  const ReferenceMesh& mesh = *context.mesh;
  const View& view = *context.view;
  const CellBins& bins = *context.bins;
  const std::size_t bin = static_cast<std::size_t>(binY) * bins.binsX + binX;
  const int32_t* binCells = bins.cells.data() + bins.offsets[bin];
  const int64_t binCellCount = bins.offsets[bin + 1] - bins.offsets[bin];
  if (binCellCount == 0 && bins.everywhere.empty()) return;
  // Perspective rays are half-lines from the eye; only depths >= nearDepth are seen.
  const double startDepth = view.parallel() ? view.nearDepth() : std::max(view.nearDepth(), 0.0);

  const int x0 = binX * bins.binSizePx;
  const int y0 = binY * bins.binSizePx;
  const int x1 = std::min(view.widthPx(), x0 + bins.binSizePx);
  const int y1 = std::min(view.heightPx(), y0 + bins.binSizePx);
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      const Ray ray = view.pixelRay(x, y);
      scratch.pieces.clear();
      const auto test = [&](int32_t cell) {
        CellChord chord;
        if (!cellChord(mesh, cell, ray, startDepth, chord)) return;
        ++scratch.chords;
        appendPieces(*context.transfer, chord, scratch.pieces);
      };
      for (int64_t k = 0; k < binCellCount; ++k) test(binCells[k]);
      for (const int32_t cell : bins.everywhere) test(cell);
      if (scratch.pieces.empty()) continue;
      image.at(x, y) =
          glm::vec4(integratePieces(scratch.pieces, glm::length(ray.direction), scratch));
    }
  }
}

}  // namespace vf::detail
