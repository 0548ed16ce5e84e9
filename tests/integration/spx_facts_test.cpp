// Facts of the real SPX mesh: counts, bounds, quality (../shared/data/real/spx/SOURCE.md).
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "engine/mesh.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

constexpr std::size_t kSpxVertices = 2896;
constexpr std::size_t kSpxTets = 12936;
constexpr std::size_t kSpxFaces = 27252;
constexpr std::size_t kSpxBoundaryFaces = 2760;
// SOURCE.md gives sum |volume| = 118.38 to two decimals.
constexpr double kSpxAbsVolume = 118.38;
constexpr double kSpxAbsVolumeTol = 0.005;
// Midpoints are rounded to float (relative 6e-8 per coordinate); moving boundary midpoints by
// that much changes the total volume by a few 1e-7 at most.
constexpr double kSubdividedVolumeRelTol = 1e-6;

double sumAbsVolume(const TetMesh& mesh) {
  double sum = 0.0;
  for (const Tet& t : mesh.tets) sum += std::fabs(signedVolume(mesh, t));
  return sum;
}

// Conforming: no face has more than two cells, and every face that is not on the boundary has
// exactly two (4T tet faces = B boundary faces + 2 per interior face).
void expectConforming(const TetMesh& mesh, const MeshTopology& topo) {
  EXPECT_EQ(topo.nonManifoldFaceCount, 0u);
  EXPECT_EQ(4 * mesh.tetCount(),
            topo.boundaryFaceCount + 2 * (topo.faces.size() - topo.boundaryFaceCount));
}

void checkLevel(const TetMesh& spx, int levels) {
  SCOPED_TRACE(levels);
  const TetMesh fine = subdivideMesh(spx, levels);
  const std::size_t factor = std::size_t{1} << (3 * levels);
  EXPECT_EQ(fine.tetCount(), kSpxTets * factor);
  const MeshTopology topo = buildTopology(fine);
  EXPECT_EQ(topo.boundaryFaceCount, kSpxBoundaryFaces << (2 * levels));
  expectConforming(fine, topo);
  const double before = sumAbsVolume(spx);
  EXPECT_NEAR(sumAbsVolume(fine), before, kSubdividedVolumeRelTol * before);
  const auto [lo, hi] =
      std::minmax_element(fine.fields[0].values.begin(), fine.fields[0].values.end());
  EXPECT_FLOAT_EQ(*lo, 0.2f);
  EXPECT_FLOAT_EQ(*hi, 1.0f);
}

TEST(SpxFacts, CountsFacesAndRange) {
  VF_REAL_DATA_OR_SKIP(path, "spx/spx.off");
  const TetMesh spx = readOffMesh(path);
  EXPECT_EQ(spx.vertexCount(), kSpxVertices);
  EXPECT_EQ(spx.tetCount(), kSpxTets);
  const MeshTopology topo = buildTopology(spx);
  EXPECT_EQ(topo.faces.size(), kSpxFaces);
  EXPECT_EQ(topo.boundaryFaceCount, kSpxBoundaryFaces);
  expectConforming(spx, topo);
  ASSERT_FALSE(spx.fields.empty());
  const auto [lo, hi] =
      std::minmax_element(spx.fields[0].values.begin(), spx.fields[0].values.end());
  EXPECT_FLOAT_EQ(*lo, 0.2f);
  EXPECT_FLOAT_EQ(*hi, 1.0f);
  std::size_t negative = 0;
  for (const Tet& t : spx.tets) negative += signedVolume(spx, t) < 0.0 ? 1 : 0;
  EXPECT_EQ(negative, 12924u);  // SOURCE.md: 12,924 negative, 12 positive
  EXPECT_NEAR(sumAbsVolume(spx), kSpxAbsVolume, kSpxAbsVolumeTol);
}

TEST(SpxFacts, SubdividedOnceAndTwice) {
  VF_REAL_DATA_OR_SKIP(path, "spx/spx.off");
  const TetMesh spx = readOffMesh(path);
  checkLevel(spx, 1);  // 103,488 tets
  checkLevel(spx, 2);  // 827,904 tets
}

TEST(SpxFacts, SubdividedThreeTimesSlow) {
  VF_REAL_DATA_OR_SKIP(path, "spx/spx.off");
  const TetMesh spx = readOffMesh(path);
  checkLevel(spx, 3);  // 6,623,232 tets
}

}  // namespace
}  // namespace vf
