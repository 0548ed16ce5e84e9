// The NRRD header parser: the magic line, "field: value" lines (case-insensitive fields, the
// free-form "key:=value" lines skipped), up to the blank line before attached data.
#include "datasets/nrrd_header.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

#include "datasets/header_text.h"
#include "engine/ascii_case.h"
#include "engine/error.h"

namespace vf::detail {

bool parseNrrdInteger(std::string_view s, long long& value) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  return ec == std::errc() && ptr == s.data() + s.size();
}

long long nrrdIntegerField(std::string_view value, const std::string& file, long long line,
                           std::string_view field) {
  long long n = 0;
  if (!parseNrrdInteger(trimBlanks(value), n)) {
    throwAtLine(file, line,
                "'" + std::string(field) + "' needs an integer, got '" + std::string(value) + "'");
  }
  return n;
}

namespace {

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
    const long long d = nrrdIntegerField(value, file, line, field);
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
      if (!parseNrrdInteger(token, n)) {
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
    h.lineSkip = nrrdIntegerField(value, file, line, field);
    if (h.lineSkip < 0) throwAtLine(file, line, "negative 'line skip'");
    h.lineSkipLine = line;
  } else if (field == "byte skip" || field == "byteskip") {
    h.byteSkip = nrrdIntegerField(value, file, line, field);
    if (h.byteSkip < -1) throwAtLine(file, line, "'byte skip' must be -1 or at least 0");
    h.byteSkipLine = line;
  } else if (field == "content") {
    h.content = std::string(trimBlanks(value));
  } else if (!isIgnoredField(field)) {
    throwAtLine(file, line, "unknown field '" + field + "'");
  }
}

}  // namespace

NrrdHeader parseNrrdHeader(std::string_view text, const std::string& file) {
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

}  // namespace vf::detail
