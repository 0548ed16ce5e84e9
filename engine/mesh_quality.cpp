// analyzeMeshQuality: per-tet measures, duplicated vertices, folds, non-conforming boundary faces
// and the overlap lattice.
//
// Understanding:
// - Per tet (one parallel pass): the signed volume, the radius ratio 3 det^2 / (A |N|) (det the
//   triple product of the edges from vertex 0, A the summed face areas, N the circumcentre
//   numerator |a|^2 (b x c) + |b|^2 (c x a) + |c|^2 (a x b)), repeated indices.
// - Duplicated vertices: the exact coordinate bits (with -0 folded to +0) sorted with the index;
//   equal neighbours are duplicates. O(n log n), no tolerance.
// - Folds: an interior face whose two tets have their opposite vertices on the same side.
// - Non-conforming faces: a boundary face inside the mesh has a partner boundary face that is
//   coplanar, faces it and overlaps it. Boundary faces are grouped by a coarse key of their
//   outward plane (normal and offset binned); a face looks up the groups its negated plane may
//   fall in (the neighbouring bin too when it is within tolerance of a bin edge), which links
//   pairs of groups. Per linked pair, one side goes into a 2D grid in the plane and the other side
//   queries it; candidates pass exact tests (both ways within kPlaneRel of the other's plane,
//   normals opposite, clipped overlap area above a tolerance).
// - Overlap: the divergence theorem cannot see it (on any closed oriented boundary the enclosed
//   volume equals the summed cell volumes), so the cover count (how many tets contain a point) is
//   integrated along a lattice of parallel rays along z. Every tet's surface, oriented outward,
//   has winding number 1 inside it, so the count is the sum of those windings; faces where the
//   outward orientations of their tets cancel (conforming interior faces) drop out, leaving the
//   boundary, folds (counted twice) and non-manifold faces with their net count. A ray collects
//   its crossings of those faces (a top-left rule on edges and vertices, with edge values computed
//   identically for both faces of an edge, so no crossing is lost or doubled), sorts them by depth
//   and sums the length where the count exceeds 1. The cost is that of the boundary (of every face
//   for a tet soup), not of the tets. Rays go in bands of rows so that memory is one band's
//   crossings per thread. The lattice's own estimate of the summed volume is returned to show its
//   error.
#include "engine/mesh_quality.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_reduce.h>
#include <oneapi/tbb/parallel_sort.h>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "engine/threads.h"

namespace vf {
namespace {

// As in the header: flatter tets (relative to their longest edge) have no reliable orientation.
constexpr double kDegenerateRelVolume = 1e-7;
// Coplanarity tolerance relative to the largest coordinate magnitude: about 8 float ulps, so
// vertices that lie on one plane before rounding to float stay within it.
constexpr double kPlaneRel = 1e-6;
// Plane keys: normal components in bins of 1/64, offsets (from the bounds' centre) in bins of
// 1/256 of the bounds' diagonal. Only candidates come from the keys; exact tests decide.
constexpr double kNormalBins = 64.0;
constexpr double kOffsetBins = 256.0;
// The smallest normal uncertainty assumed for a face (coplanar float faces agree far better).
constexpr double kNormalTolerance = 1e-3;
// Overlaps smaller than this fraction of the smaller face are edge contacts, not overlaps.
constexpr double kOverlapAreaRel = 1e-6;
constexpr std::size_t kGrain = 4096;
// Lattice rows are cast in about this many bands.
constexpr int kTargetBands = 256;

using Vec2 = glm::dvec2;

glm::dvec3 at(const TetMesh& mesh, int32_t v) {
  return glm::dvec3(mesh.positions[v]);
}

double cross2(Vec2 a, Vec2 b) {
  return a.x * b.y - a.y * b.x;
}

struct Bounds {
  glm::dvec3 lo{0.0};
  glm::dvec3 hi{0.0};
};

Bounds boundsOf(const TetMesh& mesh) {
  // Over the finite positions only: tets touching the others are not usable (see tallyTets).
  Bounds b;
  bool first = true;
  for (const auto& p : mesh.positions) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    b.lo = first ? glm::dvec3(p) : glm::min(b.lo, glm::dvec3(p));
    b.hi = first ? glm::dvec3(p) : glm::max(b.hi, glm::dvec3(p));
    first = false;
  }
  return b;
}

// World distance within which points count as on a plane (see kPlaneRel).
double planeTolerance(const Bounds& b) {
  return kPlaneRel * std::max({glm::length(b.lo), glm::length(b.hi), glm::length(b.hi - b.lo)});
}

struct TetTally {
  std::size_t positive = 0;
  std::size_t negative = 0;
  std::size_t degenerate = 0;
  std::size_t zeroVolume = 0;
  std::size_t repeated = 0;
  std::size_t slivers = 0;
  double sumAbs = 0.0;
  double minRatio = 1.0;

  void add(const TetTally& o) {
    positive += o.positive;
    negative += o.negative;
    degenerate += o.degenerate;
    zeroVolume += o.zeroVolume;
    repeated += o.repeated;
    slivers += o.slivers;
    sumAbs += o.sumAbs;
    minRatio = std::min(minRatio, o.minRatio);
  }
};

double radiusRatio(const std::array<glm::dvec3, 4>& p) {
  const glm::dvec3 a = p[1] - p[0], b = p[2] - p[0], c = p[3] - p[0];
  const glm::dvec3 bc = glm::cross(b, c), ca = glm::cross(c, a), ab = glm::cross(a, b);
  const double det = glm::dot(a, bc);
  const glm::dvec3 n = glm::dot(a, a) * bc + glm::dot(b, b) * ca + glm::dot(c, c) * ab;
  const double area = 0.5 * (glm::length(bc) + glm::length(ca) + glm::length(ab) +
                             glm::length(glm::cross(b - a, c - a)));
  const double denom = area * glm::length(n);
  return denom > 0.0 ? 3.0 * det * det / denom : 0.0;
}

// Per tet: orientation, zero volume, radius ratio; `usable` marks tets with a reliable shape
// (finite, neither zero-volume nor degenerate), the only ones the face and lattice tests look at.
TetTally tallyTets(const TetMesh& mesh, double zeroVolume, double sliverRatio,
                   std::vector<uint8_t>& usable) {
  usable.assign(mesh.tetCount(), 0);
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, mesh.tetCount(), kGrain), TetTally{},
      [&](const tbb::blocked_range<std::size_t>& r, TetTally acc) {
        for (std::size_t t = r.begin(); t != r.end(); ++t) {
          const Tet& tet = mesh.tets[t];
          bool repeated = false;
          std::array<glm::dvec3, 4> p;
          for (int i = 0; i < 4; ++i) {
            p[i] = at(mesh, tet[i]);
            for (int j = 0; j < i; ++j) repeated = repeated || tet[i] == tet[j];
          }
          const double v = glm::dot(p[1] - p[0], glm::cross(p[2] - p[0], p[3] - p[0])) / 6.0;
          double longest = 0.0;
          for (int i = 0; i < 4; ++i) {
            for (int j = i + 1; j < 4; ++j) longest = std::max(longest, glm::length(p[i] - p[j]));
          }
          acc.sumAbs += std::fabs(v);
          const bool degenerate =
              std::fabs(6.0 * v) <= kDegenerateRelVolume * longest * longest * longest;
          if (degenerate) {
            ++acc.degenerate;
          } else if (v > 0.0) {
            ++acc.positive;
          } else {
            ++acc.negative;
          }
          if (repeated) ++acc.repeated;
          if (repeated || std::fabs(v) <= zeroVolume) {
            ++acc.zeroVolume;
            continue;
          }
          const double ratio = radiusRatio(p);
          acc.minRatio = std::min(acc.minRatio, ratio);
          if (ratio < sliverRatio) ++acc.slivers;
          // Non-finite (or overflowing) coordinates give a non-finite volume or edge.
          if (!degenerate && std::isfinite(v) && std::isfinite(longest)) usable[t] = 1;
        }
        return acc;
      },
      [](TetTally a, const TetTally& b) {
        a.add(b);
        return a;
      });
}

// Vertices no tet names (indices are checked by buildTopology before this runs).
std::size_t unusedVertexCount(const TetMesh& mesh) {
  std::vector<uint8_t> used(mesh.vertexCount(), 0);
  for (const Tet& tet : mesh.tets) {
    for (const int32_t v : tet) used[static_cast<std::size_t>(v)] = 1;
  }
  return static_cast<std::size_t>(std::count(used.begin(), used.end(), uint8_t{0}));
}

std::size_t duplicatedVertices(const TetMesh& mesh) {
  struct Key {
    std::array<uint32_t, 3> bits;
    int32_t index;
  };
  std::vector<Key> keys(mesh.vertexCount());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, keys.size(), kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t v = r.begin(); v != r.end(); ++v) {
                        Key& k = keys[v];
                        for (int c = 0; c < 3; ++c) {
                          float x = mesh.positions[v][c];
                          if (x == 0.0f) x = 0.0f;  // -0 and +0 are the same point
                          k.bits[c] = std::bit_cast<uint32_t>(x);
                        }
                        k.index = static_cast<int32_t>(v);
                      }
                    });
  tbb::parallel_sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
    return a.bits != b.bits ? a.bits < b.bits : a.index < b.index;
  });
  std::size_t duplicates = 0;
  for (std::size_t i = 1; i < keys.size(); ++i) duplicates += keys[i].bits == keys[i - 1].bits;
  return duplicates;
}

// The local index (opposite vertex) of face f in tet `cell`.
int localFace(const MeshTopology& topo, int32_t cell, int32_t face) {
  for (int k = 0; k < 4; ++k) {
    if (topo.cellFaces[cell][k] == face) return k;
  }
  return -1;
}

std::size_t foldedFaces(const TetMesh& mesh, const MeshTopology& topo,
                        const std::vector<uint8_t>& usable) {
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, topo.faces.size(), kGrain), std::size_t{0},
      [&](const tbb::blocked_range<std::size_t>& r, std::size_t folded) {
        for (std::size_t f = r.begin(); f != r.end(); ++f) {
          const auto [c0, c1] = topo.faceCells[f];
          if (c1 < 0 || !usable[c0] || !usable[c1]) continue;
          const auto face = static_cast<int32_t>(f);
          const int k0 = localFace(topo, c0, face), k1 = localFace(topo, c1, face);
          if (k0 < 0 || k1 < 0) continue;
          const TriFace& t = topo.faces[f];
          const glm::dvec3 a = at(mesh, t[0]);
          const glm::dvec3 n = glm::cross(at(mesh, t[1]) - a, at(mesh, t[2]) - a);
          const double s0 = glm::dot(n, at(mesh, mesh.tets[c0][k0]) - a);
          const double s1 = glm::dot(n, at(mesh, mesh.tets[c1][k1]) - a);
          if (s0 * s1 > 0.0) ++folded;
        }
        return folded;
      },
      std::plus<>());
}

// A boundary face with its outward orientation (vertices counter-clockwise seen from outside).
struct OrientedFace {
  std::array<glm::dvec3, 3> p;
  glm::dvec3 normal;  // unit, outward
  double area = 0.0;
  double maxEdge = 0.0;
};

OrientedFace orientedFace(const TetMesh& mesh, const MeshTopology& topo, int32_t face) {
  OrientedFace o;
  const TriFace& t = topo.faces[face];
  for (int i = 0; i < 3; ++i) o.p[i] = at(mesh, t[i]);
  const int32_t cell = topo.faceCells[face][0];
  const int k = localFace(topo, cell, face);
  glm::dvec3 n = glm::cross(o.p[1] - o.p[0], o.p[2] - o.p[0]);
  if (k >= 0 && glm::dot(n, at(mesh, mesh.tets[cell][k]) - o.p[0]) > 0.0) {
    std::swap(o.p[1], o.p[2]);
    n = -n;
  }
  const double len = glm::length(n);
  o.area = 0.5 * len;
  o.normal = len > 0.0 ? n / len : glm::dvec3(0.0);
  for (int i = 0; i < 3; ++i)
    o.maxEdge = std::max(o.maxEdge, glm::length(o.p[i] - o.p[(i + 1) % 3]));
  return o;
}

struct PlaneKeying {
  glm::dvec3 centre;
  double offsetBin;  // world length of one offset bin
  double planeTol;   // world distance

  // Bins of value v (in bin units) within tol (bin units) of it: one, or two near a bin edge.
  static int binsOf(double v, double tol, std::array<int64_t, 2>& out) {
    const auto a = static_cast<int64_t>(std::floor(v - tol));
    const auto b = static_cast<int64_t>(std::floor(v + tol));
    out[0] = a;
    out[1] = b;
    return a == b ? 1 : 2;
  }

  static uint64_t pack(const std::array<int64_t, 4>& q) {
    // Normal bins lie in [-64, 64], offset bins in [-kOffsetBins, kOffsetBins] (the offset from
    // the centre is at most half the diagonal); 12 bits each after the shift.
    uint64_t key = 0;
    for (int i = 0; i < 4; ++i) key = (key << 12) | (static_cast<uint64_t>(q[i] + 1024) & 0xfffu);
    return key;
  }

  uint64_t key(const OrientedFace& f) const {
    const double d = glm::dot(f.normal, f.p[0] - centre) / offsetBin;
    return pack({static_cast<int64_t>(std::floor(f.normal.x * kNormalBins)),
                 static_cast<int64_t>(std::floor(f.normal.y * kNormalBins)),
                 static_cast<int64_t>(std::floor(f.normal.z * kNormalBins)),
                 static_cast<int64_t>(std::floor(d))});
  }

  // Keys the plane of a face facing f, coplanar with it, may have.
  int oppositeKeys(const OrientedFace& f, std::array<uint64_t, 16>& out) const {
    const double minHeight = 2.0 * f.area / f.maxEdge;
    const double normalTol =
        std::min(0.5 / kNormalBins, kNormalTolerance + 4.0 * planeTol / minHeight);
    const double offsetTol =
        std::min(0.5, (planeTol + 2.0 * normalTol * glm::length(f.p[0] - centre)) / offsetBin);
    std::array<std::array<int64_t, 2>, 4> bins;
    std::array<int, 4> count;
    for (int c = 0; c < 3; ++c)
      count[c] = binsOf(-f.normal[c] * kNormalBins, normalTol * kNormalBins, bins[c]);
    count[3] = binsOf(-glm::dot(f.normal, f.p[0] - centre) / offsetBin, offsetTol, bins[3]);
    int n = 0;
    for (int a = 0; a < count[0]; ++a) {
      for (int b = 0; b < count[1]; ++b) {
        for (int c = 0; c < count[2]; ++c) {
          for (int d = 0; d < count[3]; ++d) {
            out[n++] = pack({bins[0][a], bins[1][b], bins[2][c], bins[3][d]});
          }
        }
      }
    }
    return n;
  }
};

// Area of the intersection of two 2D triangles (Sutherland-Hodgman, clip counter-clockwise).
double overlapArea(std::array<Vec2, 3> subject, std::array<Vec2, 3> clip) {
  if (cross2(clip[1] - clip[0], clip[2] - clip[0]) < 0.0) std::swap(clip[1], clip[2]);
  std::array<Vec2, 12> poly{}, next{};
  int n = 3;
  for (int i = 0; i < 3; ++i) poly[i] = subject[i];
  for (int e = 0; e < 3 && n > 0; ++e) {
    const Vec2 a = clip[e], b = clip[(e + 1) % 3];
    auto side = [&](Vec2 q) { return cross2(b - a, q - a); };
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const Vec2 p = poly[i], q = poly[(i + 1) % n];
      const double sp = side(p), sq = side(q);
      if (sp >= 0.0) next[m++] = p;
      if ((sp >= 0.0) != (sq >= 0.0)) next[m++] = p + (q - p) * (sp / (sp - sq));
    }
    n = m;
    poly = next;
  }
  double area = 0.0;
  for (int i = 0; i < n; ++i) area += cross2(poly[i], poly[(i + 1) % n]);
  return 0.5 * std::fabs(area);
}

struct Group {
  uint64_t key;
  std::size_t begin, end;  // into the sorted entries
};

struct Entry {
  uint64_t key;
  int32_t face;
};

struct NonConforming {
  std::size_t faces = 0;
  double area = 0.0;
};

// One linked pair of plane groups: B's faces go into a grid in the plane, A's query it.
double matchGroups(const TetMesh& mesh, const MeshTopology& topo, const std::vector<Entry>& entries,
                   const Group& ga, const Group& gb, double planeTol,
                   std::vector<std::atomic<uint8_t>>& flagged) {
  const OrientedFace first = orientedFace(mesh, topo, entries[ga.begin].face);
  int axis = 0;
  for (int c = 1; c < 3; ++c) {
    if (std::fabs(first.normal[c]) > std::fabs(first.normal[axis])) axis = c;
  }
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  auto project = [&](const OrientedFace& f) {
    return std::array<Vec2, 3>{Vec2(f.p[0][u], f.p[0][v]), Vec2(f.p[1][u], f.p[1][v]),
                               Vec2(f.p[2][u], f.p[2][v])};
  };
  auto boxOf = [](const std::array<Vec2, 3>& t) {
    return std::pair{glm::min(glm::min(t[0], t[1]), t[2]), glm::max(glm::max(t[0], t[1]), t[2])};
  };
  Vec2 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (const Group* g : {&ga, &gb}) {
    for (std::size_t i = g->begin; i < g->end; ++i) {
      const auto [blo, bhi] = boxOf(project(orientedFace(mesh, topo, entries[i].face)));
      lo = glm::min(lo, blo);
      hi = glm::max(hi, bhi);
    }
  }
  const auto count = static_cast<double>((ga.end - ga.begin) + (gb.end - gb.begin));
  const Vec2 extent = hi - lo;
  const double cell =
      std::max(std::sqrt(extent.x * extent.y / count), std::max(extent.x, extent.y) / 4096.0);
  constexpr int kMaxCells = 4096;
  const int nx = cell > 0.0 ? std::clamp(static_cast<int>(extent.x / cell) + 1, 1, kMaxCells) : 1;
  const int ny = cell > 0.0 ? std::clamp(static_cast<int>(extent.y / cell) + 1, 1, kMaxCells) : 1;
  auto cellRange = [&](const std::pair<Vec2, Vec2>& box) {
    auto index = [&](double x, double o, double w, int n) {
      return w > 0.0 ? std::clamp(static_cast<int>((x - o) / w * n), 0, n - 1) : 0;
    };
    return std::array<int, 4>{
        index(box.first.x, lo.x, extent.x, nx), index(box.first.y, lo.y, extent.y, ny),
        index(box.second.x, lo.x, extent.x, nx), index(box.second.y, lo.y, extent.y, ny)};
  };
  // CSR grid of B's faces (by entry index).
  std::vector<int64_t> start(static_cast<std::size_t>(nx) * ny + 1, 0);
  std::vector<std::array<int, 4>> rangeB(gb.end - gb.begin);
  for (std::size_t i = gb.begin; i < gb.end; ++i) {
    const auto r = cellRange(boxOf(project(orientedFace(mesh, topo, entries[i].face))));
    rangeB[i - gb.begin] = r;
    for (int y = r[1]; y <= r[3]; ++y) {
      for (int x = r[0]; x <= r[2]; ++x) ++start[static_cast<std::size_t>(y) * nx + x + 1];
    }
  }
  for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  std::vector<int64_t> fill(start.begin(), start.end() - 1);
  std::vector<std::size_t> cells(static_cast<std::size_t>(start.back()));
  for (std::size_t i = gb.begin; i < gb.end; ++i) {
    const auto& r = rangeB[i - gb.begin];
    for (int y = r[1]; y <= r[3]; ++y) {
      for (int x = r[0]; x <= r[2]; ++x) cells[fill[static_cast<std::size_t>(y) * nx + x]++] = i;
    }
  }
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(ga.begin, ga.end, 256), 0.0,
      [&](const tbb::blocked_range<std::size_t>& rr, double sum) {
        for (std::size_t ia = rr.begin(); ia != rr.end(); ++ia) {
          const OrientedFace fa = orientedFace(mesh, topo, entries[ia].face);
          const auto ta = project(fa);
          const auto ra = cellRange(boxOf(ta));
          for (int y = ra[1]; y <= ra[3]; ++y) {
            for (int x = ra[0]; x <= ra[2]; ++x) {
              const std::size_t c = static_cast<std::size_t>(y) * nx + x;
              for (int64_t k = start[c]; k < start[c + 1]; ++k) {
                const std::size_t ib = cells[k];
                const auto& rb = rangeB[ib - gb.begin];
                // Test each pair once: in the first cell both cover.
                if (x != std::max(ra[0], rb[0]) || y != std::max(ra[1], rb[1])) continue;
                const OrientedFace fb = orientedFace(mesh, topo, entries[ib].face);
                if (glm::dot(fa.normal, fb.normal) > -0.5) continue;
                bool coplanar = true;
                for (int i = 0; i < 3 && coplanar; ++i) {
                  coplanar = std::fabs(glm::dot(fa.normal, fb.p[i] - fa.p[0])) <= planeTol &&
                             std::fabs(glm::dot(fb.normal, fa.p[i] - fb.p[0])) <= planeTol;
                }
                if (!coplanar) continue;
                const double area = overlapArea(ta, project(fb)) / std::fabs(fa.normal[axis]);
                const double minArea = std::min(fa.area, fb.area);
                const double tol =
                    std::min(0.1 * minArea, std::max(kOverlapAreaRel * minArea,
                                                     planeTol * std::max(fa.maxEdge, fb.maxEdge)));
                if (!(area > tol)) continue;
                sum += area;
                flagged[ia].store(1, std::memory_order_relaxed);
                flagged[ib].store(1, std::memory_order_relaxed);
              }
            }
          }
        }
        return sum;
      },
      std::plus<>());
}

NonConforming nonConformingFaces(const TetMesh& mesh, const MeshTopology& topo,
                                 const std::vector<uint8_t>& usable, const Bounds& bounds) {
  NonConforming out;
  const double diagonal = glm::length(bounds.hi - bounds.lo);
  if (diagonal <= 0.0) return out;
  PlaneKeying keying{0.5 * (bounds.lo + bounds.hi), diagonal / kOffsetBins, planeTolerance(bounds)};

  std::vector<int32_t> boundary;
  for (std::size_t f = 0; f < topo.faces.size(); ++f) {
    if (topo.faceCells[f][1] < 0 && usable[topo.faceCells[f][0]])
      boundary.push_back(static_cast<int32_t>(f));
  }
  std::vector<Entry> entries(boundary.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, boundary.size(), kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        const OrientedFace f = orientedFace(mesh, topo, boundary[i]);
                        entries[i] = {
                            f.area > 0.0 ? keying.key(f) : std::numeric_limits<uint64_t>::max(),
                            boundary[i]};
                      }
                    });
  std::vector<int32_t>().swap(boundary);
  tbb::parallel_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return a.key != b.key ? a.key < b.key : a.face < b.face;
  });
  while (!entries.empty() && entries.back().key == std::numeric_limits<uint64_t>::max())
    entries.pop_back();
  std::vector<Group> groups;
  for (std::size_t i = 0; i < entries.size();) {
    std::size_t j = i;
    while (j < entries.size() && entries[j].key == entries[i].key) ++j;
    groups.push_back({entries[i].key, i, j});
    i = j;
  }
  auto groupOf = [&](uint64_t key) -> int64_t {
    const auto it = std::lower_bound(groups.begin(), groups.end(), key,
                                     [](const Group& g, uint64_t k) { return g.key < k; });
    return it != groups.end() && it->key == key ? it - groups.begin() : -1;
  };

  // Linked pairs of groups (smaller index first).
  PerThread<std::vector<std::pair<int64_t, int64_t>>> linksPerThread;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, groups.size(), 16),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      auto& links = linksPerThread.local();
                      for (std::size_t g = r.begin(); g != r.end(); ++g) {
                        std::vector<int64_t> seen;
                        for (std::size_t i = groups[g].begin; i < groups[g].end; ++i) {
                          std::array<uint64_t, 16> keys;
                          const int n =
                              keying.oppositeKeys(orientedFace(mesh, topo, entries[i].face), keys);
                          for (int k = 0; k < n; ++k) {
                            const int64_t other = groupOf(keys[k]);
                            if (other < 0 || other == static_cast<int64_t>(g)) continue;
                            if (std::find(seen.begin(), seen.end(), other) != seen.end()) continue;
                            seen.push_back(other);
                            const auto self = static_cast<int64_t>(g);
                            links.emplace_back(std::min(self, other), std::max(self, other));
                          }
                        }
                      }
                    });
  std::vector<std::pair<int64_t, int64_t>> links;
  linksPerThread.forEach([&](auto& l) { links.insert(links.end(), l.begin(), l.end()); });
  std::sort(links.begin(), links.end());
  links.erase(std::unique(links.begin(), links.end()), links.end());

  std::vector<std::atomic<uint8_t>> flagged(entries.size());
  for (auto& f : flagged) f.store(0, std::memory_order_relaxed);
  std::vector<double> pairArea(links.size(), 0.0);
  tbb::parallel_for(std::size_t{0}, links.size(), [&](std::size_t l) {
    pairArea[l] = matchGroups(mesh, topo, entries, groups[links[l].first], groups[links[l].second],
                              keying.planeTol, flagged);
  });
  for (double a : pairArea) out.area += a;
  for (const auto& f : flagged) out.faces += f.load(std::memory_order_relaxed);
  return out;
}

struct LatticeResult {
  double overlap = 0.0;
  double volume = 0.0;
  double spacing = 0.0;
  std::size_t rays = 0;
};

// Net outward count of each face over the usable tets sharing it, relative to the normal
// cross(p1 - p0, p2 - p0) in topology vertex order: 0 for a conforming interior face, +-1 on the
// boundary, +-2 for a fold, anything for a non-manifold face.
std::vector<int16_t> netWeights(const TetMesh& mesh, const MeshTopology& topo,
                                const std::vector<uint8_t>& usable) {
  auto outward = [&](int32_t cell, int32_t face) -> int16_t {
    const int k = localFace(topo, cell, face);
    if (k < 0 || !usable[cell]) return 0;
    const TriFace& t = topo.faces[face];
    const glm::dvec3 a = at(mesh, t[0]);
    const glm::dvec3 n = glm::cross(at(mesh, t[1]) - a, at(mesh, t[2]) - a);
    return glm::dot(n, at(mesh, mesh.tets[cell][k]) - a) > 0.0 ? -1 : 1;
  };
  std::vector<int16_t> net(topo.faces.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, topo.faces.size(), kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t f = r.begin(); f != r.end(); ++f) {
                        const auto face = static_cast<int32_t>(f);
                        for (int32_t cell : topo.faceCells[f]) {
                          if (cell >= 0)
                            net[f] = static_cast<int16_t>(net[f] + outward(cell, face));
                        }
                      }
                    });
  if (topo.nonManifoldFaceCount > 0) {
    // The topology keeps two cells per face; the others are found from the cells' side.
    for (std::size_t c = 0; c < mesh.tetCount(); ++c) {
      const auto cell = static_cast<int32_t>(c);
      for (int32_t face : topo.cellFaces[c]) {
        if (topo.faceCells[face][0] != cell && topo.faceCells[face][1] != cell)
          net[face] = static_cast<int16_t>(net[face] + outward(cell, face));
      }
    }
  }
  return net;
}

// A face that changes the cover count, projected along z: vertices in coordinate order (so that
// coincident faces compute identical depths and edge values), `delta` the change of the count
// when a +z ray crosses it.
struct NetFace {
  std::array<glm::dvec3, 3> p;
  int delta = 0;
};

// What the lattice keeps per net face (positions are looked up again when the face is cast).
struct NetFaceId {
  int32_t face;
  int32_t net;
};

bool coordinateLess(const glm::dvec3& a, const glm::dvec3& b) {
  return a.x != b.x ? a.x < b.x : a.y != b.y ? a.y < b.y : a.z < b.z;
}

// The edge function of (a, b) at q, computed from the endpoints in coordinate order so that the
// two faces sharing an edge get the same value up to sign.
double edgeValue(const glm::dvec3& a, const glm::dvec3& b, Vec2 q) {
  if (coordinateLess(b, a)) return -edgeValue(b, a, q);
  return (b.x - a.x) * (q.y - a.y) - (b.y - a.y) * (q.x - a.x);
}

// The face in coordinate order; delta 0 when it is edge-on (its line is covered by its
// neighbours' edges). The sort's parity carries the orientation of the topology's vertex order.
NetFace makeNetFace(const TetMesh& mesh, const MeshTopology& topo, NetFaceId id) {
  NetFace f;
  for (int i = 0; i < 3; ++i) f.p[i] = at(mesh, topo.faces[id.face][i]);
  int parity = 1;
  for (auto [i, j] : {std::pair{0, 1}, std::pair{1, 2}, std::pair{0, 1}}) {
    if (coordinateLess(f.p[j], f.p[i])) {
      std::swap(f.p[i], f.p[j]);
      parity = -parity;
    }
  }
  const double area2 = edgeValue(f.p[0], f.p[1], Vec2(f.p[2]));
  if (area2 == 0.0) return f;
  // The topology-order normal's z has the sign parity * area2; outward along -z (net > 0 with
  // that z negative) is where a +z ray enters.
  f.delta = parity * area2 < 0.0 ? id.net : -id.net;
  return f;
}

// Whether q is inside the projected face, with a top-left rule on edges and vertices, so that
// faces tiling a region in projection count each ray exactly once. Also returns the depth.
bool crosses(const NetFace& f, Vec2 q, double& z) {
  const double area2 = edgeValue(f.p[0], f.p[1], Vec2(f.p[2]));
  if (area2 == 0.0) return false;
  const double orientation = area2 > 0.0 ? 1.0 : -1.0;
  std::array<double, 3> w;
  for (int e = 0; e < 3; ++e) {
    const glm::dvec3& a = f.p[(e + 1) % 3];
    const glm::dvec3& b = f.p[(e + 2) % 3];
    w[e] = orientation * edgeValue(a, b, q);
    if (w[e] < 0.0) return false;
    if (w[e] == 0.0) {
      // Edge a -> b of the counter-clockwise order: included when it runs down, or right.
      const Vec2 d = orientation > 0.0 ? Vec2(b - a) : Vec2(a - b);
      if (!(d.y < 0.0 || (d.y == 0.0 && d.x > 0.0))) return false;
    }
  }
  const double sum = w[0] + w[1] + w[2];
  z = (w[0] * f.p[0].z + w[1] * f.p[1].z + w[2] * f.p[2].z) / sum;
  return true;
}

LatticeResult overlapLattice(const TetMesh& mesh, const MeshTopology& topo,
                             const std::vector<uint8_t>& usable, const Bounds& bounds,
                             int targetRays) {
  LatticeResult out;
  const glm::dvec3 extent = bounds.hi - bounds.lo;
  if (mesh.tets.empty() || !(extent.x > 0.0) || !(extent.y > 0.0) || targetRays <= 0) return out;
  const std::vector<int16_t> net = netWeights(mesh, topo, usable);
  std::vector<NetFaceId> faces;
  for (std::size_t f = 0; f < net.size(); ++f) {
    if (net[f] != 0) faces.push_back({static_cast<int32_t>(f), net[f]});
  }

  const double h = std::sqrt(extent.x * extent.y / targetRays);
  const int nx = std::max(1, static_cast<int>(std::ceil(extent.x / h)));
  const int ny = std::max(1, static_cast<int>(std::ceil(extent.y / h)));
  out.spacing = h;
  out.rays = static_cast<std::size_t>(nx) * ny;
  const int bandRows = std::max(1, ny / kTargetBands);
  const int bands = (ny + bandRows - 1) / bandRows;
  // Rays at lo + (i + 1/2) h: the lattice indices whose ray lies in [a, b].
  auto firstRay = [&](double a, double o, int n) {
    return std::clamp(static_cast<int>(std::ceil((a - o) / h - 0.5)), 0, n);
  };
  auto lastRay = [&](double b, double o, int n) {
    return std::clamp(static_cast<int>(std::floor((b - o) / h - 0.5)), -1, n - 1);
  };
  auto rowsOf = [&](const NetFace& f) {
    const double y0 = std::min({f.p[0].y, f.p[1].y, f.p[2].y});
    const double y1 = std::max({f.p[0].y, f.p[1].y, f.p[2].y});
    return std::pair{firstRay(y0, bounds.lo.y, ny), lastRay(y1, bounds.lo.y, ny)};
  };
  std::vector<int64_t> bandStart(bands + 1, 0);
  for (const NetFaceId& id : faces) {
    const auto [j0, j1] = rowsOf(makeNetFace(mesh, topo, id));
    for (int b = j0 / bandRows; j0 <= j1 && b <= j1 / bandRows; ++b) ++bandStart[b + 1];
  }
  for (int b = 0; b < bands; ++b) bandStart[b + 1] += bandStart[b];
  std::vector<int64_t> cursor(bandStart.begin(), bandStart.end() - 1);
  std::vector<int32_t> bandFaces(static_cast<std::size_t>(bandStart[bands]));
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const auto [j0, j1] = rowsOf(makeNetFace(mesh, topo, faces[i]));
    for (int b = j0 / bandRows; j0 <= j1 && b <= j1 / bandRows; ++b)
      bandFaces[cursor[b]++] = static_cast<int32_t>(i);
  }

  struct Event {
    int64_t ray;
    double z;
    int delta;
  };
  PerThread<std::vector<Event>> eventsPerThread;
  std::vector<std::pair<double, double>> perBand(bands);
  tbb::parallel_for(0, bands, [&](int b) {
    std::vector<Event>& events = eventsPerThread.local();
    events.clear();
    const int rowBegin = b * bandRows, rowEnd = std::min(ny, rowBegin + bandRows);
    for (int64_t e = bandStart[b]; e < bandStart[b + 1]; ++e) {
      const NetFace f = makeNetFace(mesh, topo, faces[bandFaces[e]]);
      if (f.delta == 0) continue;
      const auto [j0, j1] = rowsOf(f);
      const int i0 = firstRay(std::min({f.p[0].x, f.p[1].x, f.p[2].x}), bounds.lo.x, nx);
      const int i1 = lastRay(std::max({f.p[0].x, f.p[1].x, f.p[2].x}), bounds.lo.x, nx);
      for (int j = std::max(j0, rowBegin); j <= std::min(j1, rowEnd - 1); ++j) {
        for (int i = i0; i <= i1; ++i) {
          const Vec2 q(bounds.lo.x + (i + 0.5) * h, bounds.lo.y + (j + 0.5) * h);
          double z = 0.0;
          if (crosses(f, q, z)) events.push_back({static_cast<int64_t>(j) * nx + i, z, f.delta});
        }
      }
    }
    std::sort(events.begin(), events.end(), [](const Event& x, const Event& y) {
      return x.ray != y.ray ? x.ray < y.ray : x.z != y.z ? x.z < y.z : x.delta < y.delta;
    });
    double overlap = 0.0, length = 0.0;
    for (std::size_t i = 0; i < events.size();) {
      int cover = 0;
      double last = events[i].z;
      std::size_t j = i;
      for (; j < events.size() && events[j].ray == events[i].ray; ++j) {
        const double d = events[j].z - last;
        if (cover > 1) overlap += (cover - 1) * d;
        if (cover > 0) length += cover * d;
        cover += events[j].delta;
        last = events[j].z;
      }
      i = j;
    }
    perBand[b] = {overlap, length};
  });
  for (const auto& [overlap, length] : perBand) {
    out.overlap += overlap * h * h;
    out.volume += length * h * h;
  }
  return out;
}

}  // namespace

MeshQuality analyzeMeshQuality(const TetMesh& mesh, const MeshTopology& topology,
                               const MeshQualityOptions& options) {
  MeshQuality q;
  const Bounds bounds = boundsOf(mesh);
  const glm::dvec3 extent = bounds.hi - bounds.lo;
  const double scale = std::max({extent.x, extent.y, extent.z});
  std::vector<uint8_t> usable;
  const TetTally t = tallyTets(mesh, options.zeroVolumeRel * scale * scale * scale,
                               options.sliverRadiusRatio, usable);
  q.positiveTets = t.positive;
  q.negativeTets = t.negative;
  q.degenerateTets = t.degenerate;
  q.sumAbsVolume = t.sumAbs;
  q.zeroVolumeTets = t.zeroVolume;
  q.repeatedIndexTets = t.repeated;
  q.sliverTets = t.slivers;
  q.minRadiusRatio = t.minRatio;
  q.duplicatedVertices = duplicatedVertices(mesh);
  q.unusedVertices = unusedVertexCount(mesh);
  q.nonManifoldFaces = topology.nonManifoldFaceCount;
  q.foldedFaces = foldedFaces(mesh, topology, usable);
  const NonConforming nc = nonConformingFaces(mesh, topology, usable, bounds);
  q.nonConformingFaces = nc.faces;
  q.nonConformingArea = nc.area;
  // Slices of thickness up to the plane tolerance where coincident faces cross after rounding.
  constexpr double kOverlapRelVolume = 1e-9;
  q.overlapTolerance = planeTolerance(bounds) * nc.area + kOverlapRelVolume * q.sumAbsVolume;
  const LatticeResult lattice = overlapLattice(mesh, topology, usable, bounds, options.overlapRays);
  q.overlapVolume = lattice.overlap;
  q.latticeVolume = lattice.volume;
  q.latticeSpacing = lattice.spacing;
  q.latticeRays = lattice.rays;
  return q;
}

}  // namespace vf
