// Procedural tetrahedral meshes: boxes, 1:8 subdivision and the built-in SPX-style mesh.
#include "datasets/generators.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <glm/geometric.hpp>

#include "engine/error.h"
#include "engine/large_array.h"

namespace vf {
namespace {

constexpr std::size_t kGrain = 4096;

// Cube corner c (bits x, y, z) of the cube at (i, j, k).
int32_t cornerVertex(glm::ivec3 cells, int i, int j, int k, int c) {
  const int x = i + (c & 1);
  const int y = j + ((c >> 1) & 1);
  const int z = k + ((c >> 2) & 1);
  return static_cast<int32_t>(x + (cells.x + 1) * (y + (cells.y + 1) * z));
}

// Five tets per cube; the central tet uses corners {0, 3, 5, 6} in even cubes and {1, 2, 4, 7}
// in odd ones, so the face diagonals of neighbouring cubes coincide.
constexpr int kFiveEven[5][4] = {
    {0, 3, 5, 6}, {1, 0, 3, 5}, {2, 0, 3, 6}, {4, 0, 5, 6}, {7, 3, 5, 6}};
constexpr int kFiveOdd[5][4] = {
    {1, 2, 4, 7}, {0, 1, 2, 4}, {3, 1, 2, 7}, {5, 1, 4, 7}, {6, 2, 4, 7}};
// Six tets per cube around the 0-7 diagonal (Kuhn), one per path 0 -> e_a -> e_a + e_b -> 7; every
// cube uses the same diagonal direction, so shared faces coincide. Odd permutations give the
// opposite orientation, so both signs occur.
constexpr int kSix[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                            {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

void appendCubeTets(std::vector<Tet>& tets, glm::ivec3 cells, int i, int j, int k,
                    int tetsPerCube) {
  auto add = [&](const int(&corners)[4]) {
    tets.push_back(
        {cornerVertex(cells, i, j, k, corners[0]), cornerVertex(cells, i, j, k, corners[1]),
         cornerVertex(cells, i, j, k, corners[2]), cornerVertex(cells, i, j, k, corners[3])});
  };
  if (tetsPerCube == 6) {
    for (const auto& t : kSix) add(t);
  } else {
    const bool odd = ((i + j + k) & 1) != 0;
    for (const auto& t : odd ? kFiveOdd : kFiveEven) add(t);
  }
}

// Edge (a, b), a < b, of the mesh being subdivided: neighbour lists per smallest vertex.
struct EdgeTable {
  std::vector<int64_t> start;     // vertexCount + 1
  std::vector<int32_t> neighbor;  // ascending per vertex; the edge id is the position

  int32_t find(int32_t a, int32_t b) const {
    if (a > b) std::swap(a, b);
    const int32_t* first = neighbor.data() + start[a];
    const int32_t* last = neighbor.data() + start[a + 1];
    return static_cast<int32_t>(std::lower_bound(first, last, b) - neighbor.data());
  }
};

constexpr int kTetEdges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};

EdgeTable buildEdges(const TetMesh& mesh) {
  const std::size_t vertexCount = mesh.vertexCount();
  const std::size_t tetCount = mesh.tetCount();
  std::vector<std::atomic<int32_t>> cursor(vertexCount);
  for (auto& c : cursor) c.store(0, std::memory_order_relaxed);
  const auto tetRange = tbb::blocked_range<std::size_t>(0, tetCount, kGrain);
  tbb::parallel_for(tetRange, [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t t = r.begin(); t != r.end(); ++t) {
      for (const auto& e : kTetEdges) {
        const int32_t a = std::min(mesh.tets[t][e[0]], mesh.tets[t][e[1]]);
        cursor[a].fetch_add(1, std::memory_order_relaxed);
      }
    }
  });
  std::vector<int64_t> start(vertexCount + 1);
  int64_t sum = 0;
  for (std::size_t v = 0; v < vertexCount; ++v) {
    start[v] = sum;
    sum += cursor[v].load(std::memory_order_relaxed);
    cursor[v].store(0, std::memory_order_relaxed);
  }
  start[vertexCount] = sum;
  std::vector<int32_t> all;
  resizeLarge(all, static_cast<std::size_t>(sum));
  tbb::parallel_for(tetRange, [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t t = r.begin(); t != r.end(); ++t) {
      for (const auto& e : kTetEdges) {
        int32_t a = mesh.tets[t][e[0]];
        int32_t b = mesh.tets[t][e[1]];
        if (a > b) std::swap(a, b);
        all[start[a] + cursor[a].fetch_add(1, std::memory_order_relaxed)] = b;
      }
    }
  });
  // Sort and deduplicate each list; the lists' order fixes the edge ids, independent of threads.
  std::vector<int32_t> uniqueCount(vertexCount);
  const auto vertexRange = tbb::blocked_range<std::size_t>(0, vertexCount, 1024);
  tbb::parallel_for(vertexRange, [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      int32_t* first = all.data() + start[v];
      int32_t* last = all.data() + start[v + 1];
      std::sort(first, last);
      uniqueCount[v] = static_cast<int32_t>(std::unique(first, last) - first);
    }
  });
  EdgeTable table;
  table.start.resize(vertexCount + 1);
  sum = 0;
  for (std::size_t v = 0; v < vertexCount; ++v) {
    table.start[v] = sum;
    sum += uniqueCount[v];
  }
  table.start[vertexCount] = sum;
  resizeLarge(table.neighbor, static_cast<std::size_t>(sum));
  tbb::parallel_for(vertexRange, [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      std::copy_n(all.data() + start[v], uniqueCount[v], table.neighbor.data() + table.start[v]);
    }
  });
  return table;
}

TetMesh subdivideOnce(const TetMesh& mesh) {
  const std::size_t vertexCount = mesh.vertexCount();
  const std::size_t tetCount = mesh.tetCount();
  if (tetCount > static_cast<std::size_t>(std::numeric_limits<int32_t>::max()) / 8) {
    throw UsageError("subdivision would exceed " +
                     std::to_string(std::numeric_limits<int32_t>::max()) + " tets");
  }
  for (const auto& f : mesh.fields) {
    if (f.values.size() != vertexCount) {
      throw DataError("field '" + f.name + "' has " + std::to_string(f.values.size()) +
                      " values for " + std::to_string(vertexCount) + " vertices");
    }
  }
  const EdgeTable edges = buildEdges(mesh);
  const std::size_t edgeCount = edges.neighbor.size();
  if (vertexCount + edgeCount > static_cast<std::size_t>(std::numeric_limits<int32_t>::max())) {
    throw UsageError("subdivision would exceed " +
                     std::to_string(std::numeric_limits<int32_t>::max()) + " vertices");
  }

  TetMesh out;
  resizeLarge(out.positions, vertexCount + edgeCount);
  out.fields.resize(mesh.fields.size());
  for (std::size_t i = 0; i < mesh.fields.size(); ++i) {
    out.fields[i].name = mesh.fields[i].name;
    resizeLarge(out.fields[i].values, vertexCount + edgeCount);
  }
  std::copy(mesh.positions.begin(), mesh.positions.end(), out.positions.begin());
  for (std::size_t i = 0; i < mesh.fields.size(); ++i) {
    std::copy(mesh.fields[i].values.begin(), mesh.fields[i].values.end(),
              out.fields[i].values.begin());
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertexCount, 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t a = r.begin(); a != r.end(); ++a) {
                        for (int64_t e = edges.start[a]; e < edges.start[a + 1]; ++e) {
                          const std::size_t b = edges.neighbor[e];
                          const std::size_t m = vertexCount + static_cast<std::size_t>(e);
                          out.positions[m] = 0.5f * (mesh.positions[a] + mesh.positions[b]);
                          for (std::size_t i = 0; i < mesh.fields.size(); ++i) {
                            const auto& in = mesh.fields[i].values;
                            out.fields[i].values[m] = 0.5f * (in[a] + in[b]);
                          }
                        }
                      }
                    });

  resizeLarge(out.tets, 8 * tetCount);
  const auto base = static_cast<int32_t>(vertexCount);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, tetCount, kGrain),
      [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t t = r.begin(); t != r.end(); ++t) {
          const Tet& v = mesh.tets[t];
          // Midpoints in kTetEdges order: m01, m02, m03, m12, m13, m23.
          int32_t m[6];
          for (int e = 0; e < 6; ++e) {
            m[e] = base + edges.find(v[kTetEdges[e][0]], v[kTetEdges[e][1]]);
          }
          const int32_t m01 = m[0], m02 = m[1], m03 = m[2], m12 = m[3], m13 = m[4], m23 = m[5];
          Tet* child = out.tets.data() + 8 * t;
          child[0] = {v[0], m01, m02, m03};
          child[1] = {m01, v[1], m12, m13};
          child[2] = {m02, m12, v[2], m23};
          child[3] = {m03, m13, m23, v[3]};
          // The octahedron's three diagonals join opposite midpoints; split on the shortest (the
          // first of equals), then its four tets fan around it following the ring of the other
          // four.
          auto length2 = [&](int32_t p, int32_t q) {
            const glm::dvec3 d = glm::dvec3(out.positions[p]) - glm::dvec3(out.positions[q]);
            return glm::dot(d, d);
          };
          const double d0 = length2(m01, m23);
          const double d1 = length2(m02, m13);
          const double d2 = length2(m03, m12);
          int32_t p, q;
          std::array<int32_t, 4> ring;
          if (d0 <= d1 && d0 <= d2) {
            p = m01, q = m23, ring = {m02, m03, m13, m12};
          } else if (d1 <= d2) {
            p = m02, q = m13, ring = {m01, m03, m23, m12};
          } else {
            p = m03, q = m12, ring = {m01, m02, m23, m13};
          }
          for (int i = 0; i < 4; ++i) child[4 + i] = {p, q, ring[i], ring[(i + 1) % 4]};
        }
      });
  return out;
}

// A deterministic value in [-1, 1] for (index, salt): splitmix64, so the mesh is the same on every
// machine and needs no random-number state.
double hashUnit(uint64_t index, uint64_t salt) {
  uint64_t z = index * 0x9E3779B97F4A7C15ull + salt * 0xBF58476D1CE4E5B9ull + 0x94D049BB133111EBull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

// The SPX-style solid in parameter space (cells i radial, j around, k up): a twisted quarter
// annulus with a radial slot cut in from the outside, a hole along z and a hole through the wall.
struct SpxShape {
  static constexpr int kRadial = 9;
  static constexpr int kAround = 16;
  static constexpr int kUp = 17;
  // Interior vertices move by up to this many cells per axis; with the Kuhn split's smallest
  // altitude of 1/sqrt(2) cells this keeps every tet the right way out (checked by the tests).
  static constexpr double kJitterCells = 0.2;

  static bool keep(int i, int j, int k) {
    const double ci = i + 0.5;
    const double cj = j + 0.5;
    const double ck = k + 0.5;
    if (j >= 7 && j < 9 && i >= 4 && k >= 3) return false;  // the slot, open at the top
    const double a = (ci - 4.5) * (ci - 4.5) + (cj - 3.5) * (cj - 3.5);
    if (a < 1.7 * 1.7) return false;  // the vertical hole
    const double b = (cj - 12.5) * (cj - 12.5) + (ck - 8.5) * (ck - 8.5);
    if (b < 2.0 * 2.0) return false;  // the hole through the wall
    return true;
  }

  static glm::dvec3 toWorld(glm::dvec3 p) {
    const double s = p.x / kRadial;
    const double t = p.y / kAround;
    const double h = p.z / kUp;
    const double r = 4.0 + 6.0 * (s + 0.12 * s * (1.0 - s));     // graded towards the inner wall
    const double theta = 0.5 * std::numbers::pi * t + 0.18 * h;  // a slight twist with height
    return {r * std::cos(theta), r * std::sin(theta), -8.7 + 9.4 * h};
  }
};

}  // namespace

TetMesh makeBoxMesh(glm::dvec3 lo, glm::dvec3 hi, glm::ivec3 cells, int tetsPerCube,
                    double scalarOffset, glm::dvec3 scalarGradient) {
  if (tetsPerCube != 5 && tetsPerCube != 6) {
    throw UsageError("makeBoxMesh: tetsPerCube must be 5 or 6, not " + std::to_string(tetsPerCube));
  }
  if (cells.x < 1 || cells.y < 1 || cells.z < 1) {
    throw UsageError("makeBoxMesh: every cell count must be at least 1");
  }
  if (!(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z)) {
    throw UsageError("makeBoxMesh: hi must exceed lo on every axis");
  }
  const auto vertices = static_cast<long long>(cells.x + 1) * (cells.y + 1) * (cells.z + 1);
  const auto tetTotal = static_cast<long long>(cells.x) * cells.y * cells.z * tetsPerCube;
  if (vertices > std::numeric_limits<int32_t>::max() ||
      tetTotal > std::numeric_limits<int32_t>::max()) {
    throw UsageError("makeBoxMesh: too many cells");
  }
  TetMesh mesh;
  mesh.positions.reserve(static_cast<std::size_t>(vertices));
  ScalarField field{"scalar", {}};
  field.values.reserve(static_cast<std::size_t>(vertices));
  const glm::dvec3 step = (hi - lo) / glm::dvec3(cells);
  for (int z = 0; z <= cells.z; ++z) {
    for (int y = 0; y <= cells.y; ++y) {
      for (int x = 0; x <= cells.x; ++x) {
        // The last layer is hi exactly, not lo + n * step rounded.
        const glm::dvec3 p(x == cells.x ? hi.x : lo.x + x * step.x,
                           y == cells.y ? hi.y : lo.y + y * step.y,
                           z == cells.z ? hi.z : lo.z + z * step.z);
        mesh.positions.emplace_back(p);
        field.values.push_back(static_cast<float>(scalarOffset + glm::dot(scalarGradient, p)));
      }
    }
  }
  mesh.fields.push_back(std::move(field));
  mesh.tets.reserve(static_cast<std::size_t>(tetTotal));
  for (int k = 0; k < cells.z; ++k) {
    for (int j = 0; j < cells.y; ++j) {
      for (int i = 0; i < cells.x; ++i) appendCubeTets(mesh.tets, cells, i, j, k, tetsPerCube);
    }
  }
  return mesh;
}

TetMesh subdivideMesh(const TetMesh& mesh, int levels) {
  if (levels < 0)
    throw UsageError("subdivision levels must be >= 0, not " + std::to_string(levels));
  const auto vertexCount = static_cast<int64_t>(mesh.vertexCount());
  for (std::size_t t = 0; t < mesh.tetCount(); ++t) {
    for (int32_t v : mesh.tets[t]) {
      if (v < 0 || v >= vertexCount) {
        throw DataError("tet " + std::to_string(t) + ": vertex index " + std::to_string(v) +
                        " out of range");
      }
    }
  }
  if (levels == 0) return mesh;
  TetMesh current = subdivideOnce(mesh);
  for (int level = 1; level < levels; ++level) current = subdivideOnce(current);
  return current;
}

TetMesh makeSpxStyleMesh() {
  using S = SpxShape;
  constexpr int nx = S::kRadial, ny = S::kAround, nz = S::kUp;
  const glm::ivec3 cells(nx, ny, nz);
  auto gridIndex = [](int x, int y, int z) { return x + (nx + 1) * (y + (ny + 1) * z); };
  auto kept = [](int i, int j, int k) {
    return i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz && S::keep(i, j, k);
  };
  const int gridVertices = (nx + 1) * (ny + 1) * (nz + 1);
  // A vertex moves only if all eight cubes around it are kept, so the boundary stays put.
  std::vector<int> cubesAround(gridVertices, 0);
  std::vector<Tet> gridTets;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        if (!kept(i, j, k)) continue;
        for (int c = 0; c < 8; ++c) ++cubesAround[cornerVertex(cells, i, j, k, c)];
        appendCubeTets(gridTets, cells, i, j, k, 6);
      }
    }
  }
  std::vector<int32_t> compact(gridVertices, -1);
  TetMesh mesh;
  ScalarField field{"scalar", {}};
  std::vector<double> raw;
  for (int z = 0; z <= nz; ++z) {
    for (int y = 0; y <= ny; ++y) {
      for (int x = 0; x <= nx; ++x) {
        const int g = gridIndex(x, y, z);
        if (cubesAround[g] == 0) continue;
        glm::dvec3 p(x, y, z);
        if (cubesAround[g] == 8) {
          for (int axis = 0; axis < 3; ++axis) {
            p[axis] += S::kJitterCells * hashUnit(static_cast<uint64_t>(g), axis + 1);
          }
        }
        const glm::dvec3 w = S::toWorld(p);
        compact[g] = static_cast<int32_t>(mesh.positions.size());
        mesh.positions.emplace_back(w);
        // Smooth: a warm band around the mid radius, modulated around and along the axis.
        const double r = std::hypot(w.x, w.y);
        const double theta = std::atan2(w.y, w.x);
        raw.push_back(std::exp(-0.35 * (r - 6.5) * (r - 6.5)) *
                          (0.75 + 0.25 * std::cos(3.0 * theta)) +
                      0.25 * std::sin(0.45 * w.z + 1.0) + 0.1 * std::cos(0.8 * w.x - 0.5 * w.y));
      }
    }
  }
  const auto [lo, hi] = std::minmax_element(raw.begin(), raw.end());
  const double rawLo = *lo;
  const double rawHi = *hi;
  field.values.reserve(raw.size());
  for (double v : raw) {
    field.values.push_back(static_cast<float>(0.2 + 0.8 * (v - rawLo) / (rawHi - rawLo)));
  }
  mesh.fields.push_back(std::move(field));
  mesh.tets.reserve(gridTets.size());
  for (const Tet& t : gridTets) {
    mesh.tets.push_back({compact[t[0]], compact[t[1]], compact[t[2]], compact[t[3]]});
  }
  return mesh;
}

}  // namespace vf
