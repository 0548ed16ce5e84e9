#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "datasets/mesh_io.h"
#include "engine/error.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

// Unit-spaced grids: tet volumes are multiples of 1/6, summed exactly in double.
constexpr double kVolumeTolerance = 1e-9;
// Derived q fields are computed in double and stored as float.
constexpr float kFieldTolerance = 1e-6f;

template <typename T>
void appendBigEndian(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::little) std::reverse(bytes, bytes + sizeof(T));
  out.append(bytes, sizeof(T));
}

struct Grid {
  int ni = 4, nj = 3, nk = 3;
  std::vector<int32_t> iblank;  // empty: no IBLANK array
  int count() const { return ni * nj * nk; }
};

// Point p = i + ni (j + nj k) sits at (i, j, k).
std::string xyzBytes(const Grid& g) {
  std::string out;
  for (int d : {g.ni, g.nj, g.nk}) appendBigEndian(out, int32_t{d});
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < g.nk; ++k) {
      for (int j = 0; j < g.nj; ++j) {
        for (int i = 0; i < g.ni; ++i)
          appendBigEndian(out, static_cast<float>(axis == 0 ? i : axis == 1 ? j : k));
      }
    }
  }
  for (int32_t b : g.iblank) appendBigEndian(out, b);
  return out;
}

// Closed-form solution at point p: rho = 1 + p / 8, momentum (p, -2p, 0.5p) / 16, E = 20 + p.
float rhoAt(int p) {
  return 1.0f + static_cast<float>(p) / 8.0f;
}
std::array<float, 3> momentumAt(int p) {
  const float m = static_cast<float>(p) / 16.0f;
  return {m, -2.0f * m, 0.5f * m};
}
float energyAt(int p) {
  return 20.0f + static_cast<float>(p);
}

std::string qBytes(const Grid& g, std::size_t trailing = 0) {
  std::string out;
  for (int d : {g.ni, g.nj, g.nk}) appendBigEndian(out, int32_t{d});
  for (float h : {2.95f, 0.0f, 2.1e6f, 1.39f}) appendBigEndian(out, h);
  for (int a = 0; a < 5; ++a) {
    for (int p = 0; p < g.count(); ++p) {
      const float v = a == 0   ? rhoAt(p)
                      : a == 4 ? energyAt(p)
                               : momentumAt(p)[static_cast<std::size_t>(a - 1)];
      appendBigEndian(out, v);
    }
  }
  return out + std::string(trailing, '\x7f');
}

struct Files {
  std::filesystem::path xyz;
  std::filesystem::path q;
};

Files writeGrid(const std::string& xyz, const std::string& q) {
  const auto dir = test::scratchDir("p3d");
  Files files{dir / "gridxyz.bin", dir / "gridq.bin"};
  std::ofstream(files.xyz, std::ios::binary) << xyz;
  std::ofstream(files.q, std::ios::binary) << q;
  return files;
}

std::string errorOf(const std::string& xyz, const std::string& q) {
  const Files files = writeGrid(xyz, q);
  try {
    readPlot3dMesh(files.xyz, files.q, "density");
  } catch (const DataError& error) {
    return error.what();
  }
  return "(no error)";
}

double totalVolume(const TetMesh& mesh) {
  double total = 0.0;
  for (const Tet& t : mesh.tets) total += std::abs(signedVolume(mesh, t));
  return total;
}

TEST(Plot3d, FiveConformingTetsPerHex) {
  const Grid g;
  const Files files = writeGrid(xyzBytes(g), qBytes(g));
  const TetMesh mesh = readPlot3dMesh(files.xyz, files.q, "density");
  const int a = g.ni - 1, b = g.nj - 1, c = g.nk - 1;
  EXPECT_EQ(mesh.vertexCount(), static_cast<std::size_t>(g.count()));
  EXPECT_EQ(mesh.tetCount(), static_cast<std::size_t>(5 * a * b * c));
  EXPECT_NEAR(totalVolume(mesh), a * b * c, kVolumeTolerance);
  for (const Tet& t : mesh.tets) EXPECT_GT(std::abs(signedVolume(mesh, t)), 0.1);
  const MeshTopology topology = buildTopology(mesh);
  EXPECT_EQ(topology.nonManifoldFaceCount, 0u);
  // Each boundary quad splits into two triangles; a face that did not conform would show up as
  // extra boundary faces inside the grid.
  EXPECT_EQ(topology.boundaryFaceCount, static_cast<std::size_t>(4 * (a * b + b * c + c * a)));
}

TEST(Plot3d, FieldsInClosedForm) {
  const Grid g;
  const Files files = writeGrid(xyzBytes(g), qBytes(g, 484));  // trailing bytes are ignored
  const TetMesh mesh = readPlot3dMesh(files.xyz, files.q, "pressure");
  ASSERT_EQ(mesh.fields.size(), 7u);
  EXPECT_EQ(mesh.fields[0].name, "pressure");
  const int p = 17;
  const auto m = momentumAt(p);
  const double momentum =
      std::sqrt(double(m[0]) * m[0] + double(m[1]) * m[1] + double(m[2]) * m[2]);
  const double speed = momentum / rhoAt(p);
  const double pressure = 0.4 * (energyAt(p) - 0.5 * rhoAt(p) * speed * speed);
  EXPECT_NEAR(mesh.field("pressure").values[p], pressure, kFieldTolerance * pressure);
  EXPECT_EQ(mesh.field("density").values[p], rhoAt(p));
  EXPECT_NEAR(mesh.field("velocity_magnitude").values[p], speed, kFieldTolerance * speed);
  EXPECT_EQ(mesh.field("energy").values[p], energyAt(p));
  EXPECT_EQ(mesh.field("momentum_y").values[p], m[1]);
  EXPECT_EQ(mesh.positions[p], glm::vec3(p % 4, (p / 4) % 3, p / 12));
  EXPECT_EQ(readPlot3dMesh(files.xyz, files.q, "").fields[0].name, "density");
  EXPECT_THROW(readPlot3dMesh(files.xyz, files.q, "vorticity"), UsageError);
}

TEST(Plot3d, BlankedCellsAreDropped) {
  Grid g;
  g.iblank.assign(static_cast<std::size_t>(g.count()), 1);
  g.iblank[1 + 4 * (1 + 3 * 1)] = 0;  // point (1, 1, 1) is in 8 of the 12 cells
  const Files files = writeGrid(xyzBytes(g), qBytes(g));
  const TetMesh mesh = readPlot3dMesh(files.xyz, files.q, "density");
  EXPECT_EQ(mesh.tetCount(), 5u * 4u);
  for (const Tet& t : mesh.tets) {
    for (int32_t v : t) EXPECT_NE(v, 1 + 4 * (1 + 3 * 1));
  }
  g.iblank.assign(static_cast<std::size_t>(g.count()), -1);
  const Files allBlank = writeGrid(xyzBytes(g), qBytes(g));
  EXPECT_THROW(readPlot3dMesh(allBlank.xyz, allBlank.q, "density"), DataError);
}

TEST(Plot3d, MissingFiles) {
  const Grid g;
  const Files files = writeGrid(xyzBytes(g), qBytes(g));
  try {
    readPlot3dMesh(files.xyz, files.q.string() + ".none", "density");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("gridq.bin.none: cannot open"), std::string::npos);
  }
}

TEST(Plot3d, BadGridHeaders) {
  const Grid g;
  const std::string q = qBytes(g);
  EXPECT_NE(
      errorOf(xyzBytes(g).substr(0, 8), q).find("gridxyz.bin: byte offset 0: the file has 8 bytes"),
      std::string::npos);
  std::string bad = xyzBytes(g);
  bad[7] = 1;  // nj = 1
  EXPECT_NE(errorOf(bad, q).find("byte offset 4: grid size 1 on axis 1"), std::string::npos);
  bad = xyzBytes(g);
  bad[4] = '\xff';  // nj negative
  EXPECT_NE(errorOf(bad, q).find("byte offset 4: grid size -"), std::string::npos);
  // 2^31 - 1 points per axis: refused from the file size, before anything is allocated.
  std::string huge;
  for (int i = 0; i < 3; ++i) appendBigEndian(huge, std::numeric_limits<int32_t>::max());
  huge += std::string(100, '\0');
  EXPECT_NE(errorOf(huge, q).find("needs more than the 112 bytes"), std::string::npos);
  // Fortran record markers: a 12 before the dims.
  std::string fortran;
  appendBigEndian(fortran, int32_t{12});
  fortran += xyzBytes(g);
  EXPECT_NE(errorOf(fortran, q).find("Fortran record markers"), std::string::npos);
}

TEST(Plot3d, TruncatedFiles) {
  const Grid g;
  const std::string xyz = xyzBytes(g);
  EXPECT_NE(errorOf(xyz.substr(0, xyz.size() - 4), qBytes(g)).find("needs more than"),
            std::string::npos);
  const std::string q = qBytes(g);
  const std::string message = errorOf(xyz, q.substr(0, q.size() - 1));
  EXPECT_NE(message.find("gridq.bin: byte offset " + std::to_string(q.size() - 1) +
                         ": the file ends early"),
            std::string::npos)
      << message;
}

TEST(Plot3d, MismatchedSolution) {
  Grid g;
  const std::string xyz = xyzBytes(g);
  g.nk = 2;
  EXPECT_NE(errorOf(xyz, qBytes(g)).find("gridq.bin: byte offset 8: grid size 2 on axis 2 differs"),
            std::string::npos);
}

TEST(Plot3d, NonFiniteCoordinates) {
  const Grid g;
  std::string xyz = xyzBytes(g);
  const std::size_t at = 12 + 4 * (g.count() + 5);  // y of point 5
  std::string nan;
  appendBigEndian(nan, std::numeric_limits<float>::quiet_NaN());
  xyz.replace(at, 4, nan);
  EXPECT_NE(
      errorOf(xyz, qBytes(g))
          .find("byte offset " + std::to_string(at) + ": point 5 has a non-finite coordinate"),
      std::string::npos);
}

}  // namespace
}  // namespace vf
