// NRRD reader (teem's format, http://teem.sourceforge.net/nrrd/format.html): attached (.nrrd) and
// detached (.nhdr) headers; raw, gzip, ascii and hex encodings; one file, a numbered series
// ("data file: slices/quarter.%d 1 93 1") or a LIST of files. Scalar volumes of 1 to 3 axes.
// The volume grid is axis-aligned: "space directions" contribute their lengths as spacings.
#include <algorithm>
#include <cctype>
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

enum class NrrdEncoding { Raw, Gzip, Ascii, Hex };

struct DataSource {
  std::filesystem::path path;
  bool attached = false;  // data follows the header in the same file
};

struct NrrdHeader {
  int dimension = 0;
  long long dimensionLine = 0;
  std::optional<SampleType> type;
  std::string typeName;
  long long typeLine = 0;
  std::vector<long long> sizes;
  long long sizesLine = 0;
  std::vector<double> spacings;  // per axis, from "spacings" or the lengths of "space directions"
  long long spacingsLine = 0;
  bool haveDirections = false;
  glm::dvec3 origin{0.0};
  std::optional<bool> bigEndian;
  std::optional<NrrdEncoding> encoding;
  long long encodingLine = 0;
  std::string dataFile;
  long long dataFileLine = 0;
  std::vector<std::string> listFiles;
  long long lineSkip = 0;
  long long lineSkipLine = 0;
  long long byteSkip = 0;
  long long byteSkipLine = 0;
  std::string content;
  std::size_t headerBytes = 0;  // where attached data starts
  long long headerLines = 0;    // lines up to and including the blank separator line
  bool endedByBlankLine = false;
};

bool parseInteger(std::string_view s, long long& value) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  return ec == std::errc() && ptr == s.data() + s.size();
}

bool parseReal(std::string_view s, double& value) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const std::string text = asciiLower(s);
  if (text == "nan") {
    value = std::nan("");
    return true;
  }
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  return ec == std::errc() && ptr == s.data() + s.size();
}

long long integerField(std::string_view value, const std::string& file, long long line,
                       std::string_view field) {
  long long n = 0;
  if (!parseInteger(trimBlanks(value), n)) {
    throwAtLine(file, line,
                "'" + std::string(field) + "' needs an integer, got '" + std::string(value) + "'");
  }
  return n;
}

std::optional<SampleType> sampleTypeFromName(const std::string& name) {
  static constexpr std::pair<std::string_view, SampleType> kNames[] = {
      {"signed char", SampleType::I8},
      {"char", SampleType::I8},
      {"int8", SampleType::I8},
      {"int8_t", SampleType::I8},
      {"uchar", SampleType::U8},
      {"unsigned char", SampleType::U8},
      {"uint8", SampleType::U8},
      {"uint8_t", SampleType::U8},
      {"short", SampleType::I16},
      {"short int", SampleType::I16},
      {"signed short", SampleType::I16},
      {"signed short int", SampleType::I16},
      {"int16", SampleType::I16},
      {"int16_t", SampleType::I16},
      {"ushort", SampleType::U16},
      {"unsigned short", SampleType::U16},
      {"unsigned short int", SampleType::U16},
      {"uint16", SampleType::U16},
      {"uint16_t", SampleType::U16},
      {"int", SampleType::I32},
      {"signed int", SampleType::I32},
      {"int32", SampleType::I32},
      {"int32_t", SampleType::I32},
      {"uint", SampleType::U32},
      {"unsigned int", SampleType::U32},
      {"uint32", SampleType::U32},
      {"uint32_t", SampleType::U32},
      {"longlong", SampleType::I64},
      {"long long", SampleType::I64},
      {"long long int", SampleType::I64},
      {"signed long long", SampleType::I64},
      {"signed long long int", SampleType::I64},
      {"int64", SampleType::I64},
      {"int64_t", SampleType::I64},
      {"ulonglong", SampleType::U64},
      {"unsigned long long", SampleType::U64},
      {"unsigned long long int", SampleType::U64},
      {"uint64", SampleType::U64},
      {"uint64_t", SampleType::U64},
      {"float", SampleType::F32},
      {"double", SampleType::F64},
  };
  for (const auto& [key, type] : kNames) {
    if (name == key) return type;
  }
  return std::nullopt;
}

// Parses "(a,b,c)" starting at s[pos]; advances pos past ')'.
bool parseVector(std::string_view s, std::size_t& pos, std::vector<double>& out) {
  out.clear();
  if (pos >= s.size() || s[pos] != '(') return false;
  const std::size_t close = s.find(')', pos);
  if (close == std::string_view::npos) return false;
  std::string_view inside = s.substr(pos + 1, close - pos - 1);
  pos = close + 1;
  while (true) {
    const std::size_t comma = inside.find(',');
    double v = 0.0;
    if (!parseReal(trimBlanks(inside.substr(0, comma)), v)) return false;
    out.push_back(v);
    if (comma == std::string_view::npos) break;
    inside.remove_prefix(comma + 1);
  }
  return true;
}

bool isIgnoredField(const std::string& field) {
  static constexpr std::string_view kIgnored[] = {
      "kinds",          "centers",     "centerings",   "axis mins",
      "axismins",       "axis maxs",   "axismaxs",     "units",
      "labels",         "min",         "max",          "old min",
      "oldmin",         "old max",     "oldmax",       "measurement frame",
      "space units",    "thicknesses", "sample units", "sampleunits",
      "number",         "block size",  "blocksize",    "space",
      "space dimension"};
  return std::find(std::begin(kIgnored), std::end(kIgnored), field) != std::end(kIgnored);
}

void parseField(NrrdHeader& h, const std::string& field, std::string_view value,
                const std::string& file, long long line) {
  auto needDimension = [&] {
    if (h.dimension == 0) throwAtLine(file, line, "'" + field + "' before 'dimension'");
  };
  // A per-axis field holds one value per axis.
  auto needOnePerAxis = [&](std::size_t count) {
    if (static_cast<int>(count) != h.dimension) {
      throwAtLine(file, line,
                  "'" + field + "' has " + std::to_string(count) + " values, dimension is " +
                      std::to_string(h.dimension));
    }
  };
  if (field == "dimension") {
    const long long d = integerField(value, file, line, field);
    if (d < 1 || d > 3) {
      throwAtLine(file, line,
                  "dimension " + std::to_string(d) +
                      " is not supported (scalar volumes of 1 to 3 axes only)");
    }
    h.dimension = static_cast<int>(d);
    h.dimensionLine = line;
  } else if (field == "type") {
    h.typeName = asciiLower(trimBlanks(value));
    h.type = sampleTypeFromName(h.typeName);
    if (!h.type)
      throwAtLine(file, line, "unsupported type '" + std::string(trimBlanks(value)) + "'");
    h.typeLine = line;
  } else if (field == "sizes") {
    needDimension();
    h.sizes.clear();
    for (auto token : splitBlanks(value)) {
      long long n = 0;
      if (!parseInteger(token, n)) {
        throwAtLine(file, line, "bad size '" + std::string(token) + "'");
      }
      h.sizes.push_back(n);
    }
    needOnePerAxis(h.sizes.size());
    h.sizesLine = line;
  } else if (field == "spacings") {
    needDimension();
    if (h.haveDirections) throwAtLine(file, line, "both 'spacings' and 'space directions'");
    h.spacings.clear();
    for (auto token : splitBlanks(value)) {
      double s = 0.0;
      if (!parseReal(token, s)) throwAtLine(file, line, "bad spacing '" + std::string(token) + "'");
      h.spacings.push_back(std::isnan(s) ? 1.0 : std::fabs(s));
    }
    needOnePerAxis(h.spacings.size());
    h.spacingsLine = line;
  } else if (field == "space directions") {
    needDimension();
    if (!h.spacings.empty() && !h.haveDirections) {
      throwAtLine(file, line, "both 'spacings' and 'space directions'");
    }
    h.spacings.clear();
    std::size_t pos = 0;
    std::vector<double> v;
    while (true) {
      while (pos < value.size() && (value[pos] == ' ' || value[pos] == '\t')) ++pos;
      if (pos >= value.size()) break;
      if (value.substr(pos, 4) == "none") {
        h.spacings.push_back(1.0);
        pos += 4;
        continue;
      }
      if (!parseVector(value, pos, v)) {
        throwAtLine(file, line, "bad vector in 'space directions' (expected (x,y,z) or none)");
      }
      double length = 0.0;
      for (double c : v) length += c * c;
      h.spacings.push_back(std::sqrt(length));
    }
    if (static_cast<int>(h.spacings.size()) != h.dimension) {
      throwAtLine(file, line,
                  "'space directions' has " + std::to_string(h.spacings.size()) +
                      " entries, dimension is " + std::to_string(h.dimension));
    }
    h.haveDirections = true;
    h.spacingsLine = line;
  } else if (field == "space origin") {
    std::size_t pos = 0;
    std::vector<double> v;
    const std::string_view t = trimBlanks(value);
    if (!parseVector(t, pos, v) || v.empty() || v.size() > 3) {
      throwAtLine(file, line, "bad 'space origin' (expected (x,y,z))");
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) throwAtLine(file, line, "non-finite 'space origin'");
      h.origin[static_cast<int>(i)] = v[i];
    }
  } else if (field == "endian") {
    const std::string e = asciiLower(trimBlanks(value));
    if (e == "little") {
      h.bigEndian = false;
    } else if (e == "big") {
      h.bigEndian = true;
    } else {
      throwAtLine(file, line, "endian must be little or big, got '" + std::string(value) + "'");
    }
  } else if (field == "encoding") {
    const std::string e = asciiLower(trimBlanks(value));
    if (e == "raw") {
      h.encoding = NrrdEncoding::Raw;
    } else if (e == "gzip" || e == "gz") {
      h.encoding = NrrdEncoding::Gzip;
    } else if (e == "ascii" || e == "text" || e == "txt") {
      h.encoding = NrrdEncoding::Ascii;
    } else if (e == "hex") {
      h.encoding = NrrdEncoding::Hex;
    } else {
      throwAtLine(file, line,
                  "unsupported encoding '" + std::string(trimBlanks(value)) +
                      "' (raw, gzip, ascii and hex are)");
    }
    h.encodingLine = line;
  } else if (field == "data file" || field == "datafile") {
    h.dataFile = std::string(trimBlanks(value));
    h.dataFileLine = line;
    if (h.dataFile.empty()) throwAtLine(file, line, "empty 'data file'");
  } else if (field == "line skip" || field == "lineskip") {
    h.lineSkip = integerField(value, file, line, field);
    if (h.lineSkip < 0) throwAtLine(file, line, "negative 'line skip'");
    h.lineSkipLine = line;
  } else if (field == "byte skip" || field == "byteskip") {
    h.byteSkip = integerField(value, file, line, field);
    if (h.byteSkip < -1) throwAtLine(file, line, "'byte skip' must be -1 or at least 0");
    h.byteSkipLine = line;
  } else if (field == "content") {
    h.content = std::string(trimBlanks(value));
  } else if (!isIgnoredField(field)) {
    throwAtLine(file, line, "unknown field '" + field + "'");
  }
}

NrrdHeader parseHeader(std::string_view text, const std::string& file) {
  NrrdHeader h;
  std::size_t pos = 0;
  long long line = 0;
  bool inList = false;
  while (pos < text.size()) {
    const std::size_t newline = text.find('\n', pos);
    const std::size_t end = newline == std::string_view::npos ? text.size() : newline;
    std::string_view raw = text.substr(pos, end - pos);
    pos = newline == std::string_view::npos ? text.size() : newline + 1;
    ++line;
    if (!raw.empty() && raw.back() == '\r') raw.remove_suffix(1);
    if (line == 1) {
      if (raw.size() < 8 || raw.substr(0, 7) != "NRRD000" || raw[7] < '1' || raw[7] > '9') {
        throwAtLine(file, 1, "not a NRRD file (the first line must be NRRD0001 to NRRD0005)");
      }
      continue;
    }
    if (raw.empty()) {
      h.endedByBlankLine = true;
      break;
    }
    if (inList) {
      const std::string_view name = trimBlanks(raw);
      if (!name.empty()) h.listFiles.emplace_back(name);
      continue;
    }
    if (raw.front() == '#') continue;
    if (raw.find(":=") != std::string_view::npos) continue;  // free-form key/value pair
    const std::size_t colon = raw.find(": ");
    if (colon == std::string_view::npos) {
      throwAtLine(file, line, "expected 'field: value', got '" + std::string(raw) + "'");
    }
    const std::string field = asciiLower(trimBlanks(raw.substr(0, colon)));
    parseField(h, field, raw.substr(colon + 2), file, line);
    if ((field == "data file" || field == "datafile")) {
      const auto words = splitBlanks(h.dataFile);
      if (!words.empty() && words[0] == "LIST") inList = true;
    }
  }
  h.headerBytes = pos;
  h.headerLines = line;
  return h;
}

struct FilePlan {
  std::vector<DataSource> sources;
  std::size_t samplesPerFile = 0;
};

// Resolves the data file field (one file, a numbered series or a LIST) into files.
FilePlan planFiles(const NrrdHeader& h, const std::filesystem::path& headerPath,
                   std::size_t totalSamples) {
  const std::string file = headerPath.string();
  FilePlan plan;
  if (h.dataFile.empty()) {
    if (!h.endedByBlankLine) {
      throwAtLine(file, h.headerLines,
                  "no 'data file' field and no blank line before attached data");
    }
    plan.sources.push_back({headerPath, true});
    plan.samplesPerFile = totalSamples;
    return plan;
  }
  const std::filesystem::path base = headerPath.parent_path();
  auto resolve = [&](std::string_view name) {
    const std::filesystem::path p{std::string(name)};
    return p.is_absolute() ? p : base / p;
  };
  const auto words = splitBlanks(h.dataFile);
  long long subdim = h.dimension - 1;
  bool multiple = false;
  if (words[0] == "LIST") {
    if (words.size() > 2) throwAtLine(file, h.dataFileLine, "expected 'LIST [subdim]'");
    if (words.size() == 2) subdim = integerField(words[1], file, h.dataFileLine, "data file");
    if (h.listFiles.empty()) throwAtLine(file, h.dataFileLine, "LIST names no files");
    for (const auto& name : h.listFiles) plan.sources.push_back({resolve(name), false});
    multiple = true;
  } else if (words.size() >= 4 && words[0].find('%') != std::string_view::npos) {
    long long first = 0;
    long long last = 0;
    long long step = 0;
    if (!parseInteger(words[1], first) || !parseInteger(words[2], last) ||
        !parseInteger(words[3], step) || words.size() > 5) {
      throwAtLine(file, h.dataFileLine,
                  "expected 'data file: <format> <min> <max> <step> [subdim]'");
    }
    if (words.size() == 5) subdim = integerField(words[4], file, h.dataFileLine, "data file");
    if (step == 0 || (last - first) / step < 0) {
      throwAtLine(file, h.dataFileLine,
                  "step " + std::to_string(step) + " does not lead from " + std::to_string(first) +
                      " to " + std::to_string(last));
    }
    const unsigned long long count = static_cast<unsigned long long>((last - first) / step) + 1;
    if (count > totalSamples) {
      throwAtLine(
          file, h.dataFileLine,
          std::to_string(count) + " data files for " + std::to_string(totalSamples) + " samples");
    }
    std::string name;
    for (unsigned long long i = 0; i < count; ++i) {
      const long long index = first + static_cast<long long>(i) * step;
      if (!detail::formatNumberedName(words[0], index, name)) {
        throwAtLine(
            file, h.dataFileLine,
            "unsupported file name pattern '" + std::string(words[0]) + "' (one %d, %Nd or %0Nd)");
      }
      plan.sources.push_back({resolve(name), false});
    }
    multiple = true;
  } else {
    plan.sources.push_back({resolve(h.dataFile), false});
  }
  if (!multiple) {
    plan.samplesPerFile = totalSamples;
    return plan;
  }
  if (subdim < 1 || subdim > h.dimension) {
    throwAtLine(
        file, h.dataFileLine,
        "subdim " + std::to_string(subdim) + " is outside 1.." + std::to_string(h.dimension));
  }
  // Each file holds the first `subdim` axes; the files together span the remaining ones.
  std::size_t perFile = 1;
  for (long long axis = 0; axis < subdim; ++axis) {
    perFile *= static_cast<std::size_t>(h.sizes[static_cast<std::size_t>(axis)]);
  }
  if (perFile * plan.sources.size() != totalSamples) {
    throwAtLine(file, h.dataFileLine,
                std::to_string(plan.sources.size()) + " data files of " + std::to_string(perFile) +
                    " samples each do not make the " + std::to_string(totalSamples) +
                    " samples of 'sizes'");
  }
  plan.samplesPerFile = perFile;
  return plan;
}

// Byte offset just past `lines` newlines from `start`, or npos.
std::size_t skipLines(const std::vector<unsigned char>& bytes, std::size_t start, long long lines) {
  std::size_t pos = start;
  for (long long i = 0; i < lines; ++i) {
    const auto it = std::find(bytes.begin() + static_cast<std::ptrdiff_t>(pos), bytes.end(), '\n');
    if (it == bytes.end()) return std::string::npos;
    pos = static_cast<std::size_t>(it - bytes.begin()) + 1;
  }
  return pos;
}

bool hexValue(unsigned char c, unsigned& v) {
  if (c >= '0' && c <= '9') {
    v = c - '0';
  } else if (c >= 'a' && c <= 'f') {
    v = c - 'a' + 10u;
  } else if (c >= 'A' && c <= 'F') {
    v = c - 'A' + 10u;
  } else {
    return false;
  }
  return true;
}

// Appends one data file's samples to `voxels`.
void readSource(const NrrdHeader& h, const DataSource& source,
                const std::vector<unsigned char>& own, std::size_t sampleCount,
                const std::string& headerFile, std::vector<float>& voxels) {
  const std::vector<unsigned char> loaded =
      source.attached ? std::vector<unsigned char>{} : detail::readWholeFile(source.path);
  const std::vector<unsigned char>& bytes = source.attached ? own : loaded;
  const std::string file = source.path.string();
  const std::size_t start = source.attached ? h.headerBytes : 0;
  const long long startLine = source.attached ? h.headerLines + 1 : 1;
  const std::size_t elemBytes = detail::sampleBytes(*h.type);
  const std::size_t needBytes = sampleCount * elemBytes;

  std::size_t pos = skipLines(bytes, start, h.lineSkip);
  if (pos == std::string::npos) {
    throwAtOffset(file, static_cast<long long>(bytes.size()),
                  "'line skip' " + std::to_string(h.lineSkip) + " passes the end of the file");
  }
  const std::size_t base = voxels.size();

  if (*h.encoding == NrrdEncoding::Gzip) {
    if (h.byteSkip < 0)
      throwAtLine(headerFile, h.byteSkipLine, "'byte skip: -1' needs raw encoding");
    const std::size_t skip = static_cast<std::size_t>(h.byteSkip);
    const auto inflated =
        detail::inflateExactly(bytes.data() + pos, bytes.size() - pos, skip + needBytes,
                               detail::DeflateWrapper::Gzip, file, static_cast<long long>(pos));
    voxels.resize(base + sampleCount);
    detail::decodeSamples(inflated.data() + skip, sampleCount, *h.type, h.bigEndian.value_or(false),
                          voxels.data() + base);
    return;
  }
  if (h.byteSkip == -1) {
    if (*h.encoding != NrrdEncoding::Raw) {
      throwAtLine(headerFile, h.byteSkipLine, "'byte skip: -1' needs raw encoding");
    }
    if (bytes.size() - pos < needBytes) {
      throwAtOffset(file, static_cast<long long>(bytes.size()),
                    "file holds " + std::to_string(bytes.size() - pos) +
                        " data bytes, 'sizes' of " + h.typeName + " need " +
                        std::to_string(needBytes));
    }
    pos = bytes.size() - needBytes;
  } else {
    const std::size_t skip = static_cast<std::size_t>(h.byteSkip);
    if (bytes.size() - pos < skip) {
      throwAtOffset(file, static_cast<long long>(bytes.size()),
                    "'byte skip' " + std::to_string(skip) + " passes the end of the file");
    }
    pos += skip;
  }
  const std::size_t available = bytes.size() - pos;

  switch (*h.encoding) {
    case NrrdEncoding::Raw:
      if (available < needBytes) {
        throwAtOffset(file, static_cast<long long>(bytes.size()),
                      "data truncated: " + std::to_string(available) + " bytes from byte offset " +
                          std::to_string(pos) + ", 'sizes' of " + h.typeName + " need " +
                          std::to_string(needBytes));
      }
      voxels.resize(base + sampleCount);
      detail::decodeSamples(bytes.data() + pos, sampleCount, *h.type, h.bigEndian.value_or(false),
                            voxels.data() + base);
      return;
    case NrrdEncoding::Ascii: {
      // Every value takes at least one character and one separator.
      if (available / 2 + 1 < sampleCount) {
        throwAtOffset(file, static_cast<long long>(bytes.size()),
                      "data truncated: " + std::to_string(available) + " bytes cannot hold " +
                          std::to_string(sampleCount) + " ascii values");
      }
      voxels.resize(base + sampleCount);
      const std::string_view text(reinterpret_cast<const char*>(bytes.data() + pos), available);
      const long long line =
          startLine + std::count(bytes.begin() + static_cast<std::ptrdiff_t>(start),
                                 bytes.begin() + static_cast<std::ptrdiff_t>(pos), '\n');
      detail::parseAsciiSamples(text, sampleCount, voxels.data() + base, file, line);
      return;
    }
    case NrrdEncoding::Hex: {
      if (available / 2 < needBytes) {
        throwAtOffset(file, static_cast<long long>(bytes.size()),
                      "data truncated: " + std::to_string(available) + " bytes cannot hold " +
                          std::to_string(needBytes) + " hex-encoded bytes");
      }
      std::vector<unsigned char> decoded(needBytes);
      std::size_t p = pos;
      for (std::size_t i = 0; i < needBytes; ++i) {
        unsigned digits[2] = {0, 0};
        for (unsigned& digit : digits) {
          while (p < bytes.size() && std::isspace(bytes[p])) ++p;
          if (p == bytes.size()) {
            throwAtOffset(file, static_cast<long long>(p),
                          "hex data ends after " + std::to_string(i) + " of " +
                              std::to_string(needBytes) + " bytes");
          }
          if (!hexValue(bytes[p], digit)) {
            throwAtOffset(file, static_cast<long long>(p), "bad hex digit");
          }
          ++p;
        }
        decoded[i] = static_cast<unsigned char>(digits[0] * 16 + digits[1]);
      }
      voxels.resize(base + sampleCount);
      detail::decodeSamples(decoded.data(), sampleCount, *h.type, h.bigEndian.value_or(false),
                            voxels.data() + base);
      return;
    }
    case NrrdEncoding::Gzip:
      return;
  }
}

// The header's checks and the volume's geometry (no voxels); `total` gets the sample count.
Volume checkedGeometry(const NrrdHeader& h, const std::string& file, std::size_t& total) {
  if (h.dimension == 0) throwAtLine(file, 0, "no 'dimension' field");
  if (!h.type) throwAtLine(file, 0, "no 'type' field");
  if (h.sizes.empty()) throwAtLine(file, 0, "no 'sizes' field");
  if (!h.encoding) throwAtLine(file, 0, "no 'encoding' field");
  const std::size_t elemBytes = detail::sampleBytes(*h.type);
  if (elemBytes > 1 && *h.encoding != NrrdEncoding::Ascii && !h.bigEndian) {
    throwAtLine(file, h.typeLine, "type '" + h.typeName + "' needs an 'endian' field");
  }

  std::array<long long, 3> dims{1, 1, 1};
  for (int axis = 0; axis < h.dimension; ++axis) {
    dims[static_cast<std::size_t>(axis)] = h.sizes[static_cast<std::size_t>(axis)];
  }
  total = detail::checkedVoxelCount(dims, elemBytes, file, h.sizesLine);

  Volume volume;
  volume.dims =
      glm::ivec3(static_cast<int>(dims[0]), static_cast<int>(dims[1]), static_cast<int>(dims[2]));
  for (std::size_t axis = 0; axis < h.spacings.size(); ++axis) {
    const double s = h.spacings[axis];
    if (!(s > 0.0) || !std::isfinite(s)) {
      throwAtLine(file, h.spacingsLine,
                  "spacing on axis " + std::to_string(axis) + " must be positive and finite");
    }
    volume.spacing[static_cast<int>(axis)] = s;
  }
  volume.origin = h.origin;
  volume.sourceType = detail::closestScalarType(*h.type);
  if (!h.content.empty()) volume.fieldName = h.content;
  return volume;
}

// The plan's data files, each checked to exist.
FilePlan checkedPlan(const NrrdHeader& h, const std::filesystem::path& path, std::size_t total) {
  FilePlan plan = planFiles(h, path, total);
  for (const DataSource& source : plan.sources) {
    if (!source.attached) {
      std::error_code error;
      if (!std::filesystem::is_regular_file(source.path, error)) {
        throwAtLine(path.string(), h.dataFileLine,
                    "data file '" + source.path.string() + "' not found");
      }
    }
  }
  return plan;
}

// Raw data without line skips: refuses, before reading or allocating anything, files that cannot
// hold the sizes; returns the first file's size.
std::uintmax_t checkRawSizes(const NrrdHeader& h, const FilePlan& plan) {
  const std::size_t needBytes = plan.samplesPerFile * detail::sampleBytes(*h.type);
  std::uintmax_t firstSize = 0;
  for (const DataSource& source : plan.sources) {
    const std::uintmax_t size = detail::fileSizeOrThrow(source.path);
    if (&source == &plan.sources.front()) firstSize = size;
    const std::uintmax_t start = (source.attached ? h.headerBytes : 0) +
                                 static_cast<std::uintmax_t>(std::max(0LL, h.byteSkip));
    if (size < start || size - start < needBytes) {
      throwAtOffset(source.path.string(), static_cast<long long>(size),
                    "data truncated: 'sizes' of " + h.typeName + " need " +
                        std::to_string(needBytes) + " bytes from byte offset " +
                        std::to_string(start) + ", the file has " + std::to_string(size));
    }
  }
  return firstSize;
}

// The header's bytes: up to and including the blank line that ends it (as parseHeader reads
// it), or the whole file when it has none (a detached header). Read in growing pieces, so that
// attached data is not read.
std::vector<unsigned char> headerOnly(const std::filesystem::path& path) {
  const std::uintmax_t size = detail::fileSizeOrThrow(path);
  std::size_t want = std::size_t{64} << 10;
  while (true) {
    const auto n = static_cast<std::size_t>(std::min<std::uintmax_t>(size, want));
    std::vector<unsigned char> head = detail::readFileRange(path, 0, n);
    const std::string_view text(reinterpret_cast<const char*>(head.data()), head.size());
    std::size_t pos = 0;
    for (long long line = 1;; ++line) {
      const std::size_t newline = text.find('\n', pos);
      if (newline == std::string_view::npos) break;
      std::string_view raw = text.substr(pos, newline - pos);
      if (!raw.empty() && raw.back() == '\r') raw.remove_suffix(1);
      pos = newline + 1;
      if (line > 1 && raw.empty()) {
        head.resize(pos);
        return head;
      }
    }
    if (n == size) return head;
    want *= 4;
  }
}

}  // namespace

namespace detail {

std::optional<RawSampleRun> nrrdSampleRun(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::vector<unsigned char> bytes = headerOnly(path);
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const NrrdHeader h = parseHeader(text, file);
  std::size_t total = 0;
  RawSampleRun run;
  run.geometry = checkedGeometry(h, file, total);
  if (*h.encoding != NrrdEncoding::Raw || h.lineSkip != 0) return std::nullopt;
  const FilePlan plan = checkedPlan(h, path, total);
  if (plan.sources.size() != 1) return std::nullopt;
  const std::uintmax_t size = checkRawSizes(h, plan);
  const DataSource& source = plan.sources.front();
  const std::uintmax_t needBytes = total * sampleBytes(*h.type);
  run.file = source.path;
  run.offset = h.byteSkip == -1 ? size - needBytes
                                : (source.attached ? h.headerBytes : 0) +
                                      static_cast<std::uintmax_t>(h.byteSkip);
  run.type = *h.type;
  run.bigEndian = h.bigEndian.value_or(false);
  return run;
}

}  // namespace detail

Volume readNrrdVolume(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::vector<unsigned char> bytes = detail::readWholeFile(path);
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const NrrdHeader h = parseHeader(text, file);
  std::size_t total = 0;
  Volume volume = checkedGeometry(h, file, total);
  const FilePlan plan = checkedPlan(h, path, total);
  if (*h.encoding == NrrdEncoding::Raw && h.lineSkip == 0) {
    checkRawSizes(h, plan);
    volume.voxels.reserve(total);
  }
  for (const DataSource& source : plan.sources) {
    readSource(h, source, bytes, plan.samplesPerFile, file, volume.voxels);
  }
  return volume;
}

}  // namespace vf
