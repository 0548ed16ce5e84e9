#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "engine/error.h"
#include "engine/mesh.h"
#include "engine/threads.h"

namespace vf {
namespace {

// Volumes are sums of float-coordinate tets computed in double: relative error well under 1e-9
// for these sizes; 1e-9 leaves room without hiding a missing or doubled tet (>= 1e-3).
constexpr double kVolumeRelTol = 1e-9;
// Midpoint scalars are float means; interpolated values agree to a few float ulps of 1.
constexpr double kScalarTol = 1e-5;

double totalAbsVolume(const TetMesh& mesh) {
  double sum = 0.0;
  for (const Tet& t : mesh.tets) sum += std::fabs(signedVolume(mesh, t));
  return sum;
}

// Barycentric coordinates of p in tet t (double).
std::array<double, 4> barycentric(const TetMesh& mesh, const Tet& t, glm::dvec3 p) {
  const glm::dvec3 a = mesh.positions[t[0]];
  const glm::dvec3 b = mesh.positions[t[1]];
  const glm::dvec3 c = mesh.positions[t[2]];
  const glm::dvec3 d = mesh.positions[t[3]];
  const double v = glm::dot(b - a, glm::cross(c - a, d - a));
  const double l1 = glm::dot(p - a, glm::cross(c - a, d - a)) / v;
  const double l2 = glm::dot(b - a, glm::cross(p - a, d - a)) / v;
  const double l3 = glm::dot(b - a, glm::cross(c - a, p - a)) / v;
  return {1.0 - l1 - l2 - l3, l1, l2, l3};
}

double interpolate(const TetMesh& mesh, std::size_t field, const Tet& t, glm::dvec3 p) {
  const auto w = barycentric(mesh, t, p);
  double s = 0.0;
  for (int i = 0; i < 4; ++i) s += w[i] * mesh.fields[field].values[t[i]];
  return s;
}

// Interior faces: the two cells' fourth vertices lie strictly on opposite sides of the face, so
// no cell is folded over its neighbour (a geometric conformity check, orientation free).
std::size_t foldedInteriorFaces(const TetMesh& mesh, const MeshTopology& topo) {
  std::size_t folded = 0;
  for (std::size_t f = 0; f < topo.faces.size(); ++f) {
    if (topo.isBoundary(static_cast<int32_t>(f))) continue;
    const TriFace& face = topo.faces[f];
    const glm::dvec3 a = mesh.positions[face[0]];
    const glm::dvec3 n = glm::cross(glm::dvec3(mesh.positions[face[1]]) - a,
                                    glm::dvec3(mesh.positions[face[2]]) - a);
    double side[2];
    for (int k = 0; k < 2; ++k) {
      const Tet& t = mesh.tets[topo.faceCells[f][k]];
      int32_t apex = -1;
      for (int32_t v : t) {
        if (v != face[0] && v != face[1] && v != face[2]) apex = v;
      }
      side[k] = glm::dot(glm::dvec3(mesh.positions[apex]) - a, n);
    }
    if (!(side[0] * side[1] < 0.0)) ++folded;
  }
  return folded;
}

TEST(BoxMesh, CountsVolumesAndScalars) {
  const glm::dvec3 lo(-1.0, 0.5, 2.0), hi(2.0, 1.5, 4.0);
  const glm::ivec3 n(3, 2, 4);
  const glm::dvec3 gradient(0.5, -2.0, 0.25);
  const double boxVolume = (hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z);
  const double cubeVolume = boxVolume / (n.x * n.y * n.z);
  for (int tetsPerCube : {5, 6}) {
    SCOPED_TRACE(tetsPerCube);
    const TetMesh mesh = makeBoxMesh(lo, hi, n, tetsPerCube, 3.0, gradient);
    EXPECT_EQ(mesh.vertexCount(), std::size_t(4 * 3 * 5));
    EXPECT_EQ(mesh.tetCount(), std::size_t(tetsPerCube * n.x * n.y * n.z));
    EXPECT_NEAR(totalAbsVolume(mesh), boxVolume, kVolumeRelTol * boxVolume);
    int positive = 0, negative = 0;
    std::map<long long, int> sizes;  // tet volume in units of cube/6 -> count
    for (const Tet& t : mesh.tets) {
      const double v = signedVolume(mesh, t);
      (v > 0 ? positive : negative) += 1;
      sizes[std::llround(std::fabs(v) / (cubeVolume / 6.0))] += 1;
    }
    EXPECT_GT(positive, 0);
    EXPECT_GT(negative, 0);
    if (tetsPerCube == 6) {
      // Kuhn: six congruent tets of a sixth of the cube each.
      EXPECT_EQ(sizes, (std::map<long long, int>{{1, 6 * 24}}));
    } else {
      // Four corner tets of 1/6 and a central one of 1/3 of the cube.
      EXPECT_EQ(sizes, (std::map<long long, int>{{1, 4 * 24}, {2, 24}}));
    }
    ASSERT_EQ(mesh.fields.size(), 1u);
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
      const double expected = 3.0 + glm::dot(gradient, glm::dvec3(mesh.positions[v]));
      EXPECT_NEAR(mesh.fields[0].values[v], expected, kScalarTol * 10);
    }
    const MeshTopology topo = buildTopology(mesh);
    EXPECT_EQ(topo.boundaryFaceCount, std::size_t(4 * (n.x * n.y + n.y * n.z + n.z * n.x)));
    EXPECT_EQ(topo.nonManifoldFaceCount, 0u);
    EXPECT_EQ(foldedInteriorFaces(mesh, topo), 0u);
  }
}

TEST(BoxMesh, BadParametersAreUsageErrors) {
  EXPECT_THROW(makeBoxMesh({0, 0, 0}, {1, 1, 1}, {1, 1, 1}, 4, 0, {0, 0, 0}), UsageError);
  EXPECT_THROW(makeBoxMesh({0, 0, 0}, {1, 1, 1}, {0, 1, 1}, 5, 0, {0, 0, 0}), UsageError);
  EXPECT_THROW(makeBoxMesh({0, 0, 0}, {1, 0, 1}, {1, 1, 1}, 5, 0, {0, 0, 0}), UsageError);
}

TEST(Subdivide, CountsVolumeAndConformity) {
  const TetMesh base = makeBoxMesh({0, 0, 0}, {1, 2, 1}, {2, 3, 2}, 5, 0.0, {1, 1, 1});
  const MeshTopology baseTopo = buildTopology(base);
  TetMesh current = base;
  std::size_t boundary = baseTopo.boundaryFaceCount;
  for (int level = 1; level <= 2; ++level) {
    SCOPED_TRACE(level);
    const MeshTopology before = buildTopology(current);
    const TetMesh next = subdivideMesh(current, 1);
    EXPECT_EQ(next.tetCount(), 8 * current.tetCount());
    // New vertices: one per edge. Euler for a 3-ball: V - E + F - T = 1.
    const std::size_t edges = current.vertexCount() + before.faces.size() - current.tetCount() - 1;
    EXPECT_EQ(next.vertexCount(), current.vertexCount() + edges);
    const MeshTopology topo = buildTopology(next);
    boundary *= 4;
    EXPECT_EQ(topo.boundaryFaceCount, boundary);
    EXPECT_EQ(topo.nonManifoldFaceCount, 0u);
    EXPECT_EQ(topo.faces.size(), (4 * next.tetCount() + boundary) / 2);
    EXPECT_EQ(foldedInteriorFaces(next, topo), 0u);
    EXPECT_NEAR(totalAbsVolume(next), 2.0, 2.0 * kVolumeRelTol);
    current = next;
  }
  EXPECT_EQ(subdivideMesh(base, 2).tets, current.tets);
  EXPECT_EQ(subdivideMesh(base, 0).tets, base.tets);
  EXPECT_THROW(subdivideMesh(base, -1), UsageError);
}

// The piecewise-linear field is unchanged: at points inside each child, interpolating in the
// child equals interpolating in its parent (children of tet t are 8t .. 8t + 7), for every field.
TEST(Subdivide, FieldUnchangedAtSamplePoints) {
  TetMesh base = makeSpxStyleMesh();
  base.tets.resize(200);  // enough cells of every shape; unused vertices do not matter
  ScalarField second{"second", {}};
  for (const auto& p : base.positions) second.values.push_back(std::sin(p.x) * std::cos(p.z));
  base.fields.push_back(second);
  const TetMesh fine = subdivideMesh(base, 1);
  ASSERT_EQ(fine.fields.size(), 2u);
  EXPECT_EQ(fine.fields[1].name, "second");
  const std::array<std::array<double, 4>, 3> weights = {
      {{0.25, 0.25, 0.25, 0.25}, {0.7, 0.1, 0.1, 0.1}, {0.05, 0.15, 0.3, 0.5}}};
  for (std::size_t c = 0; c < fine.tetCount(); ++c) {
    const Tet& child = fine.tets[c];
    const Tet& parent = base.tets[c / 8];
    for (const auto& w : weights) {
      glm::dvec3 p(0.0);
      for (int i = 0; i < 4; ++i) p += w[i] * glm::dvec3(fine.positions[child[i]]);
      for (std::size_t f = 0; f < 2; ++f) {
        ASSERT_NEAR(interpolate(fine, f, child, p), interpolate(base, f, parent, p), kScalarTol)
            << "child " << c << " field " << f;
      }
    }
  }
}

TEST(Subdivide, SplitsTheOctahedronOnItsShortestDiagonal) {
  // A stretched tet: the diagonals have clearly different lengths.
  TetMesh mesh;
  mesh.positions = {{0, 0, 0}, {4, 0, 0}, {0, 1, 0}, {0, 0, 2}};
  mesh.tets = {{{0, 1, 2, 3}}};
  mesh.fields.push_back({"scalar", {0, 1, 2, 3}});
  const TetMesh fine = subdivideMesh(mesh, 1);
  ASSERT_EQ(fine.tetCount(), 8u);
  // The four inner tets share exactly one edge: the diagonal used.
  std::map<std::pair<int32_t, int32_t>, int> edgeUse;
  for (int c = 4; c < 8; ++c) {
    const Tet& t = fine.tets[c];
    for (int i = 0; i < 4; ++i) {
      for (int j = i + 1; j < 4; ++j) edgeUse[std::minmax(t[i], t[j])] += 1;
    }
  }
  std::vector<std::pair<int32_t, int32_t>> shared;
  for (const auto& [edge, count] : edgeUse) {
    if (count == 4) shared.push_back(edge);
  }
  ASSERT_EQ(shared.size(), 1u);
  auto len = [&](int32_t a, int32_t b) {
    return glm::length(glm::dvec3(fine.positions[a]) - glm::dvec3(fine.positions[b]));
  };
  const double used = len(shared[0].first, shared[0].second);
  // Midpoints of opposite edges (01-23, 02-13, 03-12) computed directly.
  auto mid = [&](int a, int b) {
    return 0.5 * (glm::dvec3(mesh.positions[a]) + glm::dvec3(mesh.positions[b]));
  };
  const double d0 = glm::length(mid(0, 1) - mid(2, 3));
  const double d1 = glm::length(mid(0, 2) - mid(1, 3));
  const double d2 = glm::length(mid(0, 3) - mid(1, 2));
  EXPECT_DOUBLE_EQ(used, std::min({d0, d1, d2}));
}

TEST(Subdivide, IndependentOfThreadCount) {
  const TetMesh base = makeSpxStyleMesh();
  TetMesh one, two;
  {
    const ThreadLimit limit(1);
    one = subdivideMesh(base, 1);
  }
  {
    const ThreadLimit limit(2);
    two = subdivideMesh(base, 1);
  }
  EXPECT_EQ(one.tets, two.tets);
  EXPECT_EQ(one.positions, two.positions);
  EXPECT_EQ(one.fields[0].values, two.fields[0].values);
}

TEST(Subdivide, OutOfRangeIndexIsADataError) {
  TetMesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  mesh.tets = {{{0, 1, 2, 7}}};
  mesh.fields.push_back({"scalar", {0, 1, 2, 3}});
  EXPECT_THROW(subdivideMesh(mesh, 1), DataError);
}

TEST(SpxStyleMesh, SizeShapeAndField) {
  const TetMesh mesh = makeSpxStyleMesh();
  // "About 2.9K vertices and 13K tets" (the real SPX: 2,896 / 12,936).
  EXPECT_NEAR(static_cast<double>(mesh.vertexCount()), 2900.0, 300.0);
  EXPECT_NEAR(static_cast<double>(mesh.tetCount()), 13000.0, 1300.0);
  ASSERT_EQ(mesh.fields.size(), 1u);
  const auto [lo, hi] =
      std::minmax_element(mesh.fields[0].values.begin(), mesh.fields[0].values.end());
  EXPECT_FLOAT_EQ(*lo, 0.2f);
  EXPECT_FLOAT_EQ(*hi, 1.0f);

  const MeshTopology topo = buildTopology(mesh);
  EXPECT_EQ(topo.nonManifoldFaceCount, 0u);
  EXPECT_EQ(topo.faces.size(), (4 * mesh.tetCount() + topo.boundaryFaceCount) / 2);
  EXPECT_EQ(foldedInteriorFaces(mesh, topo), 0u);
  // No degenerate cell: the smallest |volume| is a sizeable fraction of the mean.
  const double mean = totalAbsVolume(mesh) / mesh.tetCount();
  double smallest = mean;
  for (const Tet& t : mesh.tets) smallest = std::min(smallest, std::fabs(signedVolume(mesh, t)));
  EXPECT_GT(smallest, 0.05 * mean);
  // Every vertex is used.
  std::vector<char> used(mesh.vertexCount(), 0);
  for (const Tet& t : mesh.tets) {
    for (int32_t v : t) used[v] = 1;
  }
  EXPECT_EQ(std::count(used.begin(), used.end(), 0), 0);

  // Two through holes: the boundary is a closed surface of genus 2, Euler characteristic -2.
  std::set<std::pair<int32_t, int32_t>> edges;
  std::set<int32_t> vertices;
  for (std::size_t f = 0; f < topo.faces.size(); ++f) {
    if (!topo.isBoundary(static_cast<int32_t>(f))) continue;
    const TriFace& t = topo.faces[f];
    vertices.insert(t.begin(), t.end());
    edges.insert({t[0], t[1]});
    edges.insert({t[0], t[2]});
    edges.insert({t[1], t[2]});
  }
  const long long euler = static_cast<long long>(vertices.size()) -
                          static_cast<long long>(edges.size()) +
                          static_cast<long long>(topo.boundaryFaceCount);
  EXPECT_EQ(euler, -2);

  // Non-convex: some boundary face has mesh vertices strictly on both sides of its plane.
  bool nonConvex = false;
  for (std::size_t f = 0; f < topo.faces.size() && !nonConvex; ++f) {
    if (!topo.isBoundary(static_cast<int32_t>(f))) continue;
    const TriFace& t = topo.faces[f];
    const glm::dvec3 a = mesh.positions[t[0]];
    const glm::dvec3 n = glm::normalize(
        glm::cross(glm::dvec3(mesh.positions[t[1]]) - a, glm::dvec3(mesh.positions[t[2]]) - a));
    bool above = false, below = false;
    for (const auto& p : mesh.positions) {
      const double d = glm::dot(glm::dvec3(p) - a, n);
      above = above || d > 1e-3;
      below = below || d < -1e-3;
    }
    nonConvex = above && below;
  }
  EXPECT_TRUE(nonConvex);
}

TEST(SpxStyleMesh, Deterministic) {
  const TetMesh a = makeSpxStyleMesh();
  const TetMesh b = makeSpxStyleMesh();
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.tets, b.tets);
  EXPECT_EQ(a.fields[0].values, b.fields[0].values);
}

}  // namespace
}  // namespace vf
