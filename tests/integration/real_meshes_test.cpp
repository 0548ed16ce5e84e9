// The real meshes of ../shared/data/real load with the counts and ranges their SOURCE.md states
// (verified there by an independent parser), and survive a write/read round trip bit for bit.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "datasets/mesh_io.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

// SOURCE.md ranges are printed to 4-6 significant digits.
constexpr float kPrintedRangeTolerance = 1e-4f;

std::pair<float, float> range(const std::vector<float>& values) {
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  return {*lo, *hi};
}

// .off keeps one field, .vtu all of them: compare the first `fieldCount`.
void expectBitExact(const TetMesh& a, const TetMesh& b, std::size_t fieldCount = 1) {
  ASSERT_EQ(a.vertexCount(), b.vertexCount());
  ASSERT_EQ(a.tetCount(), b.tetCount());
  EXPECT_EQ(
      std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * sizeof(glm::vec3)),
      0);
  EXPECT_EQ(a.tets, b.tets);
  ASSERT_GE(a.fields.size(), fieldCount);
  ASSERT_GE(b.fields.size(), fieldCount);
  for (std::size_t f = 0; f < fieldCount; ++f) {
    EXPECT_EQ(a.fields[f].name, b.fields[f].name);
    EXPECT_EQ(std::memcmp(a.fields[f].values.data(), b.fields[f].values.data(),
                          a.fields[f].values.size() * sizeof(float)),
              0);
  }
}

// Big-endian int32 words at the start of a PLOT3D file, read independently of the reader.
std::vector<int32_t> bigEndianWords(const std::filesystem::path& path, std::size_t offset,
                                    std::size_t count) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(offset));
  std::vector<unsigned char> bytes(4 * count);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  std::vector<int32_t> words(count);
  for (std::size_t i = 0; i < count; ++i) {
    const uint32_t u = (uint32_t{bytes[4 * i]} << 24) | (uint32_t{bytes[4 * i + 1]} << 16) |
                       (uint32_t{bytes[4 * i + 2]} << 8) | uint32_t{bytes[4 * i + 3]};
    std::memcpy(&words[i], &u, 4);
  }
  return words;
}

// A structured grid of a x b x c hexes split into tets conformingly has only its outer quads,
// two triangles each, as boundary faces, and no face used by more than two tets.
void expectConformingGrid(const TetMesh& mesh, long long a, long long b, long long c) {
  const MeshTopology topology = buildTopology(mesh);
  EXPECT_EQ(topology.nonManifoldFaceCount, 0u);
  EXPECT_EQ(topology.boundaryFaceCount, static_cast<std::size_t>(4 * (a * b + b * c + c * a)));
}

TEST(RealMeshes, Spx) {
  VF_REAL_DATA_OR_SKIP(path, "spx/spx.off");
  const TetMesh mesh = readOffMesh(path);
  EXPECT_EQ(mesh.vertexCount(), 2896u);
  EXPECT_EQ(mesh.tetCount(), 12936u);
  const auto [lo, hi] = range(mesh.field("scalar").values);
  EXPECT_FLOAT_EQ(lo, 0.2f);
  EXPECT_FLOAT_EQ(hi, 1.0f);
  float minX = mesh.positions[0].x;
  float maxZ = mesh.positions[0].z;
  for (const auto& p : mesh.positions) {
    minX = std::min(minX, p.x);
    maxZ = std::max(maxZ, p.z);
  }
  EXPECT_NEAR(minX, 4.06067f, kPrintedRangeTolerance);
  EXPECT_NEAR(maxZ, 0.725f, kPrintedRangeTolerance);
}

TEST(RealMeshes, SpxRoundTripsThroughOffAndVtu) {
  VF_REAL_DATA_OR_SKIP(path, "spx/spx.off");
  const TetMesh mesh = readOffMesh(path);
  const auto dir = test::scratchDir("spx");
  writeOffMesh(mesh, dir / "spx.off");
  expectBitExact(mesh, readOffMesh(dir / "spx.off"));
  writeVtuMesh(mesh, dir / "spx.vtu");
  expectBitExact(mesh, readVtuMesh(dir / "spx.vtu"));
}

TEST(RealMeshes, LoxPostTetsVtk) {
  VF_REAL_DATA_OR_SKIP(path, "lox_post_tets_vtk/post.vtk");
  const TetMesh mesh = readVtkLegacyMesh(path);
  EXPECT_EQ(mesh.vertexCount(), 2288u);
  EXPECT_EQ(mesh.tetCount(), 8750u);
  const auto [lo, hi] = range(mesh.field("Pressure").values);
  EXPECT_NEAR(lo, 0.35537f, kPrintedRangeTolerance);
  EXPECT_NEAR(hi, 1.64124f, kPrintedRangeTolerance);
  const MeshTopology topology = buildTopology(mesh);
  EXPECT_EQ(topology.boundaryFaceCount, 1980u);
  EXPECT_EQ(topology.nonManifoldFaceCount, 0u);
  const auto dir = test::scratchDir("post");
  writeVtuMesh(mesh, dir / "post.vtu");
  expectBitExact(mesh, readVtuMesh(dir / "post.vtu"));
}

TEST(RealMeshes, BluntFin) {
  VF_REAL_DATA_OR_SKIP(xyz, "bluntfin/bluntfinxyz.bin");
  VF_REAL_DATA_OR_SKIP(q, "bluntfin/bluntfinq.bin");
  const TetMesh mesh = readPlot3dMesh(xyz, q, "density");
  EXPECT_EQ(mesh.vertexCount(), 40960u);
  EXPECT_EQ(mesh.tetCount(), 187395u);  // 5 x 39 x 31 x 31
  const auto [lo, hi] = range(mesh.fields[0].values);
  EXPECT_EQ(mesh.fields[0].name, "density");
  EXPECT_NEAR(lo, 0.1926f, kPrintedRangeTolerance);
  EXPECT_NEAR(hi, 4.9775f, kPrintedRangeTolerance);
  const auto [plo, phi] = range(mesh.field("pressure").values);
  EXPECT_NEAR(plo, 0.2595f, kPrintedRangeTolerance);
  EXPECT_NEAR(phi, 10.0127f, kPrintedRangeTolerance);
  expectConformingGrid(mesh, 39, 31, 31);
  const auto dir = test::scratchDir("bluntfin");
  writeVtuMesh(mesh, dir / "bluntfin.vtu");
  expectBitExact(mesh, readVtuMesh(dir / "bluntfin.vtu"), mesh.fields.size());
}

TEST(RealMeshes, OxygenPostBlanking) {
  VF_REAL_DATA_OR_SKIP(xyz, "lox_post/postxyz.bin");
  VF_REAL_DATA_OR_SKIP(q, "lox_post/postq.bin");
  // Before blanking: 5 tets for each hex of the 38 x 76 x 38 grid.
  const std::vector<int32_t> dims = bigEndianWords(xyz, 0, 3);
  ASSERT_EQ(dims, (std::vector<int32_t>{38, 76, 38}));
  const long long hexes = 37LL * 75 * 37;
  EXPECT_EQ(5 * hexes, 513375);
  // Count the hexes with a blanked corner straight from the IBLANK array after x, y, z.
  const std::size_t n = 38 * 76 * 38;
  const std::vector<int32_t> iblank = bigEndianWords(xyz, 12 + 12 * n, n);
  long long blankedHexes = 0;
  for (int k = 0; k < 37; ++k) {
    for (int j = 0; j < 75; ++j) {
      for (int i = 0; i < 37; ++i) {
        bool blanked = false;
        for (int b = 0; b < 8; ++b) {
          const std::size_t p = static_cast<std::size_t>(
              (i + (b & 1)) + 38 * ((j + ((b >> 1) & 1)) + 76 * (k + (b >> 2))));
          blanked = blanked || iblank[p] <= 0;
        }
        blankedHexes += blanked ? 1 : 0;
      }
    }
  }
  const TetMesh mesh = readPlot3dMesh(xyz, q, "velocity_magnitude");
  EXPECT_EQ(mesh.vertexCount(), n);
  EXPECT_EQ(static_cast<long long>(mesh.tetCount()), 5 * (hexes - blankedHexes));
  EXPECT_EQ(mesh.tetCount(), 492840u);  // 4,107 of the 102,675 hexes touch a blanked point
  const auto [lo, hi] = range(mesh.fields[0].values);
  EXPECT_EQ(mesh.fields[0].name, "velocity_magnitude");
  EXPECT_NEAR(lo, 0.0f, kPrintedRangeTolerance);
  EXPECT_NEAR(hi, 1.3914f, kPrintedRangeTolerance);
}

TEST(RealMeshes, Combustor) {
  VF_REAL_DATA_OR_SKIP(xyz, "combustor/combxyz.bin");
  VF_REAL_DATA_OR_SKIP(q, "combustor/combq.bin");
  const TetMesh mesh = readPlot3dMesh(xyz, q, "density");
  EXPECT_EQ(mesh.vertexCount(), 47025u);
  EXPECT_EQ(mesh.tetCount(), 215040u);  // 5 x 56 x 32 x 24
  const auto [lo, hi] = range(mesh.fields[0].values);
  EXPECT_NEAR(lo, 0.197813f, kPrintedRangeTolerance);
  EXPECT_NEAR(hi, 0.710419f, kPrintedRangeTolerance);
  expectConformingGrid(mesh, 56, 32, 24);
}

}  // namespace
}  // namespace vf
