#include <algorithm>
#include <array>
#include <cstdint>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "datasets/generators.h"
#include "engine/error.h"
#include "engine/mesh.h"
#include "engine/threads.h"

namespace vf {
namespace {

TriFace faceOpposite(const Tet& t, int local) {
  TriFace f{};
  int n = 0;
  for (int i = 0; i < 4; ++i) {
    if (i != local) f[n++] = t[i];
  }
  std::sort(f.begin(), f.end());
  return f;
}

TetMesh meshOf(std::vector<glm::vec3> positions, std::vector<Tet> tets) {
  TetMesh mesh;
  mesh.fields.push_back({"scalar", std::vector<float>(positions.size(), 1.0f)});
  mesh.positions = std::move(positions);
  mesh.tets = std::move(tets);
  return mesh;
}

// Every invariant the header promises, checked against brute force.
void expectConsistent(const TetMesh& mesh, const MeshTopology& topo) {
  ASSERT_EQ(topo.faces.size(), topo.faceCells.size());
  ASSERT_EQ(topo.cellFaces.size(), mesh.tetCount());
  for (std::size_t f = 0; f < topo.faces.size(); ++f) {
    EXPECT_LE(topo.faces[f][0], topo.faces[f][1]);
    EXPECT_LE(topo.faces[f][1], topo.faces[f][2]);
    if (f > 0) {
      EXPECT_LT(topo.faces[f - 1], topo.faces[f]) << "faces not sorted/unique at " << f;
    }
  }
  std::vector<int> uses(topo.faces.size(), 0);
  for (std::size_t t = 0; t < mesh.tetCount(); ++t) {
    for (int local = 0; local < 4; ++local) {
      const int32_t f = topo.cellFaces[t][local];
      ASSERT_GE(f, 0);
      ASSERT_LT(static_cast<std::size_t>(f), topo.faces.size());
      EXPECT_EQ(topo.faces[f], faceOpposite(mesh.tets[t], local));
      ++uses[f];
    }
  }
  std::size_t boundary = 0;
  std::size_t nonManifold = 0;
  for (std::size_t f = 0; f < topo.faces.size(); ++f) {
    EXPECT_GE(uses[f], 1);
    if (uses[f] == 1) {
      ++boundary;
      EXPECT_TRUE(topo.isBoundary(static_cast<int32_t>(f)));
    } else {
      EXPECT_LT(topo.faceCells[f][0], topo.faceCells[f][1]);
    }
    if (uses[f] > 2) ++nonManifold;
  }
  EXPECT_EQ(topo.boundaryFaceCount, boundary);
  EXPECT_EQ(topo.nonManifoldFaceCount, nonManifold);
}

TEST(Topology, SingleTet) {
  const TetMesh mesh = meshOf({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{{2, 0, 3, 1}}});
  const MeshTopology topo = buildTopology(mesh);
  expectConsistent(mesh, topo);
  ASSERT_EQ(topo.faces.size(), 4u);
  EXPECT_EQ(topo.faces[0], (TriFace{0, 1, 2}));
  EXPECT_EQ(topo.faces[3], (TriFace{1, 2, 3}));
  EXPECT_EQ(topo.boundaryFaceCount, 4u);
  for (const auto& cells : topo.faceCells) EXPECT_EQ(cells, (std::array<int32_t, 2>{0, -1}));
  // Local face 0 of tet {2, 0, 3, 1} is opposite vertex 2: {0, 1, 3}, the second face.
  EXPECT_EQ(topo.cellFaces[0][0], 1);
}

TEST(Topology, TwoTetsShareOneFace) {
  const TetMesh mesh = meshOf({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, -1}},
                              {{{0, 1, 2, 3}}, {{4, 2, 1, 0}}});
  const MeshTopology topo = buildTopology(mesh);
  expectConsistent(mesh, topo);
  // 8 tet faces, one pair glued: 7 unique, 6 on the boundary.
  EXPECT_EQ(topo.faces.size(), 7u);
  EXPECT_EQ(topo.boundaryFaceCount, 6u);
  EXPECT_EQ(topo.nonManifoldFaceCount, 0u);
  const auto shared = std::find(topo.faces.begin(), topo.faces.end(), TriFace{0, 1, 2});
  ASSERT_NE(shared, topo.faces.end());
  EXPECT_EQ(topo.faceCells[shared - topo.faces.begin()], (std::array<int32_t, 2>{0, 1}));
}

TEST(Topology, NonManifoldFaceKeepsFirstTwoCells) {
  // Three tets on the face {0, 1, 2}: listed with tet ids out of order on purpose.
  const TetMesh mesh = meshOf({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, -1}, {1, 1, 1}},
                              {{{5, 0, 1, 2}}, {{0, 1, 2, 3}}, {{2, 1, 0, 4}}});
  const MeshTopology topo = buildTopology(mesh);
  expectConsistent(mesh, topo);
  EXPECT_EQ(topo.nonManifoldFaceCount, 1u);
  const auto shared = std::find(topo.faces.begin(), topo.faces.end(), TriFace{0, 1, 2});
  ASSERT_NE(shared, topo.faces.end());
  EXPECT_EQ(topo.faceCells[shared - topo.faces.begin()], (std::array<int32_t, 2>{0, 1}));
  for (int t = 0; t < 3; ++t) {
    EXPECT_EQ(topo.cellFaces[t][t == 0 ? 0 : 3], shared - topo.faces.begin());
  }
}

TEST(Topology, EmptyMesh) {
  TetMesh mesh = meshOf({{0, 0, 0}}, {});
  const MeshTopology topo = buildTopology(mesh);
  EXPECT_TRUE(topo.faces.empty());
  EXPECT_TRUE(topo.cellFaces.empty());
  EXPECT_EQ(topo.bytes(), 0u);
}

TEST(Topology, IndexOutOfRangeIsADataError) {
  const TetMesh mesh = meshOf({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{{0, 1, 2, 4}}});
  EXPECT_THROW(buildTopology(mesh), DataError);
  const TetMesh negative = meshOf({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{{0, -1, 2, 3}}});
  EXPECT_THROW(buildTopology(negative), DataError);
}

TEST(Topology, BoxCountsMatchClosedForm) {
  for (int tetsPerCube : {5, 6}) {
    const glm::ivec3 n(3, 4, 5);
    const TetMesh mesh = makeBoxMesh({0, 0, 0}, {1, 1, 1}, n, tetsPerCube, 0.0, {0, 0, 0});
    const MeshTopology topo = buildTopology(mesh);
    expectConsistent(mesh, topo);
    // Each boundary square is cut into two triangles; every other face is shared by two tets.
    const std::size_t boundary = 4 * (n.x * n.y + n.y * n.z + n.z * n.x);
    EXPECT_EQ(topo.boundaryFaceCount, boundary);
    EXPECT_EQ(topo.faces.size(), (4 * mesh.tetCount() + boundary) / 2);
    EXPECT_EQ(topo.nonManifoldFaceCount, 0u);
  }
}

// Relabels vertices and reorders tets and their vertex order: the topology must describe the same
// faces, so mapping it back gives the same sets.
TEST(Topology, IndependentOfOrientationAndThreadCount) {
  const TetMesh box = makeBoxMesh({0, 0, 0}, {2, 1, 1}, {6, 5, 4}, 5, 0.0, {0, 0, 0});
  TetMesh flipped = box;
  for (std::size_t t = 0; t < flipped.tetCount(); t += 2) {
    std::swap(flipped.tets[t][0], flipped.tets[t][1]);
  }
  std::mt19937 rng(12345);  // fixed seed: the test is deterministic
  std::vector<int32_t> relabel(flipped.vertexCount());
  for (std::size_t v = 0; v < relabel.size(); ++v) relabel[v] = static_cast<int32_t>(v);
  std::shuffle(relabel.begin(), relabel.end(), rng);
  TetMesh shuffled = flipped;
  for (auto& t : shuffled.tets) {
    for (auto& v : t) v = relabel[v];
  }
  std::shuffle(shuffled.tets.begin(), shuffled.tets.end(), rng);

  const MeshTopology reference = buildTopology(flipped);
  expectConsistent(flipped, reference);
  const MeshTopology base = buildTopology(box);
  EXPECT_EQ(base.faces, reference.faces);
  EXPECT_EQ(base.faceCells, reference.faceCells);
  // A cell's faces are listed by local vertex, which the flip reorders: compare them as sets.
  auto sortedCellFaces = [](MeshTopology topo) {
    for (auto& faces : topo.cellFaces) std::sort(faces.begin(), faces.end());
    return topo.cellFaces;
  };
  EXPECT_EQ(sortedCellFaces(base), sortedCellFaces(reference));

  std::vector<MeshTopology> results;
  for (int threads : {1, 2, 4}) {
    const ThreadLimit limit(threads);
    results.push_back(buildTopology(shuffled));
  }
  expectConsistent(shuffled, results[0]);
  for (std::size_t i = 1; i < results.size(); ++i) {
    EXPECT_EQ(results[i].faces, results[0].faces);
    EXPECT_EQ(results[i].faceCells, results[0].faceCells);
    EXPECT_EQ(results[i].cellFaces, results[0].cellFaces);
  }
  std::set<TriFace> mapped;
  for (TriFace f : reference.faces) {
    for (auto& v : f) v = relabel[v];
    std::sort(f.begin(), f.end());
    mapped.insert(f);
  }
  EXPECT_EQ(mapped, std::set<TriFace>(results[0].faces.begin(), results[0].faces.end()));
  EXPECT_EQ(results[0].boundaryFaceCount, reference.boundaryFaceCount);
}

// Large enough (about 100K tets) that the build splits the tets into several chunks and the
// vertices into several coarse buckets.
TEST(Topology, LargeMeshIsConsistentAndIndependentOfThreadCount) {
  const TetMesh mesh = subdivideMesh(makeSpxStyleMesh(), 1);
  ASSERT_GT(mesh.tetCount(), 65536u);
  MeshTopology one, two;
  {
    const ThreadLimit limit(1);
    one = buildTopology(mesh);
  }
  {
    const ThreadLimit limit(2);
    two = buildTopology(mesh);
  }
  expectConsistent(mesh, two);
  EXPECT_EQ(one.faces, two.faces);
  EXPECT_EQ(one.faceCells, two.faceCells);
  EXPECT_EQ(one.cellFaces, two.cellFaces);
}

TEST(Topology, BytesCountsEveryArray) {
  const TetMesh mesh = makeBoxMesh({0, 0, 0}, {1, 1, 1}, {2, 2, 2}, 6, 0.0, {0, 0, 0});
  const MeshTopology topo = buildTopology(mesh);
  const std::size_t expected =
      topo.faces.size() * 12 + topo.faceCells.size() * 8 + topo.cellFaces.size() * 16;
  EXPECT_EQ(topo.bytes(), expected);
  EXPECT_EQ(topo.cellFaces.size(), mesh.tetCount());
}

}  // namespace
}  // namespace vf
