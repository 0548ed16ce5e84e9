#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <zlib.h>

#include "datasets/volume_io.h"
#include "engine/error.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

namespace fs = std::filesystem;

void writeFile(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

template <typename T>
std::string bytesOf(const std::vector<T>& values, bool bigEndian = false) {
  std::string out(values.size() * sizeof(T), '\0');
  for (std::size_t i = 0; i < values.size(); ++i) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &values[i], sizeof(T));
    for (std::size_t k = 0; k < sizeof(T); ++k) {
      out[i * sizeof(T) + k] = static_cast<char>(bigEndian ? b[sizeof(T) - 1 - k] : b[k]);
    }
  }
  return out;
}

std::string compress(const std::string& data, bool gzip) {
  z_stream stream{};
  EXPECT_EQ(deflateInit2(&stream, Z_BEST_COMPRESSION, Z_DEFLATED, gzip ? 16 + MAX_WBITS : MAX_WBITS,
                         8, Z_DEFAULT_STRATEGY),
            Z_OK);
  std::string out(deflateBound(&stream, data.size()) + 32, '\0');
  stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  stream.avail_in = static_cast<uInt>(data.size());
  stream.next_out = reinterpret_cast<Bytef*>(out.data());
  stream.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&stream, Z_FINISH), Z_STREAM_END);
  out.resize(stream.total_out);
  deflateEnd(&stream);
  return out;
}

// The message of the DataError `read` throws ("" and a failure when it throws nothing).
std::string dataError(const std::function<void()>& read) {
  try {
    read();
  } catch (const DataError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a DataError";
  return "";
}

#define EXPECT_MENTIONS(message, needle) \
  EXPECT_NE((message).find(needle), std::string::npos) << "message: " << (message)

std::vector<float> iota(std::size_t n, float first = 0.0f) {
  std::vector<float> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = first + static_cast<float>(i);
  return v;
}

// ---- NRRD ------------------------------------------------------------------------------------

TEST(NrrdReader, AttachedRawLittleEndianShortWithSpacingsAndOrigin) {
  const auto dir = test::scratchDir("nrrd");
  std::vector<int16_t> values;
  for (int i = 0; i < 24; ++i) values.push_back(static_cast<int16_t>(i * 100 - 1000));
  writeFile(dir / "a.nrrd",
            "NRRD0004\n# a comment\ntype: short\ndimension: 3\nsizes: 2 3 4\n"
            "spacings: 0.5 1 2\nspace origin: (1,2,3)\nendian: little\nencoding: raw\n"
            "content: density\n\n" +
                bytesOf(values));
  const Volume v = readNrrdVolume(dir / "a.nrrd");
  EXPECT_EQ(v.dims, glm::ivec3(2, 3, 4));
  EXPECT_EQ(v.spacing, glm::dvec3(0.5, 1, 2));
  EXPECT_EQ(v.origin, glm::dvec3(1, 2, 3));
  EXPECT_EQ(v.sourceType, ScalarType::I16);
  EXPECT_EQ(v.fieldName, "density");
  ASSERT_EQ(v.voxels.size(), 24u);
  // x fastest: voxel (1, 2, 3) is sample 1 + 2 * (2 + 3 * 3).
  EXPECT_EQ(v.at(1, 2, 3), static_cast<float>(values[23]));
  EXPECT_EQ(v.voxels[5], -500.0f);
}

TEST(NrrdReader, BigEndianFloatWithSpaceDirections) {
  const auto dir = test::scratchDir("nrrd");
  const auto values = iota(8, -2.5f);
  writeFile(dir / "b.nrrd",
            "NRRD0005\ntype: float\ndimension: 3\nspace: left-posterior-superior\n"
            "sizes: 2 2 2\nspace directions: (0,0,3) (0,4,0) (0.6,0.8,0)\n"
            "space origin: (-1,-2,-3)\nkinds: domain domain domain\nendian: big\n"
            "encoding: raw\nkey:=value\n\n" +
                bytesOf(values, true));
  const Volume v = readNrrdVolume(dir / "b.nrrd");
  // Spacings are the lengths of the direction vectors (the grid is kept axis-aligned).
  EXPECT_DOUBLE_EQ(v.spacing.x, 3.0);
  EXPECT_DOUBLE_EQ(v.spacing.y, 4.0);
  EXPECT_DOUBLE_EQ(v.spacing.z, 1.0);
  EXPECT_EQ(v.origin, glm::dvec3(-1, -2, -3));
  EXPECT_EQ(v.sourceType, ScalarType::F32);
  EXPECT_EQ(v.voxels, values);
}

TEST(NrrdReader, EveryTypeMapsToTheClosestScalarType) {
  const auto dir = test::scratchDir("nrrd");
  struct Case {
    const char* name;
    std::string bytes;
    ScalarType expected;
    std::vector<float> values;
  };
  const std::vector<Case> cases = {
      {"uchar", bytesOf(std::vector<uint8_t>{0, 255}), ScalarType::U8, {0, 255}},
      {"signed char", bytesOf(std::vector<int8_t>{-128, 127}), ScalarType::I16, {-128, 127}},
      {"char", bytesOf(std::vector<int8_t>{-1, 1}), ScalarType::I16, {-1, 1}},
      {"ushort", bytesOf(std::vector<uint16_t>{65535, 1}), ScalarType::U16, {65535, 1}},
      {"int", bytesOf(std::vector<int32_t>{-70000, 70000}), ScalarType::F32, {-70000, 70000}},
      {"uint32", bytesOf(std::vector<uint32_t>{4000000, 3}), ScalarType::F32, {4000000, 3}},
      {"double", bytesOf(std::vector<double>{0.25, -8}), ScalarType::F32, {0.25f, -8}},
  };
  for (const Case& c : cases) {
    writeFile(dir / "t.nrrd", std::string("NRRD0004\ntype: ") + c.name +
                                  "\ndimension: 1\nsizes: 2\nendian: little\nencoding: raw\n\n" +
                                  c.bytes);
    const Volume v = readNrrdVolume(dir / "t.nrrd");
    EXPECT_EQ(v.dims, glm::ivec3(2, 1, 1)) << c.name;
    EXPECT_EQ(v.sourceType, c.expected) << c.name;
    EXPECT_EQ(v.voxels, c.values) << c.name;
  }
}

TEST(NrrdReader, GzipAttachedAndDetached) {
  const auto dir = test::scratchDir("nrrd");
  const auto values = iota(60);
  const std::string payload = bytesOf(values);
  writeFile(
      dir / "g.nrrd",
      "NRRD0004\ntype: float\ndimension: 3\nsizes: 3 4 5\nendian: little\nencoding: gzip\n\n" +
          compress(payload, true));
  EXPECT_EQ(readNrrdVolume(dir / "g.nrrd").voxels, values);

  writeFile(dir / "g.raw.gz", compress(payload, true));
  writeFile(dir / "g.nhdr",
            "NRRD0004\ntype: float\ndimension: 3\nsizes: 3 4 5\nendian: little\nencoding: gz\n"
            "data file: g.raw.gz\n");
  EXPECT_EQ(readNrrdVolume(dir / "g.nhdr").voxels, values);
}

TEST(NrrdReader, DetachedSingleFileWithLineAndByteSkip) {
  const auto dir = test::scratchDir("nrrd");
  const std::vector<uint16_t> values = {1, 2, 3, 4, 5, 6};
  writeFile(dir / "d.raw", "junk line\nsecond\nXYZ" + bytesOf(values, true));
  writeFile(dir / "d.nhdr",
            "NRRD0004\ntype: ushort\ndimension: 2\nsizes: 3 2\nendian: big\nencoding: raw\n"
            "line skip: 2\nbyte skip: 3\ndatafile: d.raw\n");
  const Volume v = readNrrdVolume(dir / "d.nhdr");
  EXPECT_EQ(v.dims, glm::ivec3(3, 2, 1));  // one slice
  EXPECT_EQ(v.sourceType, ScalarType::U16);
  EXPECT_EQ(v.voxels, (std::vector<float>{1, 2, 3, 4, 5, 6}));
}

TEST(NrrdReader, ByteSkipMinusOneReadsTheEndOfTheFile) {
  const auto dir = test::scratchDir("nrrd");
  writeFile(dir / "e.raw", "some header of unknown length" + bytesOf(std::vector<uint8_t>{7, 8}));
  writeFile(dir / "e.nhdr",
            "NRRD0004\ntype: uchar\ndimension: 1\nsizes: 2\nencoding: raw\nbyte skip: -1\n"
            "data file: e.raw\n");
  EXPECT_EQ(readNrrdVolume(dir / "e.nhdr").voxels, (std::vector<float>{7, 8}));
}

TEST(NrrdReader, NumberedSeriesAndList) {
  const auto dir = test::scratchDir("nrrd");
  fs::create_directories(dir / "slices");
  // Slices numbered 2, 4, 6 (zero-padded) make a 2x2x3 volume.
  for (int k = 0; k < 3; ++k) {
    char name[32];
    std::snprintf(name, sizeof(name), "s%03d.raw", 2 + 2 * k);
    writeFile(dir / "slices" / name, bytesOf(iota(4, static_cast<float>(4 * k))));
  }
  writeFile(dir / "series.nhdr",
            "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 3\nendian: little\nencoding: raw\n"
            "data file: slices/s%03d.raw 2 6 2\n");
  EXPECT_EQ(readNrrdVolume(dir / "series.nhdr").voxels, iota(12));

  writeFile(dir / "list.nhdr",
            "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 3\nendian: little\nencoding: raw\n"
            "data file: LIST\nslices/s002.raw\nslices/s004.raw\nslices/s006.raw\n");
  EXPECT_EQ(readNrrdVolume(dir / "list.nhdr").voxels, iota(12));

  // subdim 3: one file holds all three axes.
  writeFile(dir / "w0.raw", bytesOf(iota(12)));
  writeFile(dir / "whole.nhdr",
            "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 3\nendian: little\nencoding: raw\n"
            "data file: w%d.raw 0 0 1 3\n");
  EXPECT_EQ(readNrrdVolume(dir / "whole.nhdr").voxels, iota(12));
}

TEST(NrrdReader, AsciiAndHexEncodings) {
  const auto dir = test::scratchDir("nrrd");
  writeFile(dir / "a.nrrd",
            "NRRD0004\ntype: float\ndimension: 2\nsizes: 2 2\nencoding: ascii\n\n"
            "1.5 -2\n+3 4e1\n");
  EXPECT_EQ(readNrrdVolume(dir / "a.nrrd").voxels, (std::vector<float>{1.5f, -2, 3, 40}));

  writeFile(dir / "h.nrrd",
            "NRRD0004\ntype: ushort\ndimension: 1\nsizes: 2\nendian: big\nencoding: hex\n\n"
            "01 02\nFFfe\n");
  EXPECT_EQ(readNrrdVolume(dir / "h.nrrd").voxels, (std::vector<float>{258, 65534}));
}

TEST(NrrdReader, OneVoxelIsAVolume) {
  const auto dir = test::scratchDir("nrrd");
  writeFile(dir / "one.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\n" +
                std::string(1, '\x2a'));
  const Volume v = readNrrdVolume(dir / "one.nrrd");
  EXPECT_EQ(v.dims, glm::ivec3(1));
  EXPECT_EQ(v.voxels, std::vector<float>{42});
}

struct BadNrrd {
  const char* name;
  std::string text;
  std::string needle;  // the line or byte offset the message must name
};

TEST(NrrdReader, BadHeadersNameFileAndLine) {
  const auto dir = test::scratchDir("nrrd");
  const std::string ok = "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n";
  const std::vector<BadNrrd> cases = {
      {"magic", "NRRX0004\n" + ok + "\n", ":1: not a NRRD file"},
      {"unknown field", "NRRD0004\ntype: uchar\nfrobnicate: 3\n\n",
       ":3: unknown field 'frobnicate'"},
      {"unsupported type", "NRRD0004\ntype: block\n\n", ":2: unsupported type 'block'"},
      {"no colon", "NRRD0004\ntype uchar\n\n", ":2: expected 'field: value'"},
      {"zero size", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 0 2\nencoding: raw\n\n",
       ":4: size 0 on axis 1"},
      {"negative size", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 -5 2\nencoding: raw\n\n",
       ":4: size -5 on axis 1"},
      {"overflow",
       "NRRD0004\ntype: float\ndimension: 3\nsizes: 2000000000 2000000000 2000000000\n"
       "endian: little\nencoding: raw\n\n",
       ":4: the product of the sizes overflows"},
      {"sizes count", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2\n\n", ":4: 'sizes' has 2"},
      {"sizes before dimension", "NRRD0004\nsizes: 2 2\n\n", ":2: 'sizes' before 'dimension'"},
      {"dimension 4", "NRRD0004\ndimension: 4\n\n", ":2: dimension 4 is not supported"},
      {"no endian",
       "NRRD0004\ntype: short\ndimension: 1\nsizes: 2\nencoding: raw\n\n" + std::string(4, '\0'),
       ":2: type 'short' needs an 'endian' field"},
      {"bad encoding", "NRRD0004\nencoding: bzip2\n\n", ":2: unsupported encoding 'bzip2'"},
      {"bad spacing", "NRRD0004\ndimension: 1\nspacings: abc\n\n", ":3: bad spacing 'abc'"},
      {"zero spacing",
       "NRRD0004\ntype: uchar\ndimension: 1\nsizes: 1\nspacings: 0\nencoding: raw\n\nx",
       ":5: spacing on axis 0 must be positive"},
      {"bad origin", "NRRD0004\nspace origin: 1,2,3\n\n", ":2: bad 'space origin'"},
      {"bad endian", "NRRD0004\nendian: middle\n\n", ":2: endian must be little or big"},
      {"no type", "NRRD0004\ndimension: 1\nsizes: 1\nencoding: raw\n\nx", ": no 'type' field"},
      {"no data", "NRRD0004\n" + ok, ":5: no 'data file' field and no blank line"},
  };
  for (const auto& c : cases) {
    const fs::path path = dir / "bad.nrrd";
    writeFile(path, c.text);
    const std::string message = dataError([&] { readNrrdVolume(path); });
    EXPECT_MENTIONS(message, path.string() + c.needle) << " case: " << c.name;
  }
}

TEST(NrrdReader, BadDataNamesFileAndByteOffset) {
  const auto dir = test::scratchDir("nrrd");
  const std::string header =
      "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 2 2 2\nendian: little\nencoding: raw\n\n";
  const fs::path path = dir / "bad.nrrd";

  // 16 bytes needed after the header, 5 present: the message names the end of the file.
  writeFile(path, header + "12345");
  std::string message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, path.string() + ": byte offset " + std::to_string(header.size() + 5));
  EXPECT_MENTIONS(message, "truncated");

  // A header claiming 10^12 voxels over a tiny file is refused before anything is allocated.
  writeFile(path,
            "NRRD0004\ntype: float\ndimension: 3\nsizes: 10000 10000 10000\n"
            "endian: little\nencoding: raw\n\nabcd");
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, "byte offset");
  EXPECT_MENTIONS(message, "truncated");

  const std::string gzHeader =
      "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: gzip\n\n";
  writeFile(path, gzHeader + "this is not gzip data at all");
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, path.string() + ": byte offset ");
  EXPECT_MENTIONS(message, "bad gzip data");

  const std::string packed = compress(std::string(64, 'a'), true);
  writeFile(path, gzHeader + packed.substr(0, packed.size() / 2));
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, path.string() + ": byte offset ");
  EXPECT_MENTIONS(message, "ends early");

  writeFile(path, gzHeader + compress(std::string(63, 'a'), true));
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, "decompresses to 63 bytes, the header describes 64");

  writeFile(path, gzHeader + compress(std::string(65, 'a'), true));
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, "more than the 64 bytes");

  // A gzip claim no deflate stream of this size could expand to.
  writeFile(path, "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1000 1000 1000\nencoding: gzip\n\n" +
                      packed);
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, "byte offset");
  EXPECT_MENTIONS(message, "more than");

  writeFile(path, "NRRD0004\ntype: float\ndimension: 1\nsizes: 3\nencoding: ascii\n\n1\n2 zz\n");
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, path.string() + ":8: bad value 'zz'");

  writeFile(path, "NRRD0004\ntype: float\ndimension: 1\nsizes: 3\nencoding: ascii\n\n1 2\n");
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, "data ends after 2 of 3 values");
}

TEST(NrrdReader, BadDataFilesNameTheHeaderLine) {
  const auto dir = test::scratchDir("nrrd");
  const fs::path path = dir / "bad.nhdr";
  const std::string head = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 3\nencoding: raw\n";

  writeFile(path, head + "data file: missing.raw\n");
  std::string message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, path.string() + ":6: data file '");
  EXPECT_MENTIONS(message, "missing.raw' not found");

  writeFile(path, head + "data file: s%d.raw 1 3 1\n");
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, path.string() + ":6: data file '");
  EXPECT_MENTIONS(message, "s1.raw' not found");

  writeFile(path, head + "data file: s%s.raw 1 3 1\n");
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, path.string() + ":6: unsupported file name pattern");

  writeFile(path, head + "data file: s%d.raw 1 4 1\n");
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, path.string() + ":6: 4 data files of 4 samples");

  writeFile(path, head + "data file: s%d.raw 3 1 1\n");
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, path.string() + ":6: step 1 does not lead");

  writeFile(path, head + "data file: LIST\n");
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, path.string() + ":6: LIST names no files");

  // Each slice file too short: the message names the slice file and its end.
  for (const char* name : {"s1.raw", "s2.raw", "s3.raw"}) writeFile(dir / name, "abc");
  writeFile(path, head + "data file: s%d.raw 1 3 1\n");
  message = dataError([&] { readNrrdVolume(path); });
  EXPECT_MENTIONS(message, (dir / "s1.raw").string() + ": byte offset 3: data truncated");

  message = dataError([&] { readNrrdVolume(dir / "nothing.nrrd"); });
  EXPECT_MENTIONS(message, (dir / "nothing.nrrd").string() + ": cannot open");
}

// ---- raw + JSON sidecar ------------------------------------------------------------------------

TEST(RawVolumeReader, EveryTypeWithSpacingOriginEndianAndField) {
  const auto dir = test::scratchDir("raw");
  writeFile(dir / "u8.raw", bytesOf(std::vector<uint8_t>{0, 9, 200, 255, 1, 2}));
  writeFile(dir / "u8.json",
            R"({"file": "u8.raw", "dims": [3, 2, 1], "type": "u8", "spacing": [0.5, 2, 3],
                "origin": [-1, 0, 4], "field": "ct"})");
  Volume v = readRawVolume(dir / "u8.json");
  EXPECT_EQ(v.dims, glm::ivec3(3, 2, 1));
  EXPECT_EQ(v.spacing, glm::dvec3(0.5, 2, 3));
  EXPECT_EQ(v.origin, glm::dvec3(-1, 0, 4));
  EXPECT_EQ(v.fieldName, "ct");
  EXPECT_EQ(v.sourceType, ScalarType::U8);
  EXPECT_EQ(v.voxels, (std::vector<float>{0, 9, 200, 255, 1, 2}));

  writeFile(dir / "u16.raw", bytesOf(std::vector<uint16_t>{1, 65535}, true));
  writeFile(dir / "u16.json",
            R"({"file": "u16.raw", "dims": [1, 1, 2], "type": "u16", "endian": "big"})");
  v = readRawVolume(dir / "u16.json");
  EXPECT_EQ(v.sourceType, ScalarType::U16);
  EXPECT_EQ(v.voxels, (std::vector<float>{1, 65535}));
  EXPECT_EQ(v.spacing, glm::dvec3(1.0));
  EXPECT_EQ(v.fieldName, "scalars");

  writeFile(dir / "i16.raw", bytesOf(std::vector<int16_t>{-32768, 32767}));
  writeFile(dir / "i16.json", R"({"file": "i16.raw", "dims": [2, 1, 1], "type": "i16"})");
  v = readRawVolume(dir / "i16.json");
  EXPECT_EQ(v.sourceType, ScalarType::I16);
  EXPECT_EQ(v.voxels, (std::vector<float>{-32768, 32767}));

  writeFile(dir / "f32.raw", bytesOf(std::vector<float>{0.125f, -3.0f}, true));
  writeFile(dir / "f32.json",
            R"({"file": "f32.raw", "dims": [2, 1, 1], "type": "f32", "endian": "big"})");
  v = readRawVolume(dir / "f32.json");
  EXPECT_EQ(v.sourceType, ScalarType::F32);
  EXPECT_EQ(v.voxels, (std::vector<float>{0.125f, -3.0f}));
}

TEST(RawVolumeReader, BadSidecarsNameFileAndKey) {
  const auto dir = test::scratchDir("raw");
  writeFile(dir / "d.raw", std::string(8, '\0'));
  const fs::path path = dir / "bad.json";
  struct Case {
    std::string json;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {R"({"file": "d.raw", "dims": [2,2,2], "type": "u8", "colour": 1})",
       ": key 'colour': unknown key"},
      {R"({"file": "d.raw", "dims": [2,2,2], "type": "f64"})",
       ": key 'type': unsupported type 'f64'"},
      {R"({"file": "d.raw", "dims": [2,0,2], "type": "u8"})",
       ": key 'dims': every size must be at least 1"},
      {R"({"file": "d.raw", "dims": [2,2], "type": "u8"})", ": key 'dims': expected an array of 3"},
      {R"({"file": "d.raw", "dims": [4000000000,4000000000,4000000000], "type": "u8"})",
       ": key 'dims'"},
      {R"({"file": "d.raw", "dims": [3037000500,3037000500,3037000500], "type": "u8"})",
       ": key 'dims'"},
      {R"({"file": "d.raw", "type": "u8"})", ": key 'dims': missing"},
      {R"({"file": "d.raw", "dims": [2,2,2], "type": "u8", "endian": "pdp"})", ": key 'endian'"},
      {R"({"file": "d.raw", "dims": [2,2,2], "type": "u8", "spacing": [1, -1, 1]})",
       ": key 'spacing': values must be positive"},
      {R"({"file": "nope.raw", "dims": [2,2,2], "type": "u8"})", ": key 'file': data file '"},
      {"{\"file\": \"d.raw\",\n \"dims\": [2,2,2],\n \"type\": }", ":3: column 10: invalid JSON"},
      {"[1, 2]", ":1: expected a JSON object"},
      // Beyond double's range: nlohmann's out_of_range, reported like a syntax error.
      {"{\"file\": \"d.raw\",\n \"dims\": [2,2,1e400], \"type\": \"u8\"}",
       ":2: column 15: invalid JSON: number overflow"},
  };
  for (const auto& c : cases) {
    writeFile(path, c.json);
    const std::string message = dataError([&] { readRawVolume(path); });
    EXPECT_MENTIONS(message, path.string() + c.needle);
  }
}

TEST(RawVolumeReader, FileSizeMustMatchExactly) {
  const auto dir = test::scratchDir("raw");
  writeFile(dir / "s.json", R"({"file": "s.raw", "dims": [2, 2, 2], "type": "u16"})");
  writeFile(dir / "s.raw", std::string(15, '\0'));
  std::string message = dataError([&] { readRawVolume(dir / "s.json"); });
  EXPECT_MENTIONS(message, (dir / "s.raw").string() + ": byte offset 15: data truncated");
  writeFile(dir / "s.raw", std::string(17, '\0'));
  message = dataError([&] { readRawVolume(dir / "s.json"); });
  EXPECT_MENTIONS(message, (dir / "s.raw").string() + ": byte offset 16: 1 bytes past the end");
  // Huge dims over a small file: refused from the file size alone.
  writeFile(dir / "s.json",
            R"({"file": "s.raw", "dims": [100000, 100000, 100000], "type": "f32"})");
  message = dataError([&] { readRawVolume(dir / "s.json"); });
  EXPECT_MENTIONS(message, (dir / "s.raw").string() + ": byte offset 17: data truncated");
}

// ---- MetaImage ---------------------------------------------------------------------------------

TEST(MetaImageReader, ExternalRawBigEndianShort) {
  const auto dir = test::scratchDir("mhd");
  std::vector<int16_t> values;
  for (int i = 0; i < 12; ++i) values.push_back(static_cast<int16_t>(300 * i - 2000));
  writeFile(dir / "v.raw", bytesOf(values, true));
  writeFile(dir / "v.mhd",
            "ObjectType = Image\nNDims = 3\nDimSize = 3 2 2\nElementSpacing = 0.5 0.25 2\n"
            "Offset = 1 -2 3\nTransformMatrix = 1 0 0 0 1 0 0 0 1\nElementType = MET_SHORT\n"
            "ElementByteOrderMSB = True\nElementDataFile = v.raw\n");
  const Volume v = readMetaImageVolume(dir / "v.mhd");
  EXPECT_EQ(v.dims, glm::ivec3(3, 2, 2));
  EXPECT_EQ(v.spacing, glm::dvec3(0.5, 0.25, 2));
  EXPECT_EQ(v.origin, glm::dvec3(1, -2, 3));
  EXPECT_EQ(v.sourceType, ScalarType::I16);
  ASSERT_EQ(v.voxels.size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) EXPECT_EQ(v.voxels[i], values[i]);
}

TEST(MetaImageReader, LocalDataAndCompressedDataAndTypes) {
  const auto dir = test::scratchDir("mhd");
  const auto values = iota(6, 0.5f);
  writeFile(dir / "l.mha",
            "NDims = 2\nDimSize = 3 2\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n" +
                bytesOf(values));
  Volume v = readMetaImageVolume(dir / "l.mha");
  EXPECT_EQ(v.dims, glm::ivec3(3, 2, 1));
  EXPECT_EQ(v.voxels, values);

  const std::vector<uint16_t> shorts = {1, 2, 3, 65535};
  writeFile(dir / "c.zraw", compress(bytesOf(shorts), false));
  writeFile(dir / "c.mhd",
            "NDims = 3\nDimSize = 2 2 1\nElementType = MET_USHORT\nCompressedData = True\n"
            "ElementDataFile = c.zraw\n");
  v = readMetaImageVolume(dir / "c.mhd");
  EXPECT_EQ(v.sourceType, ScalarType::U16);
  EXPECT_EQ(v.voxels, (std::vector<float>{1, 2, 3, 65535}));

  writeFile(dir / "u.raw", std::string("\x01\xff", 2));
  writeFile(dir / "u.mhd",
            "NDims = 1\nDimSize = 2\nElementType = MET_UCHAR\nElementDataFile = u.raw\n");
  v = readMetaImageVolume(dir / "u.mhd");
  EXPECT_EQ(v.sourceType, ScalarType::U8);
  EXPECT_EQ(v.voxels, (std::vector<float>{1, 255}));

  writeFile(dir / "d.raw", bytesOf(std::vector<double>{-1.5, 2.25}));
  writeFile(dir / "d.mhd",
            "NDims = 1\nDimSize = 2\nElementType = MET_DOUBLE\nElementDataFile = d.raw\n");
  v = readMetaImageVolume(dir / "d.mhd");
  EXPECT_EQ(v.sourceType, ScalarType::F32);
  EXPECT_EQ(v.voxels, (std::vector<float>{-1.5f, 2.25f}));
}

TEST(MetaImageReader, BadInputNamesFileAndLineOrOffset) {
  const auto dir = test::scratchDir("mhd");
  writeFile(dir / "d.raw", std::string(7, '\0'));
  const fs::path path = dir / "bad.mhd";
  struct Case {
    std::string text;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {"NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR_ARRAY\nElementDataFile = d.raw\n",
       ":3: unsupported ElementType 'MET_UCHAR_ARRAY'"},
      {"NDims = 3\nDimSize = 2 0 2\nElementType = MET_UCHAR\nElementDataFile = d.raw\n",
       ":2: size 0 on axis 1"},
      {"NDims = 3\nDimSize = 2 2\nElementType = MET_UCHAR\nElementDataFile = d.raw\n",
       ":2: DimSize has 2 values"},
      {"NDims = 4\n", ":1: NDims '4' is not supported"},
      {"NDims = 3\nDimSize = 2 x 2\n", ":2: bad number 'x'"},
      {"NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n", ":3: no ElementDataFile"},
      {"NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = gone.raw\n",
       ":4: data file '"},
      {"NDims = 3\nDimSize\n", ":2: expected 'Key = Value'"},
      {"NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementNumberOfChannels = 3\n",
       ":4: ElementNumberOfChannels 3"},
      {"NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = d.raw\n",
       "d.raw: byte offset 7: data truncated"},  // 8 bytes needed, 7 present
  };
  for (const auto& c : cases) {
    writeFile(path, c.text);
    const std::string message = dataError([&] { readMetaImageVolume(path); });
    if (c.needle.rfind("d.raw", 0) == 0) {
      EXPECT_MENTIONS(message, (dir / c.needle).string());
    } else {
      EXPECT_MENTIONS(message, path.string() + c.needle);
    }
  }
  writeFile(dir / "z.zraw", "not zlib");
  writeFile(path,
            "NDims = 1\nDimSize = 4\nElementType = MET_UCHAR\nCompressedData = True\n"
            "ElementDataFile = z.zraw\n");
  const std::string message = dataError([&] { readMetaImageVolume(path); });
  EXPECT_MENTIONS(message, (dir / "z.zraw").string() + ": byte offset ");
  EXPECT_MENTIONS(message, "bad zlib data");
}

// ---- VolVis SLC --------------------------------------------------------------------------------

std::string slcHeader(const std::string& sizes, int compression) {
  // A 2x1 icon: 3 * 2 bytes of colour planes right after the 'X'.
  return "11111\n" + sizes + "\n1.0 2.0 0.5\n1 6 0 " + std::to_string(compression) + "\n2 1 X" +
         std::string(6, '\x11');
}

TEST(SlcReader, RunLengthAndUncompressedSlices) {
  const auto dir = test::scratchDir("slc");
  // Slice 0 (3x2): run of three 5s, literal 1 2 3. Slice 1: literal 9, run of five 0s.
  const std::string slice0 = std::string("\x03\x05\x83\x01\x02\x03\x00", 7);
  const std::string slice1 = std::string("\x81\x09\x05\x00\x00", 5);
  writeFile(dir / "r.slc", slcHeader("3 2 2 8", 1) + "7 X" + slice0 + "\n5 X" + slice1);
  Volume v = readSlcVolume(dir / "r.slc");
  EXPECT_EQ(v.dims, glm::ivec3(3, 2, 2));
  EXPECT_EQ(v.spacing, glm::dvec3(1.0, 2.0, 0.5));
  EXPECT_EQ(v.sourceType, ScalarType::U8);
  EXPECT_EQ(v.voxels, (std::vector<float>{5, 5, 5, 1, 2, 3, 9, 0, 0, 0, 0, 0}));

  writeFile(dir / "u.slc", slcHeader("2 1 2 8", 0) + std::string("\x01\x02\x03\xff", 4));
  v = readSlcVolume(dir / "u.slc");
  EXPECT_EQ(v.voxels, (std::vector<float>{1, 2, 3, 255}));

  writeFile(dir / "one.slc", slcHeader("1 1 1 8", 1) + "2 X" + std::string("\x01\x07", 2));
  v = readSlcVolume(dir / "one.slc");
  EXPECT_EQ(v.voxels, std::vector<float>{7});
}

TEST(SlcReader, BadInputNamesFileAndLineOrOffset) {
  const auto dir = test::scratchDir("slc");
  const fs::path path = dir / "bad.slc";
  const std::string head = slcHeader("3 2 1 8", 1);  // icon data ends at head.size()
  const std::string iconCut = "11111\n3 2 1 8\n1 1 1\n1 6 0 1\n100 100 X\x01";
  struct Case {
    std::string bytes;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {"11112\n3 2 1 8\n", ":1: not a VolVis SLC file"},
      {"11111\n3 2 1 16\n", ":2: 16 bits per voxel is not supported"},
      {"11111\n3 0 1 8\n", ":2: size 0 on axis 1"},
      {"11111\n3 2 1 8\n1.0 zero 1.0\n", ":3: bad voxel size 'zero'"},
      {"11111\n3 2 1 8\n1 1 1\n1 6 0 2\n", ":4: compression 2 is not supported"},
      {"11111\n3 2 1 8\n1 1 1\n1 6 0 1\n2 1 Y", ":5: expected 'X' after the icon size"},
      {iconCut, ": byte offset " + std::to_string(iconCut.size()) + ": file ends inside"},
      {slcHeader("100000 100000 1000 8", 1) + "2 X\x01\x01",
       ": byte offset " + std::to_string(slcHeader("100000 100000 1000 8", 1).size() + 5) +
           ": data truncated"},
      {head + "50 X\x03\x05",
       ": byte offset " + std::to_string(head.size() + 4) + ": slice 0 claims 50 bytes"},
      {head + "3 X\x83\x01\x02",
       ": byte offset " + std::to_string(head.size() + 6) + ": slice 0: literal run passes"},
      {head + "4 X\x03\x05\x04\x01", ": byte offset " + std::to_string(head.size() + 5) +
                                         ": slice 0 decodes to more than its 6 voxels"},
      {head + std::string("3 X\x02\x05\x00", 6), ": byte offset " +
                                                     std::to_string(head.size() + 6) +
                                                     ": slice 0 decodes to 2 voxels, expected 6"},
      {head + "q X", ": byte offset " + std::to_string(head.size() + 1) + ": bad slice byte count"},
  };
  for (const auto& c : cases) {
    writeFile(path, c.bytes);
    const std::string message = dataError([&] { readSlcVolume(path); });
    EXPECT_MENTIONS(message, path.string() + c.needle);
  }
}

// ---- dispatch ----------------------------------------------------------------------------------

TEST(VolumeDispatch, ChoosesTheReaderByExtension) {
  const auto dir = test::scratchDir("dispatch");
  writeFile(dir / "A.NRRD", "NRRD0004\ntype: uchar\ndimension: 1\nsizes: 1\nencoding: raw\n\n\x05");
  EXPECT_EQ(readVolume(dir / "A.NRRD").voxels, std::vector<float>{5});
  writeFile(dir / "r.raw", "\x06");
  writeFile(dir / "r.json", R"({"file": "r.raw", "dims": [1, 1, 1], "type": "u8"})");
  EXPECT_EQ(readVolume(dir / "r.json").voxels, std::vector<float>{6});
  writeFile(dir / "m.mhd",
            "NDims = 1\nDimSize = 1\nElementType = MET_UCHAR\nElementDataFile = r.raw\n");
  EXPECT_EQ(readVolume(dir / "m.mhd").voxels, std::vector<float>{6});
  writeFile(dir / "s.slc", slcHeader("1 1 1 8", 1) + "2 X" + std::string("\x01\x07", 2));
  EXPECT_EQ(readVolume(dir / "s.slc").voxels, std::vector<float>{7});
  const std::string message = dataError([&] { readVolume(dir / "x.png"); });
  EXPECT_MENTIONS(message, (dir / "x.png").string() + ": unknown volume format");
}

TEST(VolumeDispatch, IsVolumeFileReadsOnlyTheVtkHeader) {
  const auto dir = test::scratchDir("dispatch");
  writeFile(dir / "sp.vtk",
            "# vtk DataFile Version 1.0\ntitle\n\nBINARY\nDATASET STRUCTURED_POINTS\n"
            "DIMENSIONS 1 1 1\n");
  writeFile(dir / "lower.vtk", "# vtk DataFile Version 3.0\nt\nASCII\ndataset structured_points\n");
  writeFile(dir / "ug.vtk",
            "# vtk DataFile Version 3.0\nDATASET STRUCTURED_POINTS in the title\nASCII\n"
            "DATASET UNSTRUCTURED_GRID\nPOINTS 0 float\n");
  writeFile(dir / "short.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS");
  EXPECT_TRUE(isVolumeFile(dir / "sp.vtk"));
  EXPECT_TRUE(isVolumeFile(dir / "lower.vtk"));
  EXPECT_FALSE(isVolumeFile(dir / "ug.vtk"));
  EXPECT_TRUE(isVolumeFile(dir / "short.vtk"));
  EXPECT_FALSE(isVolumeFile(dir / "missing.vtk"));
  for (const char* name : {"a.nrrd", "a.nhdr", "a.json", "a.mhd", "a.mha", "a.slc", "a.VTI"}) {
    EXPECT_TRUE(isVolumeFile(dir / name)) << name;
  }
  for (const char* name : {"a.off", "a.vtu", "bluntfinxyz.bin", "a.raw"}) {
    EXPECT_FALSE(isVolumeFile(dir / name)) << name;
  }
}

// ---- sub-boxes ---------------------------------------------------------------------------------

// The voxels [lo, lo + dims) of a volume in memory.
std::vector<float> boxOf(const Volume& v, glm::ivec3 lo, glm::ivec3 dims) {
  std::vector<float> out;
  for (int k = 0; k < dims.z; ++k) {
    for (int j = 0; j < dims.y; ++j) {
      for (int i = 0; i < dims.x; ++i) out.push_back(v.at(lo.x + i, lo.y + j, lo.z + k));
    }
  }
  return out;
}

TEST(VolumeBoxReader, ReadsSubBoxesOfRawRunsAndDeclinesTheOtherEncodings) {
  const auto dir = test::scratchDir("volume_box");
  const int nx = 7, ny = 5, nz = 6;
  std::vector<uint16_t> values(static_cast<std::size_t>(nx) * ny * nz);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<uint16_t>(3 * i + 1);
  const std::string big = bytesOf(values, true);
  const std::string nrrd =
      "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 7 5 6\nspacings: 1 2 3\nendian: big\n";
  writeFile(dir / "a.nrrd", nrrd + "encoding: raw\n\n" + big);
  writeFile(dir / "skip.raw", "12345" + big);
  writeFile(dir / "d.nhdr", nrrd + "encoding: raw\nbyte skip: 5\ndata file: skip.raw\n");
  writeFile(dir / "end.nhdr", nrrd + "encoding: raw\nbyte skip: -1\ndata file: skip.raw\n");
  writeFile(dir / "v.raw", big);
  writeFile(dir / "v.json",
            R"({"file": "v.raw", "dims": [7, 5, 6], "type": "u16", "endian": "big"})");
  const auto count = static_cast<uint32_t>(values.size() * 2);
  std::string header(4, '\0');
  std::memcpy(header.data(), &count, 4);
  writeFile(dir / "v.vti", R"(<VTKFile type="ImageData" byte_order="LittleEndian">
<ImageData WholeExtent="2 8 0 4 1 6" Origin="0 0 0" Spacing="1 1 1">
<Piece Extent="2 8 0 4 1 6"><PointData>
<DataArray type="UInt16" Name="d" format="appended" offset="0"/></PointData></Piece>
</ImageData><AppendedData encoding="raw">_)" +
                               header + bytesOf(values) + "</AppendedData></VTKFile>");
  const glm::ivec3 boxes[][2] = {{{0, 0, 0}, {7, 5, 6}},
                                 {{1, 2, 3}, {4, 2, 2}},
                                 {{0, 1, 2}, {7, 3, 4}},
                                 {{0, 0, 5}, {7, 5, 1}},
                                 {{6, 4, 5}, {1, 1, 1}}};
  for (const char* name : {"a.nrrd", "d.nhdr", "end.nhdr", "v.json", "v.vti"}) {
    const Volume whole = readVolume(dir / name);
    const auto reader = VolumeBoxReader::open(dir / name);
    ASSERT_TRUE(reader.has_value()) << name;
    EXPECT_EQ(reader->geometry().dims, whole.dims) << name;
    EXPECT_EQ(reader->geometry().spacing, whole.spacing) << name;
    EXPECT_EQ(reader->geometry().origin, whole.origin) << name;
    EXPECT_EQ(reader->geometry().fieldName, whole.fieldName) << name;
    EXPECT_EQ(reader->geometry().sourceType, whole.sourceType) << name;
    EXPECT_TRUE(reader->geometry().voxels.empty());
    EXPECT_EQ(reader->sampleBytes(), 2u);
    for (const auto& box : boxes) {
      EXPECT_EQ(reader->readBox(box[0], box[1]), boxOf(whole, box[0], box[1])) << name;
    }
  }
  // Gzip, ASCII, a list of files and other formats are read whole.
  writeFile(dir / "g.nrrd", nrrd + "encoding: gzip\n\n" + compress(big, true));
  writeFile(dir / "t.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 1\nsizes: 2\nencoding: ascii\n\n1 2\n");
  writeFile(dir / "m.mhd",
            "NDims = 3\nDimSize = 7 5 6\nElementType = MET_USHORT\nElementDataFile = v.raw\n");
  for (const char* name : {"g.nrrd", "t.nrrd", "m.mhd"}) {
    EXPECT_FALSE(VolumeBoxReader::open(dir / name).has_value()) << name;
  }
  // A bad header is the reader's error.
  writeFile(dir / "bad.nrrd", "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 7 5\n\n");
  EXPECT_MENTIONS(dataError([&] { VolumeBoxReader::open(dir / "bad.nrrd"); }), "bad.nrrd:4");
  writeFile(dir / "short.nrrd", nrrd + "encoding: raw\n\n" + big.substr(10));
  EXPECT_MENTIONS(dataError([&] { VolumeBoxReader::open(dir / "short.nrrd"); }), "data truncated");
}

}  // namespace
}  // namespace vf
