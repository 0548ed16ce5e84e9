#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "datasets/mesh_io.h"
#include "engine/error.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

std::filesystem::path writeText(const std::string& name, const std::string& text) {
  const auto path = test::scratchDir(name) / name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// Runs readOffMesh on `text` and returns the DataError message (empty if none was thrown). Blanks
// are appended so that the header's size check passes and the parser reaches the fault under test.
std::string offError(const std::string& text) {
  const auto path = writeText("bad.off", text + std::string(64, ' '));
  try {
    readOffMesh(path);
  } catch (const DataError& error) {
    return error.what();
  }
  return {};
}

std::string fileName() {
  return "bad.off";
}

const char* kTwoTets =
    "5 2\n"
    "0 0 0 0.5\n"
    "1 0 0 1\n"
    "0 1 0 2\n"
    "0 0 1 3\n"
    "1 1 1 4\n"
    "0 1 2 3\n"
    "1 2 3 4\n";

TEST(OffIo, ReadsCountsOnOneLine) {
  const TetMesh mesh = readOffMesh(writeText("one.off", kTwoTets));
  ASSERT_EQ(mesh.vertexCount(), 5u);
  ASSERT_EQ(mesh.tetCount(), 2u);
  EXPECT_EQ(mesh.positions[1].x, 1.0f);
  EXPECT_EQ(mesh.positions[4].z, 1.0f);
  EXPECT_EQ(mesh.tets[1], (Tet{1, 2, 3, 4}));
  ASSERT_EQ(mesh.fields.size(), 1u);
  EXPECT_EQ(mesh.fields[0].name, "scalar");
  EXPECT_EQ(mesh.fields[0].values[0], 0.5f);
  EXPECT_EQ(mesh.fields[0].values[4], 4.0f);
}

TEST(OffIo, ReadsCountsOnTwoLinesAfterKeyword) {
  const TetMesh mesh = readOffMesh(writeText(
      "two.off", "TOFF\n# comment\n4\n1\n\n0 0 0 1\n+1 0 0 1e0\n0 1 0 1\n0 0 1 -1.5e-1\n3 2 1 0"));
  EXPECT_EQ(mesh.vertexCount(), 4u);
  EXPECT_EQ(mesh.tets[0], (Tet{3, 2, 1, 0}));
  EXPECT_EQ(mesh.fields[0].values[3], -0.15f);
}

TEST(OffIo, WriteThenReadIsBitExact) {
  TetMesh mesh;
  // Values whose shortest decimal form is long, tiny or negative zero: all must come back exactly.
  mesh.positions = {{0.1f, 1.0f / 3.0f, -0.0f},
                    {std::numeric_limits<float>::denorm_min(), 1e-30f, 3.4e38f},
                    {std::nextafter(1.0f, 2.0f), -7.25f, 12345.678f},
                    {0.0f, 0.0f, 1.0f}};
  mesh.tets = {{0, 1, 2, 3}, {3, 2, 1, 0}};
  mesh.fields.push_back({"scalar", {0.2f, 1.0f, std::numeric_limits<float>::min(), -2.5f}});
  const auto path = test::scratchDir("rt") / "rt.off";
  writeOffMesh(mesh, path);
  const TetMesh back = readOffMesh(path);
  ASSERT_EQ(back.vertexCount(), mesh.vertexCount());
  EXPECT_EQ(std::memcmp(back.positions.data(), mesh.positions.data(),
                        mesh.positions.size() * sizeof(glm::vec3)),
            0);
  EXPECT_EQ(back.tets, mesh.tets);
  EXPECT_EQ(std::memcmp(back.fields[0].values.data(), mesh.fields[0].values.data(),
                        mesh.fields[0].values.size() * sizeof(float)),
            0);
}

TEST(OffIo, FailedWriteKeepsExistingFile) {
  const auto path = writeText("keep.off", "original");
  TetMesh mesh;
  mesh.positions = {{0, 0, 0}};
  mesh.fields.push_back({"scalar", {1.0f, 2.0f}});  // wrong size: the writer refuses
  EXPECT_THROW(writeOffMesh(mesh, path), DataError);
  std::ifstream in(path);
  std::string content;
  std::getline(in, content);
  EXPECT_EQ(content, "original");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(path.parent_path()),
                          std::filesystem::directory_iterator()),
            1);
}

TEST(OffIo, MissingFileNamesIt) {
  try {
    readOffMesh("/nonexistent/dir/none.off");
    FAIL() << "no error";
  } catch (const DataError& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/dir/none.off"), std::string::npos);
  }
}

TEST(OffIo, TruncatedFileNamesLine) {
  // Header, 5 vertices, then only one of two tets: the error is at the end, line 8.
  const std::string text = std::string(kTwoTets).substr(0, std::strlen(kTwoTets) - 8);
  const std::string message = offError(text);
  EXPECT_NE(message.find(fileName() + ":8:"), std::string::npos) << message;
  EXPECT_NE(message.find("unexpected end of file"), std::string::npos) << message;
}

TEST(OffIo, TruncatedInsideARecord) {
  const std::string message = offError("2 1\n0 0 0 1\n1 1");
  EXPECT_NE(message.find(":3: vertex 1: the line ends after 2 of 4 values"), std::string::npos)
      << message;
}

TEST(OffIo, TooFewTetsDeclared) {
  std::string text = kTwoTets;
  text[2] = '1';  // "5 1": the second tet line is left over
  const std::string message = offError(text);
  EXPECT_NE(message.find(":8: unexpected '1' after the 1 tetrahedra"), std::string::npos)
      << message;
}

TEST(OffIo, TooManyVerticesDeclaredShiftsRecords) {
  std::string text = kTwoTets;
  text[0] = '6';  // the first tet line is read as a sixth vertex, then the tets run out
  const std::string message = offError(text);
  EXPECT_NE(message.find(fileName() + ":"), std::string::npos) << message;
  EXPECT_FALSE(message.empty());
}

TEST(OffIo, IndexOutOfRange) {
  std::string text = kTwoTets;
  text.replace(text.size() - 2, 1, "5");  // "1 2 3 5" with 5 vertices
  const std::string message = offError(text);
  EXPECT_NE(message.find(":8: tetrahedron 1: vertex index 5 is out of range [0, 5)"),
            std::string::npos)
      << message;
  EXPECT_NE(offError("4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 1 2 -1\n")
                .find(":6: tetrahedron 0: vertex index -1 is out of range"),
            std::string::npos);
}

TEST(OffIo, NegativeAndHugeCounts) {
  EXPECT_NE(offError("-4 1\n").find(":1: vertex count -4 is negative"), std::string::npos);
  EXPECT_NE(offError("4\n-1\n").find(":2: tetrahedron count -1 is negative"), std::string::npos);
  EXPECT_NE(offError("1000000000000 1\n").find("exceeds the supported maximum"), std::string::npos);
  // Within int32 but far beyond what 80 bytes can hold: refused before allocating 12 GB.
  const std::string message = offError(std::string("1000000000 1\n") + std::string(60, ' '));
  EXPECT_NE(message.find("which need at least"), std::string::npos) << message;
  EXPECT_NE(offError("0 0\n").find("needs at least one of each"), std::string::npos);
  EXPECT_NE(offError("99999999999999999999999 1\n").find("expected vertex count"),
            std::string::npos);
}

TEST(OffIo, NonFiniteCoordinates) {
  EXPECT_NE(offError("4 1\n0 0 0 0\nnan 0 0 0\n0 1 0 0\n0 0 1 0\n0 1 2 3\n")
                .find(":3: vertex 1: coordinate x is not finite"),
            std::string::npos);
  EXPECT_NE(offError("4 1\n0 0 0 0\n1 0 0 0\n0 1 inf 0\n0 0 1 0\n0 1 2 3\n")
                .find(":4: vertex 2: coordinate z is not finite"),
            std::string::npos);
  // Beyond float range counts as infinite.
  EXPECT_NE(offError("4 1\n0 0 0 0\n1 0 0 0\n0 1e39 0 0\n0 0 1 0\n0 1 2 3\n")
                .find(":4: vertex 2: coordinate y is not finite"),
            std::string::npos);
}

TEST(OffIo, GarbageValues) {
  EXPECT_NE(
      offError("4 1\n0 0 0 0\n1 0 x 0\n").find(":3: expected a number (vertex x y z s), got 'x'"),
      std::string::npos);
  EXPECT_NE(offError("4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 1 2.5 3\n")
                .find(":6: expected a vertex index"),
            std::string::npos);
  EXPECT_NE(offError("4 1\n0 0 0 0 7\n").find(":2: vertex 0: more than 4 values"),
            std::string::npos);
  EXPECT_NE(offError("4 1 9\n").find(":1: unexpected '9' after the vertex and tetrahedron counts"),
            std::string::npos);
  EXPECT_NE(offError("").find("unexpected end of file, expected vertex count"), std::string::npos);
  EXPECT_NE(offError(std::string("4 1\n\0\0\0", 7)).find("expected a number"), std::string::npos);
}

}  // namespace
}  // namespace vf
