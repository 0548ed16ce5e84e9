#pragma once
// Private to datasets/: the DataArray codec of VTK XML files. The XML part of a file is parsed
// apart from its appended block (raw appended data may hold any bytes), and a DataArray element
// decodes from ascii, inline base64 ("binary") or appended (raw or base64) form, optionally
// zlib-compressed, into its values in the file's type and byte order. The .vtu/.vti readers and
// the .vtu writer are vtk_xml.cpp.
#include <pugixml.hpp>

#include <cmath>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "datasets/reader_support.h"
#include "datasets/volume_decode.h"
#include "engine/error.h"
#include "engine/mesh.h"

namespace vf::detail {

// The parsed XML of a VTK file and where its appended block lies in the file's bytes.
struct VtkXmlFile {
  std::string name;
  FileBuffer buffer;
  pugi::xml_document doc;
  pugi::xml_node root;
  bool bigEndian = false;
  bool headerUInt64 = false;
  bool zlib = false;
  bool hasAppended = false;
  bool appendedBase64 = false;
  std::size_t appendedBegin = 0;  // first byte after the '_' marker
  std::size_t appendedEnd = 0;

  explicit VtkXmlFile(const std::filesystem::path& path) : name(path.string()), buffer(path) {}
  // The file's first `maxBytes` only (its XML, for a file whose appended data is read apart).
  VtkXmlFile(const std::filesystem::path& path, std::size_t maxBytes)
      : name(path.string()), buffer(path, maxBytes) {}

  long long lineAt(std::size_t offset) const { return lineOfOffset(buffer.text(), offset); }
  [[noreturn]] void failAt(std::size_t offset, const std::string& message) const {
    throwAtOffset(name, static_cast<long long>(offset), message);
  }
  [[noreturn]] void failAtNode(const pugi::xml_node& node, const std::string& message) const {
    const std::ptrdiff_t offset = node.offset_debug();
    throwAtLine(name, offset >= 0 ? lineAt(static_cast<std::size_t>(offset)) : 0, message);
  }
};

// The sample type of a DataArray's type attribute (Int8 ... Float64).
std::optional<SampleType> sampleTypeOf(std::string_view name);

// Parses the XML part of the file and checks that its VTKFile type is expectedType. The XML
// handed to pugixml stops at the <AppendedData> start tag and is closed artificially.
void parseVtkXml(VtkXmlFile& file, const char* expectedType);

// One DataArray's values in the file's type and byte order (ascii values become native Float64,
// which holds every id up to 2^53 exactly).
struct DecodedArray {
  std::string name;
  SampleType type = SampleType::F32;
  SampleType declaredType = SampleType::F32;  // as named in the file, also for ascii data
  bool bigEndian = false;
  int components = 1;
  // The values: in `owned`, or for uncompressed appended raw data straight in the file buffer.
  std::vector<unsigned char> owned;
  const unsigned char* data = nullptr;
  std::size_t size = 0;
  std::size_t fileOffset = 0;

  void adoptOwned() {
    data = owned.data();
    size = owned.size();
  }
  std::size_t valueCount() const { return size / sampleBytes(type); }
};

inline std::string describe(const DecodedArray& array) {
  return "DataArray '" + array.name + "'";
}

// Decodes a DataArray element holding `tuples` tuples of `requiredComponents` components (0: as
// many as the element says).
DecodedArray decodeDataArray(const VtkXmlFile& file, const pugi::xml_node& node, std::size_t tuples,
                             int requiredComponents);

std::vector<float> toFloats(const DecodedArray& array);

// The vtkGhostType bit of a cell that another piece owns (vtkDataSetAttributes::DUPLICATECELL).
inline constexpr unsigned kVtkDuplicateCell = 1;

// The .vtu reader behind readVtuMesh, for the pieces of a .pvtu too: cells whose vtkGhostType has
// the duplicate bit are left out (counted into *duplicateCellsLeftOut when given); allowNoCells
// accepts a file that holds no cells (a piece may be empty).
TetMesh readVtuFile(const std::filesystem::path& path, bool allowNoCells,
                    std::size_t* duplicateCellsLeftOut);

// Values [begin, begin + count) of an integer array (or of ascii values that are integers).
template <typename Out>
void integerRange(const VtkXmlFile& file, const pugi::xml_node& node, const DecodedArray& array,
                  std::size_t begin, std::size_t count, Out* out) {
  const bool ascii = node.attribute("format").as_string("ascii") == std::string_view("ascii");
  if (ascii) {
    for (std::size_t i = 0; i < count; ++i) {
      double v = 0.0;
      std::memcpy(&v, array.data + (begin + i) * sizeof(double), sizeof(double));
      if (v != std::floor(v) || !(std::fabs(v) < 9.0e15)) {
        file.failAtNode(node, describe(array) + ": value " + std::to_string(v) + " at index " +
                                  std::to_string(begin + i) + " is not an integer");
      }
      const auto wide = static_cast<long long>(v);
      out[i] = wide < static_cast<long long>(std::numeric_limits<Out>::min())
                   ? std::numeric_limits<Out>::min()
               : wide > static_cast<long long>(std::numeric_limits<Out>::max())
                   ? std::numeric_limits<Out>::max()
                   : static_cast<Out>(wide);
    }
    return;
  }
  if (!isIntegerSample(array.type)) {
    file.failAtNode(
        node, describe(array) + ": must have an integer type, not " + sampleTypeName(array.type));
  }
  decodeIntegers(array.data + begin * sampleBytes(array.type), count, array.type, array.bigEndian,
                 out);
}

template <typename Out>
std::vector<Out> toIntegers(const VtkXmlFile& file, const pugi::xml_node& node,
                            const DecodedArray& array) {
  std::vector<Out> out(array.valueCount());
  integerRange(file, node, array, 0, out.size(), out.data());
  return out;
}

// Text for an XML attribute value: & < > " as entities.
std::string xmlEscaped(std::string_view text);

}  // namespace vf::detail
