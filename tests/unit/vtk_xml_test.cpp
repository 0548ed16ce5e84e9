#include <zlib.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "datasets/mesh_io.h"
#include "datasets/volume_io.h"
#include "engine/error.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

std::filesystem::path writeFile(const std::string& name, const std::string& bytes) {
  const auto path = test::scratchDir(name) / name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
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
  const auto path = writeFile("bad.vtu", text);
  return errorOf([&] { readVtuMesh(path); });
}

std::string base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    unsigned v = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      v = (v << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    }
    for (std::size_t k = 0; k < 4; ++k) {
      out += k <= n ? kAlphabet[(v >> (18 - 6 * k)) & 63] : '=';
    }
  }
  return out;
}

template <typename T>
std::string bytesOf(const std::vector<T>& values) {
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

std::string headerWord(std::uint64_t value, bool header64) {
  if (header64) return bytesOf(std::vector<std::uint64_t>{value});
  return bytesOf(std::vector<std::uint32_t>{static_cast<std::uint32_t>(value)});
}

enum class Encoding { Ascii, Base64, AppendedRaw, AppendedBase64 };

struct Layout {
  Encoding encoding = Encoding::Ascii;
  bool header64 = false;
  bool zlib = false;
};

std::string layoutName(const Layout& layout) {
  const char* names[] = {"ascii", "base64", "appended-raw", "appended-base64"};
  return std::string(names[static_cast<int>(layout.encoding)]) +
         (layout.header64 ? "-UInt64" : "-UInt32") + (layout.zlib ? "-zlib" : "");
}

// Writes VTK XML files the way VTK does: an uncompressed array is its byte count and bytes in one
// base64 stream; a compressed one is a header (blocks, block size, last block size, compressed
// sizes) encoded apart from its zlib blocks. Blocks are tiny so that arrays span several.
class XmlWriter {
 public:
  explicit XmlWriter(Layout layout) : layout_(layout) {}

  // A DataArray element for little-endian `bytes` of `type`, or ascii `text`.
  std::string array(const std::string& type, const std::string& name, int components,
                    const std::string& bytes, const std::string& text) {
    std::string element = "<DataArray type=\"" + type + "\" Name=\"" + name +
                          "\" NumberOfComponents=\"" + std::to_string(components) + "\" format=\"";
    if (layout_.encoding == Encoding::Ascii)
      return element + "ascii\">\n" + text + "\n</DataArray>\n";
    const std::string payload = encode(bytes);
    if (layout_.encoding == Encoding::Base64)
      return element + "binary\">\n  " + payload + "\n</DataArray>\n";
    element += "appended\" offset=\"" + std::to_string(appended_.size()) + "\"/>\n";
    appended_ += payload;
    return element;
  }

  std::string fileStart(const std::string& type) const {
    std::string out = "<?xml version=\"1.0\"?>\n<VTKFile type=\"" + type +
                      "\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"" +
                      (layout_.header64 ? "UInt64" : "UInt32") + "\"";
    if (layout_.zlib) out += " compressor=\"vtkZLibDataCompressor\"";
    return out + ">\n";
  }

  std::string fileEnd() const {
    std::string out;
    if (layout_.encoding == Encoding::AppendedRaw || layout_.encoding == Encoding::AppendedBase64) {
      out += std::string("<AppendedData encoding=\"") +
             (layout_.encoding == Encoding::AppendedRaw ? "raw" : "base64") + "\">\n  _" +
             appended_ + "\n</AppendedData>\n";
    }
    return out + "</VTKFile>\n";
  }

 private:
  std::string encode(const std::string& bytes) const {
    const bool text = layout_.encoding != Encoding::AppendedRaw;
    if (!layout_.zlib) {
      const std::string raw = headerWord(bytes.size(), layout_.header64) + bytes;
      return text ? base64(raw) : raw;
    }
    constexpr std::size_t kBlock = 16;
    std::vector<std::string> blocks;
    for (std::size_t i = 0; i < bytes.size(); i += kBlock) {
      const std::string block = bytes.substr(i, kBlock);
      uLongf size = compressBound(block.size());
      std::string out(size, '\0');
      compress2(reinterpret_cast<Bytef*>(out.data()), &size,
                reinterpret_cast<const Bytef*>(block.data()), block.size(), 9);
      out.resize(size);
      blocks.push_back(out);
    }
    std::string header = headerWord(blocks.size(), layout_.header64) +
                         headerWord(kBlock, layout_.header64) +
                         headerWord(bytes.size() % kBlock, layout_.header64);
    std::string data;
    for (const auto& b : blocks) {
      header += headerWord(b.size(), layout_.header64);
      data += b;
    }
    return text ? base64(header) + base64(data) : header + data;
  }

  Layout layout_;
  std::string appended_;
};

// Two tets sharing a face, Float64 points, Int64 connectivity, two scalar fields and a vector
// field that the reader skips.
std::string twoTetVtu(Layout layout) {
  XmlWriter w(layout);
  const std::vector<double> points = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  const std::vector<int64_t> connectivity = {0, 1, 2, 3, 1, 2, 3, 4};
  const std::vector<int64_t> offsets = {4, 8};
  const std::vector<uint8_t> types = {10, 10};
  const std::vector<float> temperature = {0.5f, 1.5f, 2.5f, 3.5f, 4.5f};
  const std::vector<int32_t> ids = {7, 6, 5, 4, -3};
  const std::vector<float> velocity(15, 0.25f);
  std::string out = w.fileStart("UnstructuredGrid");
  out += "<UnstructuredGrid>\n<Piece NumberOfPoints=\"5\" NumberOfCells=\"2\">\n<PointData>\n";
  out += w.array("Float32", "temperature", 1, bytesOf(temperature), "0.5 1.5 2.5 3.5 4.5");
  out += w.array("Float32", "velocity", 3, bytesOf(velocity),
                 "0.25 0.25 0.25 0.25 0.25 0.25 0.25 0.25 0.25 0.25 0.25 0.25 0.25 0.25 0.25");
  out += w.array("Int32", "id", 1, bytesOf(ids), "7 6 5 4 -3");
  out += "</PointData>\n<CellData/>\n<Points>\n";
  out += w.array("Float64", "Points", 3, bytesOf(points), "0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 1 1");
  out += "</Points>\n<Cells>\n";
  out += w.array("Int64", "connectivity", 1, bytesOf(connectivity), "0 1 2 3 1 2 3 4");
  out += w.array("Int64", "offsets", 1, bytesOf(offsets), "4 8");
  out += w.array("UInt8", "types", 1, bytesOf(types), "10 10");
  out += "</Cells>\n</Piece>\n</UnstructuredGrid>\n";
  return out + w.fileEnd();
}

std::vector<Layout> allLayouts() {
  std::vector<Layout> layouts = {{Encoding::Ascii, false, false}};
  for (const Encoding e : {Encoding::Base64, Encoding::AppendedRaw, Encoding::AppendedBase64}) {
    for (const bool header64 : {false, true}) {
      for (const bool zlib : {false, true}) layouts.push_back({e, header64, zlib});
    }
  }
  return layouts;
}

TEST(VtkXml, ReadsEveryEncoding) {
  for (const Layout& layout : allLayouts()) {
    SCOPED_TRACE(layoutName(layout));
    const TetMesh mesh = readVtuMesh(writeFile("two.vtu", twoTetVtu(layout)));
    ASSERT_EQ(mesh.vertexCount(), 5u);
    ASSERT_EQ(mesh.tetCount(), 2u);
    EXPECT_EQ(mesh.tets[0], (Tet{0, 1, 2, 3}));
    EXPECT_EQ(mesh.tets[1], (Tet{1, 2, 3, 4}));
    EXPECT_EQ(mesh.positions[4], glm::vec3(1, 1, 1));
    EXPECT_EQ(mesh.positions[1], glm::vec3(1, 0, 0));
    ASSERT_EQ(mesh.fields.size(), 2u);
    EXPECT_EQ(mesh.fields[0].name, "temperature");
    EXPECT_EQ(mesh.fields[0].values[3], 3.5f);
    EXPECT_EQ(mesh.fields[1].name, "id");
    EXPECT_EQ(mesh.fields[1].values[4], -3.0f);
  }
}

TEST(VtkXml, WriteThenReadIsBitExact) {
  TetMesh mesh;
  mesh.positions = {{0.1f, 0.2f, 0.3f}, {1e-30f, -0.0f, 7.0f}, {1, 2, 3}, {4, 5, 6.5f}};
  mesh.tets = {{0, 1, 2, 3}, {3, 2, 1, 0}};
  mesh.fields = {{"a<&\"b", {1.0f / 3.0f, 2, 3, std::numeric_limits<float>::denorm_min()}},
                 {"second", {9, 8, 7, 6}}};
  const auto path = test::scratchDir("rt") / "rt.vtu";
  writeVtuMesh(mesh, path);
  const TetMesh back = readVtuMesh(path);
  ASSERT_EQ(back.vertexCount(), 4u);
  EXPECT_EQ(std::memcmp(back.positions.data(), mesh.positions.data(), 4 * sizeof(glm::vec3)), 0);
  EXPECT_EQ(back.tets, mesh.tets);
  ASSERT_EQ(back.fields.size(), 2u);
  EXPECT_EQ(back.fields[0].name, mesh.fields[0].name);
  EXPECT_EQ(std::memcmp(back.fields[0].values.data(), mesh.fields[0].values.data(), 16), 0);
  EXPECT_EQ(back.fields[1].values, mesh.fields[1].values);
  std::ifstream in(path, std::ios::binary);
  std::stringstream content;
  content << in.rdbuf();
  EXPECT_NE(content.str().find("header_type=\"UInt64\""), std::string::npos);
  EXPECT_NE(content.str().find("<AppendedData encoding=\"raw\">"), std::string::npos);
}

TEST(VtkXml, FailedWriteKeepsExistingFile) {
  const auto path = writeFile("keep.vtu", "original");
  TetMesh mesh;
  mesh.positions = {{0, 0, 0}};
  mesh.fields = {{"short", {}}};
  EXPECT_THROW(writeVtuMesh(mesh, path), DataError);
  std::ifstream in(path);
  std::string content;
  std::getline(in, content);
  EXPECT_EQ(content, "original");
}

TEST(VtkXml, TetrahedralizesHexahedra) {
  // Two unit cubes sharing a face: 10 to 12 tets, total volume 2, conforming on the shared face.
  const std::string text =
      "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid>"
      "<Piece NumberOfPoints=\"12\" NumberOfCells=\"2\"><Points>"
      "<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">"
      "0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1 2 0 0 2 1 0 2 0 1 2 1 1</DataArray>"
      "</Points><Cells>"
      "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">"
      "0 1 2 3 4 5 6 7 1 8 9 2 5 10 11 6</DataArray>"
      "<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">8 16</DataArray>"
      "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">12 12</DataArray>"
      "</Cells></Piece></UnstructuredGrid></VTKFile>";
  const TetMesh mesh = readVtuMesh(writeFile("hex.vtu", text));
  double volume = 0.0;
  for (const Tet& t : mesh.tets) volume += std::abs(signedVolume(mesh, t));
  EXPECT_NEAR(volume, 2.0, 1e-12);  // exact multiples of 1/6 in double
  const MeshTopology topology = buildTopology(mesh);
  EXPECT_EQ(topology.nonManifoldFaceCount, 0u);
  // Two cubes have 10 outer quads, each split into two boundary triangles.
  EXPECT_EQ(topology.boundaryFaceCount, 20u);
}

std::string smallVtu(const std::string& pointsText, const std::string& connectivity,
                     const std::string& offsets, const std::string& types,
                     const std::string& pointCount = "4", const std::string& cellCount = "1") {
  return "<VTKFile type=\"UnstructuredGrid\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"" +
         pointCount + "\" NumberOfCells=\"" + cellCount +
         "\">\n<Points>\n<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">" +
         pointsText +
         "</DataArray>\n</Points>\n<Cells>\n"
         "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">" +
         connectivity +
         "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">" + offsets +
         "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">" + types +
         "</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
}

const char* kFourPoints = "0 0 0 1 0 0 0 1 0 0 0 1";

TEST(VtkXml, MalformedXml) {
  const std::string message =
      meshError("<VTKFile type=\"UnstructuredGrid\">\n<UnstructuredGrid>\n<Piece");
  EXPECT_NE(message.find("bad.vtu:3: XML error"), std::string::npos) << message;
  EXPECT_NE(meshError("plain text").find("bad.vtu:1: XML error"), std::string::npos);
  EXPECT_NE(meshError("<other/>").find("no <VTKFile> element"), std::string::npos);
  EXPECT_NE(meshError("<VTKFile type=\"ImageData\"/>").find("VTKFile type 'ImageData', expected"),
            std::string::npos);
  EXPECT_NE(meshError("<VTKFile type=\"UnstructuredGrid\" compressor=\"vtkLZ4DataCompressor\"/>")
                .find("compressor 'vtkLZ4DataCompressor' is not supported"),
            std::string::npos);
}

TEST(VtkXml, MissingFile) {
  EXPECT_NE(
      errorOf([] { readVtuMesh("/nonexistent/m.vtu"); }).find("/nonexistent/m.vtu: cannot open"),
      std::string::npos);
}

TEST(VtkXml, BadBase64NamesByteOffset) {
  std::string text = twoTetVtu({Encoding::Base64, false, false});
  const std::size_t at = text.find("format=\"binary\">") + 20;  // inside the first array's data
  text[at] = '!';
  const std::string message = meshError(text);
  EXPECT_NE(
      message.find("bad.vtu: byte offset " + std::to_string(at) + ": bad base64 character '!'"),
      std::string::npos)
      << message;
}

TEST(VtkXml, CorruptZlib) {
  std::string text = twoTetVtu({Encoding::AppendedRaw, false, true});
  // The first appended array (20 bytes in blocks of 16 and 4): 3 + 2 header words, then zlib.
  const std::size_t data = text.find('_', text.find("<AppendedData")) + 1 + 20;
  for (std::size_t i = 2; i < 8; ++i) text[data + i] = '\x55';
  const std::string message = meshError(text);
  EXPECT_NE(message.find("bad.vtu: byte offset"), std::string::npos) << message;
  EXPECT_NE(message.find("zlib"), std::string::npos) << message;
}

TEST(VtkXml, HeadersClaimingTooMuch) {
  // An uncompressed array claiming 10^12 bytes, and a compression header claiming 10^12 blocks.
  const std::string huge = base64(headerWord(1000000000000ULL, true));
  std::string text = twoTetVtu({Encoding::Base64, true, false});
  std::size_t at = text.find("format=\"binary\">") + 19;
  text.replace(at, 12, huge);
  EXPECT_NE(meshError(text).find("the header claims 1000000000000 bytes"), std::string::npos);
  text = twoTetVtu({Encoding::Base64, true, true});
  at = text.find("format=\"binary\">") + 19;
  text.replace(at, 12, huge);
  EXPECT_NE(meshError(text).find("claims 1000000000000 blocks"), std::string::npos);
}

TEST(VtkXml, CountsBeyondTheData) {
  EXPECT_NE(meshError(smallVtu(kFourPoints, "0 1 2 3", "4", "10", "1000000000000"))
                .find("NumberOfPoints '1000000000000' is not a count"),
            std::string::npos);
  EXPECT_NE(meshError(smallVtu(kFourPoints, "0 1 2 3", "4", "10", "-1")).find("is not a count"),
            std::string::npos);
  const std::string message = meshError(smallVtu(kFourPoints, "0 1 2 3", "4", "10", "1000000"));
  EXPECT_NE(message.find("holds 12 values, expected 3000000"), std::string::npos) << message;
  EXPECT_NE(meshError(smallVtu(kFourPoints, "0 1 2 3", "4", "10", "4", "2"))
                .find("DataArray 'types': holds 1 values, expected 2"),
            std::string::npos);
}

TEST(VtkXml, TruncatedAppendedData) {
  // Cut the closing tags and the end of the last array (the two cell types).
  const std::size_t tail = std::string("\n</AppendedData>\n</VTKFile>\n").size();
  const std::string text = twoTetVtu({Encoding::AppendedRaw, false, false});
  const std::string message = meshError(text.substr(0, text.size() - tail - 1));
  EXPECT_NE(message.find("bad.vtu: byte offset"), std::string::npos) << message;
  EXPECT_NE(message.find("DataArray 'types': the header claims 2 bytes but only 1 remain"),
            std::string::npos)
      << message;
  const std::string base64Text = twoTetVtu({Encoding::AppendedBase64, false, false});
  const std::string base64Message = meshError(base64Text.substr(0, base64Text.size() - tail - 2));
  EXPECT_NE(base64Message.find("DataArray 'types': base64 data ends after 0 of 2 bytes"),
            std::string::npos)
      << base64Message;
}

TEST(VtkXml, BadCells) {
  EXPECT_NE(meshError(smallVtu(kFourPoints, "0 1 2", "3", "5"))
                .find("cell 0: cell type VTK_TRIANGLE (5) is not supported"),
            std::string::npos);
  EXPECT_NE(meshError(smallVtu(kFourPoints, "0 1 2 4", "4", "10"))
                .find("cell 0: point index 4 is out of range [0, 4)"),
            std::string::npos);
  EXPECT_NE(meshError(smallVtu(kFourPoints, "0 1 2 3", "4", "12")).find("has 4 points, expected 8"),
            std::string::npos);
  EXPECT_NE(meshError(smallVtu(kFourPoints, "0 1 2 3", "4 2 4", "10 10 10", "4", "3"))
                .find("cell 1 ends at 2, outside [4, 4]"),
            std::string::npos);
  EXPECT_NE(meshError(smallVtu(kFourPoints, "0 1 2.5 3", "4", "10")).find("is not an integer"),
            std::string::npos);
}

TEST(VtkXml, NonFiniteCoordinates) {
  const std::string message =
      meshError(smallVtu("0 0 0 nan 0 0 0 1 0 0 0 1", "0 1 2 3", "4", "10"));
  EXPECT_NE(message.find("bad.vtu:5: point 1 has a non-finite coordinate"), std::string::npos)
      << message;
  EXPECT_NE(
      meshError(smallVtu("0 0 0 1 0 0 0 1 0 0 0 x", "0 1 2 3", "4", "10")).find("bad value 'x'"),
      std::string::npos);
}

std::string vti(Layout layout, const std::string& wholeExtent,
                const std::vector<std::pair<std::string, std::vector<float>>>& pieces,
                const std::string& extra = "") {
  XmlWriter w(layout);
  std::string out = w.fileStart("ImageData");
  out += "<ImageData WholeExtent=\"" + wholeExtent + "\" Origin=\"1 1 1\" Spacing=\"0.5 1 2\"" +
         extra + ">\n";
  for (const auto& [extent, values] : pieces) {
    std::string text;
    for (float v : values) text += std::to_string(v) + " ";
    out += "<Piece Extent=\"" + extent + "\">\n<PointData Scalars=\"rho\">\n";
    out += w.array("Float32", "other", 1, bytesOf(values), text);
    out += w.array("Float32", "rho", 1, bytesOf(values), text);
    out += "</PointData>\n</Piece>\n";
  }
  return out + "</ImageData>\n" + w.fileEnd();
}

TEST(VtkXml, VolumeFromTwoPieces) {
  for (const Layout layout :
       {Layout{Encoding::Ascii, false, false}, Layout{Encoding::Base64, false, true},
        Layout{Encoding::AppendedRaw, true, false}}) {
    SCOPED_TRACE(layoutName(layout));
    // A 3 x 2 x 2 volume at extent x 2..4, split in z; value = x + 10 y + 100 z (extent indices).
    std::vector<float> lower, upper;
    for (int j = 0; j < 2; ++j) {
      for (int i = 2; i <= 4; ++i) lower.push_back(static_cast<float>(i + 10 * j));
    }
    for (int j = 0; j < 2; ++j) {
      for (int i = 2; i <= 4; ++i) upper.push_back(static_cast<float>(i + 10 * j + 100));
    }
    const Volume v = readVtiVolume(writeFile(
        "v.vti", vti(layout, "2 4 0 1 0 1", {{"2 4 0 1 1 1", upper}, {"2 4 0 1 0 0", lower}})));
    EXPECT_EQ(v.dims, glm::ivec3(3, 2, 2));
    EXPECT_EQ(v.fieldName, "rho");
    EXPECT_EQ(v.spacing, glm::dvec3(0.5, 1, 2));
    EXPECT_EQ(v.origin, glm::dvec3(1 + 2 * 0.5, 1, 1));  // origin + extent start * spacing
    EXPECT_EQ(v.at(0, 0, 0), 2.0f);
    EXPECT_EQ(v.at(2, 1, 0), 14.0f);
    EXPECT_EQ(v.at(1, 1, 1), 113.0f);
  }
}

TEST(VtkXml, VolumeBadInput) {
  const std::vector<float> eight(8, 1.0f);
  const auto volumeError = [](const std::string& text) {
    const auto path = writeFile("bad.vti", text);
    return errorOf([&] { readVtiVolume(path); });
  };
  const Layout ascii{Encoding::Ascii, false, false};
  EXPECT_NE(volumeError(vti(ascii, "0 1 0 1 0 1", {{"0 1 0 1 0 0", {1, 2, 3, 4}}}))
                .find("Pieces hold 4 points, the WholeExtent 8"),
            std::string::npos);
  EXPECT_NE(volumeError(vti(ascii, "0 1 0 1 0 1", {{"0 1 0 1 0 1", eight}},
                            " Direction=\"0 1 0 1 0 0 0 0 1\""))
                .find("is not the identity"),
            std::string::npos);
  EXPECT_NE(volumeError(vti(ascii, "0 1 0 1 0 1", {{"0 1 0 1 0 2", eight}}))
                .find("outside the WholeExtent"),
            std::string::npos);
  EXPECT_NE(
      volumeError(vti(ascii, "0 1 0 1 1 0", {{"0 1 0 1 0 1", eight}})).find("is empty on axis 2"),
      std::string::npos);
  EXPECT_NE(volumeError(vti(ascii, "0 1 0 1 0 1", {{"0 1 0 1 0 1", {1, 2, 3}}}))
                .find("holds 3 values, expected 8"),
            std::string::npos);
  EXPECT_NE(volumeError(vti(ascii, "0 1000000000 0 1000000000 0 1000000000", {}))
                .find("the product of the sizes overflows"),
            std::string::npos);
  // A billion voxels claimed, eight present: refused before the volume is allocated.
  EXPECT_NE(volumeError(vti(ascii, "0 999 0 999 0 999", {{"0 1 0 1 0 1", eight}}))
                .find("Pieces hold 8 points, the WholeExtent 1000000000"),
            std::string::npos);
}

}  // namespace
}  // namespace vf
