#pragma once
// Private to datasets/: the NRRD header (teem's format) as parsed, before any data is read; the
// reader (nrrd.cpp) plans and reads the data files from it.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "datasets/volume_decode.h"

namespace vf::detail {

enum class NrrdEncoding { Raw, Gzip, Ascii, Hex };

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

// The header's fields, each checked where it is read; DataError naming the file and line.
NrrdHeader parseNrrdHeader(std::string_view text, const std::string& file);
// A whole decimal integer (an optional sign, no trailing text).
bool parseNrrdInteger(std::string_view s, long long& value);
// That integer of a field's value; DataError naming the file, line and field otherwise.
long long nrrdIntegerField(std::string_view value, const std::string& file, long long line,
                           std::string_view field);

}  // namespace vf::detail
