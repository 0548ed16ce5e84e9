// MetaImage (ITK/VTK MetaIO): a "Key = Value" header (.mhd) whose last key, ElementDataFile,
// names a raw file or says LOCAL (data follows the header, as in .mha). Binary (optionally zlib
// compressed) or ASCII data, one channel, 1 to 3 axes. Keys volflow has no use for are ignored,
// as MetaIO itself does.
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "datasets/file_read.h"
#include "datasets/header_text.h"
#include "datasets/volume_decode.h"
#include "datasets/volume_io.h"
#include "engine/error.h"

namespace vf {
namespace {

using detail::SampleType;
using detail::splitBlanks;
using detail::trimBlanks;

template <typename T>
std::vector<T> numbers(std::string_view value, const std::string& file, long long line,
                       const std::string& key) {
  std::vector<T> out;
  for (std::string_view token : splitBlanks(value)) {
    if (!token.empty() && token.front() == '+') token.remove_prefix(1);
    T v{};
    const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
    if (ec != std::errc() || ptr != token.data() + token.size()) {
      throwAtLine(file, line, "bad number '" + std::string(token) + "' in " + key);
    }
    out.push_back(v);
  }
  return out;
}

bool boolValue(std::string_view value, const std::string& file, long long line,
               const std::string& key) {
  const std::string v = asciiLower(trimBlanks(value));
  if (v == "true" || v == "1") return true;
  if (v == "false" || v == "0") return false;
  throwAtLine(file, line, key + " must be True or False, got '" + std::string(value) + "'");
}

std::optional<SampleType> metaType(const std::string& name) {
  static constexpr std::pair<std::string_view, SampleType> kTypes[] = {
      {"MET_CHAR", SampleType::I8},       {"MET_UCHAR", SampleType::U8},
      {"MET_SHORT", SampleType::I16},     {"MET_USHORT", SampleType::U16},
      {"MET_INT", SampleType::I32},       {"MET_UINT", SampleType::U32},
      {"MET_LONG", SampleType::I32},      {"MET_ULONG", SampleType::U32},
      {"MET_LONG_LONG", SampleType::I64}, {"MET_ULONG_LONG", SampleType::U64},
      {"MET_FLOAT", SampleType::F32},     {"MET_DOUBLE", SampleType::F64},
  };
  for (const auto& [key, type] : kTypes) {
    if (name == key) return type;
  }
  return std::nullopt;
}

struct MetaHeader {
  int ndims = 0;
  long long ndimsLine = 0;
  std::vector<long long> dimSize;
  long long dimSizeLine = 0;
  std::vector<double> spacing;
  long long spacingLine = 0;
  std::vector<double> elementSize;
  long long elementSizeLine = 0;
  std::vector<double> origin;
  long long originLine = 0;
  std::optional<SampleType> type;
  std::string typeName;
  long long typeLine = 0;
  bool bigEndian = false;
  long long headerSize = 0;
  long long headerSizeLine = 0;
  bool compressed = false;
  bool binary = true;
  std::string dataFile;
  long long dataFileLine = 0;
  std::size_t headerBytes = 0;  // where LOCAL data starts
  long long headerLines = 0;
};

MetaHeader parseHeader(std::string_view text, const std::string& file) {
  MetaHeader h;
  std::size_t pos = 0;
  long long line = 0;
  while (pos < text.size()) {
    const std::size_t newline = text.find('\n', pos);
    const std::size_t end = newline == std::string_view::npos ? text.size() : newline;
    const std::string_view raw = trimBlanks(text.substr(pos, end - pos));
    pos = newline == std::string_view::npos ? text.size() : newline + 1;
    ++line;
    if (raw.empty()) continue;
    const std::size_t equals = raw.find('=');
    if (equals == std::string_view::npos) {
      throwAtLine(file, line, "expected 'Key = Value', got '" + std::string(raw) + "'");
    }
    const std::string key(trimBlanks(raw.substr(0, equals)));
    const std::string_view value = trimBlanks(raw.substr(equals + 1));
    if (key == "ObjectType") {
      if (asciiLower(value) != "image") {
        throwAtLine(file, line, "ObjectType '" + std::string(value) + "' is not an Image");
      }
    } else if (key == "NDims") {
      const auto n = numbers<long long>(value, file, line, key);
      if (n.size() != 1 || n[0] < 1 || n[0] > 3) {
        throwAtLine(file, line,
                    "NDims '" + std::string(value) + "' is not supported (1 to 3 axes only)");
      }
      h.ndims = static_cast<int>(n[0]);
      h.ndimsLine = line;
    } else if (key == "DimSize") {
      h.dimSize = numbers<long long>(value, file, line, key);
      h.dimSizeLine = line;
    } else if (key == "ElementSpacing") {
      h.spacing = numbers<double>(value, file, line, key);
      h.spacingLine = line;
    } else if (key == "ElementSize") {
      h.elementSize = numbers<double>(value, file, line, key);
      h.elementSizeLine = line;
    } else if (key == "Offset" || key == "Origin" || key == "Position") {
      h.origin = numbers<double>(value, file, line, key);
      h.originLine = line;
    } else if (key == "ElementType") {
      h.typeName = std::string(value);
      h.type = metaType(h.typeName);
      if (!h.type) throwAtLine(file, line, "unsupported ElementType '" + h.typeName + "'");
      h.typeLine = line;
    } else if (key == "ElementByteOrderMSB" || key == "BinaryDataByteOrderMSB") {
      h.bigEndian = boolValue(value, file, line, key);
    } else if (key == "ElementNumberOfChannels") {
      const auto n = numbers<long long>(value, file, line, key);
      if (n.size() != 1 || n[0] != 1) {
        throwAtLine(file, line,
                    "ElementNumberOfChannels " + std::string(value) +
                        " is not supported (scalar volumes only)");
      }
    } else if (key == "HeaderSize") {
      const auto n = numbers<long long>(value, file, line, key);
      if (n.size() != 1 || n[0] < -1) throwAtLine(file, line, "HeaderSize must be -1 or >= 0");
      h.headerSize = n[0];
      h.headerSizeLine = line;
    } else if (key == "CompressedData") {
      h.compressed = boolValue(value, file, line, key);
    } else if (key == "BinaryData") {
      h.binary = boolValue(value, file, line, key);
    } else if (key == "ElementDataFile") {
      h.dataFile = std::string(value);
      h.dataFileLine = line;
      break;  // by the format, the last key: LOCAL data starts on the next line
    }
  }
  h.headerBytes = pos;
  h.headerLines = line;
  return h;
}

}  // namespace

Volume readMetaImageVolume(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::vector<unsigned char> bytes = detail::readWholeFile(path);
  const MetaHeader h = parseHeader(detail::asText(bytes), file);

  if (h.dataFile.empty()) throwAtLine(file, h.headerLines, "no ElementDataFile (the last key)");
  if (h.ndims == 0) throwAtLine(file, 0, "no NDims");
  if (h.dimSize.empty()) throwAtLine(file, 0, "no DimSize");
  if (!h.type) throwAtLine(file, 0, "no ElementType");
  auto checkCount = [&](std::size_t n, long long line, const char* key) {
    if (n != static_cast<std::size_t>(h.ndims)) {
      throwAtLine(file, line,
                  std::string(key) + " has " + std::to_string(n) + " values, NDims is " +
                      std::to_string(h.ndims));
    }
  };
  checkCount(h.dimSize.size(), h.dimSizeLine, "DimSize");
  if (!h.spacing.empty()) checkCount(h.spacing.size(), h.spacingLine, "ElementSpacing");
  if (!h.origin.empty()) checkCount(h.origin.size(), h.originLine, "Offset");

  std::array<long long, 3> dims{1, 1, 1};
  for (int axis = 0; axis < h.ndims; ++axis) {
    dims[static_cast<std::size_t>(axis)] = h.dimSize[static_cast<std::size_t>(axis)];
  }
  const std::size_t elemBytes = detail::sampleBytes(*h.type);
  const std::size_t count = detail::checkedVoxelCount(dims, elemBytes, file, h.dimSizeLine);
  const std::size_t needBytes = count * elemBytes;

  Volume volume;
  volume.dims =
      glm::ivec3(static_cast<int>(dims[0]), static_cast<int>(dims[1]), static_cast<int>(dims[2]));
  const bool useSize =
      h.spacing.empty() && h.elementSize.size() == static_cast<std::size_t>(h.ndims);
  const std::vector<double>& spacing = useSize ? h.elementSize : h.spacing;
  const long long spacingLine = useSize ? h.elementSizeLine : h.spacingLine;
  for (std::size_t axis = 0; axis < spacing.size(); ++axis) {
    if (!(spacing[axis] > 0.0) || !std::isfinite(spacing[axis])) {
      throwAtLine(file, spacingLine,
                  "spacing on axis " + std::to_string(axis) + " must be positive and finite");
    }
    volume.spacing[static_cast<int>(axis)] = spacing[axis];
  }
  for (std::size_t axis = 0; axis < h.origin.size(); ++axis) {
    if (!std::isfinite(h.origin[axis])) throwAtLine(file, h.originLine, "non-finite Offset");
    volume.origin[static_cast<int>(axis)] = h.origin[axis];
  }
  volume.sourceType = detail::closestScalarType(*h.type);

  const auto words = splitBlanks(h.dataFile);
  if (words[0] == "LIST" || (words.size() >= 4 && h.dataFile.find('%') != std::string::npos)) {
    throwAtLine(file, h.dataFileLine,
                "ElementDataFile lists or numbered series are not supported (one file or LOCAL)");
  }
  const bool local = h.dataFile == "LOCAL";
  std::filesystem::path dataPath = path;
  std::vector<unsigned char> external;
  std::size_t start = local ? h.headerBytes : 0;
  if (!local) {
    dataPath = std::filesystem::path(h.dataFile);
    if (dataPath.is_relative()) dataPath = path.parent_path() / dataPath;
    std::error_code error;
    if (!std::filesystem::is_regular_file(dataPath, error)) {
      throwAtLine(file, h.dataFileLine, "data file '" + dataPath.string() + "' not found");
    }
    const std::uintmax_t size = detail::fileSizeOrThrow(dataPath);
    if (!h.compressed && h.binary &&
        size < needBytes + static_cast<std::uintmax_t>(std::max(0LL, h.headerSize))) {
      // Refuse before reading anything when the file cannot hold DimSize.
      throwAtOffset(dataPath.string(), static_cast<long long>(size),
                    "data truncated: DimSize of " + h.typeName + " needs " +
                        std::to_string(needBytes) + " bytes, the file has " + std::to_string(size));
    }
    external = detail::readWholeFile(dataPath);
  }
  const std::vector<unsigned char>& data = local ? bytes : external;
  const std::string dataName = dataPath.string();

  if (h.headerSize == -1) {
    if (h.compressed || !h.binary) {
      throwAtLine(file, h.headerSizeLine, "HeaderSize -1 needs uncompressed binary data");
    }
    if (data.size() - start < needBytes) {
      throwAtOffset(dataName, static_cast<long long>(data.size()),
                    "data truncated: DimSize of " + h.typeName + " needs " +
                        std::to_string(needBytes) + " bytes");
    }
    start = data.size() - needBytes;
  } else {
    const std::size_t skip = static_cast<std::size_t>(h.headerSize);
    if (data.size() - start < skip) {
      throwAtOffset(dataName, static_cast<long long>(data.size()), "HeaderSize passes the end");
    }
    start += skip;
  }
  const std::size_t available = data.size() - start;

  if (!h.binary) {
    if (available / 2 + 1 < count) {
      throwAtOffset(dataName, static_cast<long long>(data.size()),
                    "data truncated: " + std::to_string(available) + " bytes cannot hold " +
                        std::to_string(count) + " ascii values");
    }
    volume.voxels.resize(count);
    const long long firstLine =
        1 + std::count(data.begin(), data.begin() + static_cast<std::ptrdiff_t>(start), '\n');
    detail::parseAsciiSamples(
        std::string_view(reinterpret_cast<const char*>(data.data() + start), available), count,
        volume.voxels.data(), dataName, firstLine);
    return volume;
  }
  if (h.compressed) {
    const auto inflated = detail::inflateExactly(data.data() + start, available, needBytes,
                                                 detail::DeflateWrapper::Zlib, dataName,
                                                 static_cast<long long>(start));
    volume.voxels.resize(count);
    detail::decodeSamples(inflated.data(), count, *h.type, h.bigEndian, volume.voxels.data());
    return volume;
  }
  if (available < needBytes) {
    throwAtOffset(dataName, static_cast<long long>(data.size()),
                  "data truncated: " + std::to_string(available) + " bytes from byte offset " +
                      std::to_string(start) + ", DimSize of " + h.typeName + " needs " +
                      std::to_string(needBytes));
  }
  volume.voxels.resize(count);
  detail::decodeSamples(data.data() + start, count, *h.type, h.bigEndian, volume.voxels.data());
  return volume;
}

}  // namespace vf
