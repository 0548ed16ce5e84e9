#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "datasets/mesh_io.h"
#include "datasets/volume_io.h"
#include "engine/error.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

// Unit-cube cells have volumes that are exact sums of multiples of 1/6 in double.
constexpr double kVolumeTolerance = 1e-12;

std::filesystem::path writeFile(const std::string& name, const std::string& bytes) {
  const auto path = test::scratchDir(name) / name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

template <typename T>
void appendBigEndian(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::little) std::reverse(bytes, bytes + sizeof(T));
  out.append(bytes, sizeof(T));
}

template <typename F>
std::string errorOf(F&& read) {
  try {
    read();
  } catch (const DataError& error) {
    return error.what();
  }
  return "(no error)";
}

std::string meshError(const std::string& text) {
  const auto path = writeFile("bad.vtk", text);
  return errorOf([&] { readVtkLegacyMesh(path); });
}

std::string volumeError(const std::string& text) {
  const auto path = writeFile("bad.vtk", text);
  return errorOf([&] { readVtkStructuredPoints(path); });
}

double totalVolume(const TetMesh& mesh) {
  double total = 0.0;
  for (const Tet& t : mesh.tets) total += std::abs(signedVolume(mesh, t));
  return total;
}

const std::string kHeader = "# vtk DataFile Version 3.0\ntest\nASCII\nDATASET UNSTRUCTURED_GRID\n";

// Two tets sharing the face 1 2 3, with a scalar, a FIELD array and vectors to skip.
const std::string kTwoTets = kHeader +
                             "POINTS 5 float\n"
                             "0 0 0  1 0 0  0 1 0\n"
                             "0 0 1  1 1 1\n"
                             "\n"
                             "CELLS 2 10\n"
                             "4 0 1 2 3\n"
                             "4 1 2 3 4\n"
                             "CELL_TYPES 2\n"
                             "10\n10\n"
                             "CELL_DATA 2\n"
                             "SCALARS cellid int 1\nLOOKUP_TABLE default\n0 1\n"
                             "POINT_DATA 5\n"
                             "SCALARS temperature double\n"
                             "LOOKUP_TABLE default\n"
                             "0.5 1.5 2.5 3.5 4.5\n"
                             "VECTORS velocity float\n"
                             "0 0 0 1 1 1 2 2 2 3 3 3 4 4 4\n"
                             "FIELD FieldData 2\n"
                             "pressure 1 5 float\n"
                             "10 11 12 13 14\n"
                             "stress 2 5 float\n"
                             "0 0 0 0 0 0 0 0 0 0\n";

TEST(VtkLegacy, ReadsAsciiTetsWithFields) {
  const TetMesh mesh = readVtkLegacyMesh(writeFile("two.vtk", kTwoTets));
  ASSERT_EQ(mesh.vertexCount(), 5u);
  ASSERT_EQ(mesh.tetCount(), 2u);
  EXPECT_EQ(mesh.tets[1], (Tet{1, 2, 3, 4}));
  EXPECT_EQ(mesh.positions[4], glm::vec3(1, 1, 1));
  ASSERT_EQ(mesh.fields.size(), 2u);
  EXPECT_EQ(mesh.fields[0].name, "temperature");
  EXPECT_EQ(mesh.fields[0].values[4], 4.5f);
  EXPECT_EQ(mesh.fields[1].name, "pressure");
  EXPECT_EQ(mesh.fields[1].values[2], 12.0f);
}

std::string binaryTwoTets(bool version51) {
  std::string out = "# vtk DataFile Version " + std::string(version51 ? "5.1" : "3.0") +
                    "\nbinary test\nBINARY\nDATASET UNSTRUCTURED_GRID\n";
  out += "FIELD FieldData 1\nProperties 1 2 float\n";
  appendBigEndian(out, 1.0f);
  appendBigEndian(out, 2.0f);
  out += "\nPOINTS 5 double\n";
  const double points[15] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  for (double p : points) appendBigEndian(out, p);
  if (version51) {
    out += "\nCELLS 3 8\nOFFSETS vtktypeint64\n";
    for (int64_t o : {0, 4, 8}) appendBigEndian(out, o);
    out += "\nCONNECTIVITY vtktypeint64\n";
    for (int64_t id : {0, 1, 2, 3, 1, 2, 3, 4}) appendBigEndian(out, id);
  } else {
    out += "\nCELLS 2 10\n";
    for (int32_t v : {4, 0, 1, 2, 3, 4, 1, 2, 3, 4}) appendBigEndian(out, v);
  }
  out += "\nCELL_TYPES 2\n";
  appendBigEndian(out, int32_t{10});
  appendBigEndian(out, int32_t{10});
  out += "\nPOINT_DATA 5\nSCALARS level unsigned_short 1\nLOOKUP_TABLE default\n";
  for (uint16_t v : {10, 20, 30, 40, 65535}) appendBigEndian(out, v);
  out += "\nMETADATA\nINFORMATION 0\n\n";
  out += "FIELD FieldData 1\nPressure 1 5 float\n";
  for (float v : {0.25f, 0.5f, 0.75f, 1.0f, 1.25f}) appendBigEndian(out, v);
  out += "\n";
  return out;
}

TEST(VtkLegacy, ReadsBigEndianBinary) {
  for (const bool version51 : {false, true}) {
    const TetMesh mesh = readVtkLegacyMesh(writeFile("bin.vtk", binaryTwoTets(version51)));
    ASSERT_EQ(mesh.tetCount(), 2u) << version51;
    EXPECT_EQ(mesh.tets[0], (Tet{0, 1, 2, 3}));
    EXPECT_EQ(mesh.tets[1], (Tet{1, 2, 3, 4}));
    EXPECT_EQ(mesh.positions[3], glm::vec3(0, 0, 1));
    ASSERT_EQ(mesh.fields.size(), 2u);
    EXPECT_EQ(mesh.fields[0].name, "level");
    EXPECT_EQ(mesh.fields[0].values[4], 65535.0f);
    EXPECT_EQ(mesh.fields[1].name, "Pressure");
    EXPECT_EQ(mesh.fields[1].values[1], 0.5f);
  }
}

TEST(VtkLegacy, ReadsVersion51AsciiOffsets) {
  const std::string text =
      "# vtk DataFile Version 5.1\nx\nASCII\nDATASET UNSTRUCTURED_GRID\n"
      "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
      "METADATA\nINFORMATION 1\nNAME L2_NORM_RANGE LOCATION vtkDataArray\n"
      "DATA 2 0 1\n\n"
      "CELLS 2 4\nOFFSETS vtktypeint64\n0 4\nCONNECTIVITY vtktypeint64\n"
      "3 2 1 0\nCELL_TYPES 1\n10\n";
  const TetMesh mesh = readVtkLegacyMesh(writeFile("v51.vtk", text));
  ASSERT_EQ(mesh.tetCount(), 1u);
  EXPECT_EQ(mesh.tets[0], (Tet{3, 2, 1, 0}));
  EXPECT_TRUE(mesh.fields.empty());
}

TEST(VtkLegacy, TetrahedralizesHexWedgePyramid) {
  // A unit cube (hexahedron), a wedge of volume 1/2 beside it and a pyramid of volume 1/3 on
  // top: the tets must fill exactly 1 + 1/2 + 1/3.
  const std::string text = kHeader +
                           "POINTS 13 float\n"
                           "0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1\n"
                           "2 0 0 2 0 1 1 2 0 1 2 1 0.5 0.5 2\n"
                           "CELLS 3 22\n"
                           "8 0 1 2 3 4 5 6 7\n"
                           "6 1 8 2 5 9 6\n"
                           "5 4 5 6 7 12\n"
                           "CELL_TYPES 3\n12 13 14\n";
  const TetMesh mesh = readVtkLegacyMesh(writeFile("mixed.vtk", text));
  EXPECT_NEAR(totalVolume(mesh), 1.0 + 0.5 + 1.0 / 3.0, kVolumeTolerance);
  // Hexahedra give 5 or 6 tets, wedges 3, pyramids 2.
  EXPECT_GE(mesh.tetCount(), 10u);
  EXPECT_LE(mesh.tetCount(), 11u);
}

TEST(VtkLegacy, RefusesOtherCellTypes) {
  const std::string text = kHeader +
                           "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nCELLS 1 4\n3 0 1 2\n"
                           "CELL_TYPES 1\n5\n";
  const std::string message = meshError(text);
  EXPECT_NE(message.find("bad.vtk:10:"), std::string::npos) << message;
  EXPECT_NE(message.find("cell 0: cell type VTK_TRIANGLE (5) is not supported"), std::string::npos)
      << message;
  EXPECT_NE(meshError(kHeader + "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nCELLS 1 4\n3 0 1 2\n"
                                "CELL_TYPES 1\n77\n")
                .find("VTK_BEZIER_QUADRILATERAL (77)"),
            std::string::npos);
}

TEST(VtkLegacy, BadHeaders) {
  EXPECT_NE(meshError("hello\n").find("bad.vtk:1: not a VTK legacy file"), std::string::npos);
  EXPECT_NE(meshError("# vtk DataFile Version 3.0\nt\nTEXT\n").find("bad.vtk:3: expected ASCII"),
            std::string::npos);
  EXPECT_NE(meshError("# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\n")
                .find("DATASET POLYDATA is not supported"),
            std::string::npos);
  EXPECT_NE(meshError("# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS\n")
                .find("holds a volume"),
            std::string::npos);
  EXPECT_NE(meshError(kHeader + "POINTS 1 float\n0 0 0\nPOLYGONS 1 2\n")
                .find(":7: unknown keyword 'polygons'"),
            std::string::npos);
}

TEST(VtkLegacy, MissingFile) {
  const std::string message = errorOf([] { readVtkLegacyMesh("/nonexistent/x.vtk"); });
  EXPECT_NE(message.find("/nonexistent/x.vtk: cannot open"), std::string::npos) << message;
}

TEST(VtkLegacy, TruncatedFiles) {
  // ASCII: the data stops inside POINTS (after the last line end, so on line 7).
  const std::string ascii = meshError(kHeader + "POINTS 3 float\n0 0 0 1 0 0 0 1    \n");
  EXPECT_NE(ascii.find("bad.vtk:7: unexpected end of file, expected POINTS"), std::string::npos)
      << ascii;
  EXPECT_NE(meshError(kHeader + "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n").find("no CELLS"),
            std::string::npos);
  // Binary: cut inside the connectivity; the error names a byte offset.
  const std::string full = binaryTwoTets(false);
  const std::size_t cut = full.find("CELLS 2 10\n") + 11 + 8;
  const std::string binary = meshError(full.substr(0, cut));
  EXPECT_NE(binary.find("bad.vtk: byte offset"), std::string::npos) << binary;
  EXPECT_NE(binary.find("CELLS: 10 values need 40 bytes but only 8 remain"), std::string::npos)
      << binary;
}

TEST(VtkLegacy, WrongCounts) {
  EXPECT_NE(meshError(kHeader + "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 6\n4 0 1 2 3 0\n"
                                "CELL_TYPES 1\n10\n")
                .find("CELLS size 6 but the 1 cells use 5"),
            std::string::npos);
  EXPECT_NE(meshError(kHeader + "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\n"
                                "CELL_TYPES 2\n10 10\n")
                .find("CELL_TYPES count 2 differs from the CELLS count 1"),
            std::string::npos);
  EXPECT_NE(meshError(kHeader + "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n9 0 1 2 3\n"
                                "CELL_TYPES 1\n10\n")
                .find("cell 0 claims 9 points"),
            std::string::npos);
  EXPECT_NE(meshError(kHeader + "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 4\n3 0 1 2\n"
                                "CELL_TYPES 1\n10\n")
                .find("cell 0 (VTK_TETRA (10)) has 3 points, expected 4"),
            std::string::npos);
  EXPECT_NE(meshError(kHeader + "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\n"
                                "CELL_TYPES 1\n10\nPOINT_DATA 3\n")
                .find("POINT_DATA count 3 differs from the POINTS count 4"),
            std::string::npos);
}

TEST(VtkLegacy, IndexOutOfRange) {
  const std::string message = meshError(
      kHeader +
      "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 4\nCELL_TYPES 1\n10\n");
  EXPECT_NE(message.find("cell 0: point index 4 is out of range [0, 4)"), std::string::npos)
      << message;
  EXPECT_NE(
      meshError(
          kHeader +
          "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 -1 2 3\nCELL_TYPES 1\n10\n")
          .find("point index -1 is out of range"),
      std::string::npos);
}

TEST(VtkLegacy, NegativeAndHugeCounts) {
  EXPECT_NE(meshError(kHeader + "POINTS -5 float\n").find(":5: POINTS count -5 is outside"),
            std::string::npos);
  EXPECT_NE(meshError(kHeader + "POINTS 1000000000000 float\n").find("is outside [0, 2147483647]"),
            std::string::npos);
  // Within range but far more than the file holds: refused before 12 GB are allocated.
  const std::string message = meshError(kHeader + "POINTS 1000000000 float\n0 0 0\n");
  EXPECT_NE(message.find("POINTS: 3000000000 values need at least"), std::string::npos) << message;
  std::string binary =
      "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\n"
      "POINTS 2000000000 float\n";
  binary += std::string(64, '\0');
  EXPECT_NE(meshError(binary).find("values need 24000000000 bytes but only 64 remain"),
            std::string::npos);
  // Two 32-bit counts whose product of bytes does not fit in 64 bits.
  EXPECT_NE(meshError("# vtk DataFile Version 3.0\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\n"
                      "FIELD f 1\nbig 2000000000 2000000000 double\n" +
                      std::string(64, '\0'))
                .find("FIELD array: 4000000000000000000 values need more bytes"),
            std::string::npos);
}

TEST(VtkLegacy, NonFiniteCoordinates) {
  const std::string message = meshError(
      kHeader +
      "POINTS 4 float\n0 0 0 1 0 0 0 nan 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n");
  EXPECT_NE(message.find("point 2 has a non-finite coordinate"), std::string::npos) << message;
  std::string binary =
      "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\n"
      "POINTS 1 float\n";
  appendBigEndian(binary, 0.0f);
  appendBigEndian(binary, std::numeric_limits<float>::infinity());
  appendBigEndian(binary, 0.0f);
  EXPECT_NE(meshError(binary).find("point 0 has a non-finite coordinate"), std::string::npos);
}

TEST(VtkLegacy, UnknownDataType) {
  EXPECT_NE(meshError(kHeader + "POINTS 1 quaternion\n").find(":5: unknown data type 'quaternion'"),
            std::string::npos);
}

std::string structuredPoints(bool binary, const std::string& type, const std::string& values) {
  return "# vtk DataFile Version 2.0\nvolume\n\n" + std::string(binary ? "BINARY" : "ASCII") +
         "\n\nDATASET STRUCTURED_POINTS\nDIMENSIONS 3 2 2\nASPECT_RATIO 0.5 1 2\n"
         "ORIGIN 1 2 3\n\nPOINT_DATA 12\nSCALARS density " +
         type + "\nLOOKUP_TABLE default\n" + values;
}

TEST(VtkLegacy, StructuredPointsAscii) {
  const Volume v = readVtkStructuredPoints(
      writeFile("sp.vtk", structuredPoints(false, "short", "0 1 2 3 4 5 6 7 8 9 10 -11\n")));
  EXPECT_EQ(v.dims, glm::ivec3(3, 2, 2));
  EXPECT_EQ(v.spacing, glm::dvec3(0.5, 1, 2));
  EXPECT_EQ(v.origin, glm::dvec3(1, 2, 3));
  EXPECT_EQ(v.sourceType, ScalarType::I16);
  EXPECT_EQ(v.fieldName, "density");
  EXPECT_EQ(v.at(2, 1, 1), -11.0f);
  EXPECT_EQ(v.at(1, 0, 1), 7.0f);
}

TEST(VtkLegacy, StructuredPointsBinaryTypes) {
  struct Case {
    const char* name;
    ScalarType expected;
  };
  for (const Case c : {Case{"unsigned_char", ScalarType::U8}, Case{"short", ScalarType::I16},
                       Case{"unsigned_short", ScalarType::U16}, Case{"int", ScalarType::F32},
                       Case{"float", ScalarType::F32}, Case{"double", ScalarType::F32}}) {
    std::string values;
    for (int i = 0; i < 12; ++i) {
      const std::string t = c.name;
      if (t == "unsigned_char") values += static_cast<char>(i * 20);
      if (t == "short") appendBigEndian(values, static_cast<int16_t>(-i * 100));
      if (t == "unsigned_short") appendBigEndian(values, static_cast<uint16_t>(i * 5000));
      if (t == "int") appendBigEndian(values, static_cast<int32_t>(i * 100000));
      if (t == "float") appendBigEndian(values, static_cast<float>(i) * 0.25f);
      if (t == "double") appendBigEndian(values, static_cast<double>(i) * 0.125);
    }
    // Vectors after the scalars are skipped.
    values += "\nVECTORS v float\n" + std::string(12 * 3 * 4, '\x01');
    const Volume v =
        readVtkStructuredPoints(writeFile("sp.vtk", structuredPoints(true, c.name, values)));
    EXPECT_EQ(v.sourceType, c.expected) << c.name;
    const std::string t = c.name;
    const float expectedLast = t == "unsigned_char"    ? 220.0f
                               : t == "short"          ? -1100.0f
                               : t == "unsigned_short" ? 55000.0f
                               : t == "int"            ? 1100000.0f
                               : t == "float"          ? 2.75f
                                                       : 1.375f;
    EXPECT_EQ(v.at(2, 1, 1), expectedLast) << c.name;
  }
}

TEST(VtkLegacy, StructuredPointsColorScalars) {
  // VTK writes unsigned char scalars as one-component COLOR_SCALARS, scaled to [0, 1] in ASCII.
  const std::string text =
      "# vtk DataFile Version 5.1\nv\nASCII\nDATASET STRUCTURED_POINTS\n"
      "DIMENSIONS 2 1 1\nSPACING 1 1 1\nORIGIN 0 0 0\nPOINT_DATA 2\n"
      "COLOR_SCALARS val 1\n0.00392157 1\n";
  const Volume v = readVtkStructuredPoints(writeFile("cs.vtk", text));
  EXPECT_EQ(v.sourceType, ScalarType::U8);
  EXPECT_EQ(v.at(0, 0, 0), 1.0f);
  EXPECT_EQ(v.at(1, 0, 0), 255.0f);
}

TEST(VtkLegacy, StructuredPointsBadInput) {
  EXPECT_NE(volumeError(structuredPoints(false, "short", "0 1 2\n"))
                .find("SCALARS: 12 values need at least 23 bytes but only 6 remain"),
            std::string::npos);
  EXPECT_NE(volumeError(structuredPoints(false, "short", "0 1 2 3 4 5 6 7 8 9 10 x\n"))
                .find("bad.vtk:14: expected SCALARS, got 'x'"),
            std::string::npos);
  EXPECT_NE(volumeError("# vtk DataFile Version 2.0\nv\nASCII\nDATASET STRUCTURED_POINTS\n"
                        "DIMENSIONS 100000 100000 100000\nPOINT_DATA 1\n")
                .find("POINT_DATA count 1 differs from the DIMENSIONS product"),
            std::string::npos);
  EXPECT_NE(volumeError("# vtk DataFile Version 2.0\nv\nASCII\nDATASET STRUCTURED_POINTS\n"
                        "DIMENSIONS 2 0 2\n")
                .find("size 0 on axis 1"),
            std::string::npos);
  std::string binary = structuredPoints(true, "float", std::string(12, '\0'));
  EXPECT_NE(volumeError(binary).find("12 values need 48 bytes but only 12 remain"),
            std::string::npos);
  EXPECT_NE(volumeError(kTwoTets).find("DATASET UNSTRUCTURED_GRID is not a volume"),
            std::string::npos);
  EXPECT_NE(volumeError("# vtk DataFile Version 2.0\nv\nASCII\nDATASET STRUCTURED_POINTS\n"
                        "DIMENSIONS 1 1 1\nSPACING 1 inf 1\n")
                .find("a spacing is not finite"),
            std::string::npos);
}

}  // namespace
}  // namespace vf
