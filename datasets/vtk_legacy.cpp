// VTK legacy .vtk files (versions 1.0 to 5.1, ASCII or big-endian BINARY): UNSTRUCTURED_GRID
// meshes and STRUCTURED_POINTS volumes. Binary data follows its keyword line's '\n' directly.
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "datasets/cell_tetrahedralize.h"
#include "datasets/mesh_io.h"
#include "datasets/reader_support.h"
#include "datasets/volume_decode.h"
#include "datasets/volume_io.h"
#include "engine/ascii_case.h"
#include "engine/error.h"

namespace vf {
namespace {

using detail::SampleType;
using detail::TextCursor;

// A value type as named in the file; "bit" arrays are packed and can only be skipped.
struct LegacyType {
  SampleType sample = SampleType::F32;
  bool bit = false;
};

// Names may encode special characters as %XX (VTK 4.2 and later).
std::string decodedName(std::string_view text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '%' && i + 2 < text.size()) {
      unsigned value = 0;
      const auto [ptr, ec] = std::from_chars(text.data() + i + 1, text.data() + i + 3, value, 16);
      if (ec == std::errc() && ptr == text.data() + i + 3) {
        out += static_cast<char>(value);
        i += 2;
        continue;
      }
    }
    out += text[i];
  }
  return out;
}

class LegacyReader {
 public:
  explicit LegacyReader(const std::filesystem::path& path)
      : buffer_(path), in_(buffer_.text(), path.string()) {}

  // Reads the four header lines; returns the DATASET type in upper case.
  std::string readHeader() {
    const std::string_view first = in_.restOfLine();
    constexpr std::string_view kMagic = "# vtk datafile version";
    if (first.size() < kMagic.size() || asciiLower(first.substr(0, kMagic.size())) != kMagic) {
      throwAtLine(in_.file(), 1, "not a VTK legacy file (expected '# vtk DataFile Version x.y')");
    }
    double version = 0.0;  // any number: 1.0 to 5.1 differ only in ways detected below
    std::string_view versionText = first.substr(kMagic.size());
    while (!versionText.empty() && TextCursor::isBlank(versionText.front()))
      versionText.remove_prefix(1);
    while (!versionText.empty() && TextCursor::isBlank(versionText.back()))
      versionText.remove_suffix(1);
    if (!TextCursor::parseNumber(versionText, version)) {
      throwAtLine(in_.file(), 1, "bad version '" + std::string(versionText) + "'");
    }
    in_.restOfLine();  // the title, which may be empty
    const std::string format = asciiLower(in_.token());
    if (format == "binary") {
      binary_ = true;
    } else if (format != "ascii") {
      in_.fail("expected ASCII or BINARY, got '" + format + "'");
    }
    in_.endLine("the file format");
    if (asciiLower(in_.token()) != "dataset") in_.fail("expected DATASET");
    const std::string type = asciiUpper(in_.token());
    if (type.empty()) in_.fail("expected a dataset type after DATASET");
    in_.endLine("the dataset type");
    return type;
  }

  TetMesh readUnstructuredGrid() {
    std::vector<glm::vec3> positions;
    bool havePoints = false;
    std::vector<int64_t> cellOffsets;  // cellCount + 1 entries into cellIds
    std::vector<int32_t> cellIds;
    bool haveCells = false;
    std::vector<int32_t> cellTypes;
    bool haveTypes = false;
    std::size_t typesOffset = 0;
    std::vector<ScalarField> fields;

    while (!in_.atEnd()) {
      const std::size_t keywordOffset = in_.offset();
      const std::string keyword = asciiLower(in_.token());
      if (keyword == "points") {
        if (havePoints) in_.failAt(keywordOffset, "a second POINTS section");
        positions = readPoints();
        havePoints = true;
      } else if (keyword == "cells") {
        if (haveCells) in_.failAt(keywordOffset, "a second CELLS section");
        readCells(cellOffsets, cellIds);
        haveCells = true;
      } else if (keyword == "cell_types") {
        if (haveTypes) in_.failAt(keywordOffset, "a second CELL_TYPES section");
        const long long count = readCount("CELL_TYPES count");
        in_.endLine("the CELL_TYPES count");
        if (!haveCells) in_.failAt(keywordOffset, "CELL_TYPES before CELLS");
        if (count != static_cast<long long>(cellOffsets.size()) - 1) {
          in_.failAt(keywordOffset, "CELL_TYPES count " + std::to_string(count) +
                                        " differs from the CELLS count " +
                                        std::to_string(cellOffsets.size() - 1));
        }
        typesOffset = in_.offset();
        cellTypes =
            readIntegers<int32_t>(static_cast<std::size_t>(count), {SampleType::I32}, "cell types");
        haveTypes = true;
      } else if (keyword == "point_data") {
        const long long count = readCount("POINT_DATA count");
        in_.endLine("the POINT_DATA count");
        if (havePoints && count != static_cast<long long>(positions.size())) {
          in_.failAt(keywordOffset, "POINT_DATA count " + std::to_string(count) +
                                        " differs from the POINTS count " +
                                        std::to_string(positions.size()));
        }
        readAttributes(static_cast<std::size_t>(count), &fields);
      } else if (!skipIgnoredSection(keyword)) {
        in_.failAt(keywordOffset,
                   "unknown keyword '" + keyword.substr(0, 40) + "' in an UNSTRUCTURED_GRID");
      }
    }
    if (!havePoints) in_.fail("no POINTS section");
    if (!haveCells) in_.fail("no CELLS section");
    if (!haveTypes) in_.fail("no CELL_TYPES section");

    TetMesh mesh;
    const auto pointCount = static_cast<long long>(positions.size());
    const std::size_t cellCount = cellTypes.size();
    mesh.tets.reserve(cellCount);
    for (std::size_t c = 0; c < cellCount; ++c) {
      const int needed = detail::tetrahedralizedPointCount(cellTypes[c]);
      if (needed == 0) {
        in_.failAt(typesOffset, "cell " + std::to_string(c) + ": " +
                                    detail::unsupportedCellMessage(cellTypes[c]));
      }
      const int64_t begin = cellOffsets[c];
      const int64_t size = cellOffsets[c + 1] - begin;
      if (size != needed) {
        in_.failAt(typesOffset, detail::cellPointCountMessage(c, cellTypes[c], size, needed));
      }
      int32_t ids[8];
      for (int i = 0; i < needed; ++i) {
        const int32_t id = cellIds[static_cast<std::size_t>(begin + i)];
        if (id < 0 || id >= pointCount) {
          in_.failAt(cellsOffset_, detail::pointIndexMessage(c, id, pointCount));
        }
        ids[i] = id;
      }
      detail::appendCellTets(cellTypes[c], ids, mesh.tets);
    }
    if (mesh.tets.empty()) in_.fail("the file holds no cells");
    if (mesh.tets.size() > static_cast<std::size_t>(std::numeric_limits<int32_t>::max())) {
      in_.fail("more than 2147483647 tetrahedra");
    }
    for (ScalarField& field : fields) {
      if (field.values.size() != positions.size()) {
        in_.fail("point field '" + field.name + "' has " + std::to_string(field.values.size()) +
                 " values for " + std::to_string(positions.size()) + " points");
      }
    }
    mesh.positions = std::move(positions);
    mesh.fields = std::move(fields);
    return mesh;
  }

  Volume readStructuredPoints() {
    std::array<long long, 3> dims{0, 0, 0};
    bool haveDims = false;
    std::array<double, 3> spacing{1.0, 1.0, 1.0};
    std::array<double, 3> origin{0.0, 0.0, 0.0};
    std::vector<ScalarField> fields;
    SampleType sample = SampleType::F32;
    std::size_t voxelCount = 0;
    std::size_t dimsOffset = 0;

    while (!in_.atEnd()) {
      const std::size_t keywordOffset = in_.offset();
      const std::string keyword = asciiLower(in_.token());
      if (keyword == "dimensions") {
        dimsOffset = keywordOffset;
        for (long long& d : dims) d = in_.integer("a dimension");
        in_.endLine("DIMENSIONS");
        voxelCount = detail::checkedVoxelCount(dims, 1, in_.file(), in_.line() - 1);
        haveDims = true;
      } else if (keyword == "spacing" || keyword == "aspect_ratio") {
        for (double& s : spacing) s = finiteValue("a spacing");
        in_.endLine("SPACING");
      } else if (keyword == "origin") {
        for (double& o : origin) o = finiteValue("an origin coordinate");
        in_.endLine("ORIGIN");
      } else if (keyword == "point_data") {
        const long long count = readCount("POINT_DATA count");
        in_.endLine("the POINT_DATA count");
        if (!haveDims) in_.failAt(keywordOffset, "POINT_DATA before DIMENSIONS");
        if (static_cast<std::size_t>(count) != voxelCount) {
          in_.failAt(keywordOffset, "POINT_DATA count " + std::to_string(count) +
                                        " differs from the DIMENSIONS product " +
                                        std::to_string(voxelCount));
        }
        readAttributes(voxelCount, &fields, fields.empty() ? &sample : nullptr);
      } else if (!skipIgnoredSection(keyword)) {
        in_.failAt(keywordOffset,
                   "unknown keyword '" + keyword.substr(0, 40) + "' in STRUCTURED_POINTS");
      }
    }
    if (!haveDims) in_.fail("no DIMENSIONS");
    if (fields.empty()) in_.failAt(dimsOffset, "no one-component point data to use as the volume");
    Volume volume;
    volume.dims = {static_cast<int>(dims[0]), static_cast<int>(dims[1]), static_cast<int>(dims[2])};
    volume.spacing = {spacing[0], spacing[1], spacing[2]};
    volume.origin = {origin[0], origin[1], origin[2]};
    volume.sourceType = detail::closestScalarType(sample);
    volume.fieldName = fields.front().name;
    volume.voxels = std::move(fields.front().values);
    return volume;
  }

 private:
  long long readCount(const char* what) {
    const long long count = in_.integer(what);
    if (count < 0 || count > std::numeric_limits<int32_t>::max()) {
      in_.fail(std::string(what) + " " + std::to_string(count) + " is outside [0, 2147483647]");
    }
    return count;
  }

  double finiteValue(const char* what) {
    const double value = in_.doubleValue(what);
    if (!std::isfinite(value)) in_.fail(std::string(what) + " is not finite");
    return value;
  }

  LegacyType readType() {
    const std::size_t at = in_.offset();
    const std::string name = asciiLower(in_.token());
    static constexpr std::pair<std::string_view, SampleType> kTypes[] = {
        {"unsigned_char", SampleType::U8},
        {"char", SampleType::I8},
        {"signed_char", SampleType::I8},
        {"unsigned_short", SampleType::U16},
        {"short", SampleType::I16},
        {"unsigned_int", SampleType::U32},
        {"int", SampleType::I32},
        {"unsigned_long", SampleType::U64},
        {"long", SampleType::I64},
        {"float", SampleType::F32},
        {"double", SampleType::F64},
        {"vtkidtype", SampleType::I64},
        {"vtktypeint8", SampleType::I8},
        {"vtktypeuint8", SampleType::U8},
        {"vtktypeint16", SampleType::I16},
        {"vtktypeuint16", SampleType::U16},
        {"vtktypeint32", SampleType::I32},
        {"vtktypeuint32", SampleType::U32},
        {"vtktypeint64", SampleType::I64},
        {"vtktypeuint64", SampleType::U64},
        {"vtktypefloat32", SampleType::F32},
        {"vtktypefloat64", SampleType::F64},
        {"unsigned_long_long", SampleType::U64},
        {"long_long", SampleType::I64}};
    for (const auto& [typeName, sample] : kTypes) {
      if (name == typeName) return {sample, false};
    }
    if (name == "bit") return {SampleType::U8, true};
    in_.failAt(at, "unknown data type '" + name.substr(0, 40) + "'");
  }

  // The bytes `count` values need: binary exactly, ASCII at least one digit and a separator each.
  void checkRoom(std::size_t count, const LegacyType& type, const char* what) {
    const std::size_t size = type.bit ? 1 : detail::sampleBytes(type.sample);
    // FIELD arrays multiply two 32-bit counts; compute the bytes without wrapping around.
    std::size_t needed = 0;
    bool overflow = false;
    if (binary_) {
      overflow = type.bit ? false : __builtin_mul_overflow(count, size, &needed);
      if (type.bit) needed = count / 8 + (count % 8 != 0 ? 1 : 0);
    } else {
      overflow = __builtin_mul_overflow(count, std::size_t{2}, &needed);
      if (count > 0) --needed;
    }
    if (overflow || needed > in_.remaining()) {
      in_.fail(std::string(what) + ": " + std::to_string(count) + " values need " +
               (binary_ ? "" : "at least ") + (overflow ? "more" : std::to_string(needed)) +
               " bytes but only " + std::to_string(in_.remaining()) + " remain");
    }
  }

  // Binary data starts right here; returns its bytes and moves past them.
  const unsigned char* takeBinary(std::size_t bytes) {
    const auto* data = reinterpret_cast<const unsigned char*>(in_.text().data()) + in_.offset();
    in_.jumpTo(in_.offset() + bytes);
    return data;
  }

  std::vector<float> readFloats(std::size_t count, const LegacyType& type, const char* what) {
    checkRoom(count, type, what);
    std::vector<float> values(count);
    if (binary_) {
      const unsigned char* data = takeBinary(count * detail::sampleBytes(type.sample));
      detail::decodeSamples(data, count, type.sample, true, values.data());
    } else {
      for (float& v : values) v = in_.floatValue(what);
    }
    return values;
  }

  template <typename Out>
  std::vector<Out> readIntegers(std::size_t count, const LegacyType& type, const char* what) {
    if (!detail::isIntegerSample(type.sample) || type.bit) {
      in_.fail(std::string(what) + " must have an integer type");
    }
    checkRoom(count, type, what);
    std::vector<Out> values(count);
    if (binary_) {
      const unsigned char* data = takeBinary(count * detail::sampleBytes(type.sample));
      detail::decodeIntegers(data, count, type.sample, true, values.data());
    } else {
      for (Out& v : values) {
        const long long wide = in_.integer(what);
        v = static_cast<Out>(std::clamp<long long>(wide, std::numeric_limits<Out>::min(),
                                                   std::numeric_limits<Out>::max()));
      }
    }
    return values;
  }

  void skipValues(std::size_t count, const LegacyType& type, const char* what) {
    checkRoom(count, type, what);
    if (binary_) {
      takeBinary(type.bit ? (count + 7) / 8 : count * detail::sampleBytes(type.sample));
      return;
    }
    for (std::size_t i = 0; i < count; ++i) {
      if (in_.token().empty()) in_.fail(std::string("unexpected end of file in ") + what);
    }
  }

  std::vector<glm::vec3> readPoints() {
    const long long count = readCount("POINTS count");
    const LegacyType type = readType();
    in_.endLine("the POINTS type");
    const std::size_t at = in_.offset();
    const std::vector<float> values =
        readFloats(static_cast<std::size_t>(count) * 3, type, "POINTS");
    std::vector<glm::vec3> positions(static_cast<std::size_t>(count));
    for (std::size_t p = 0; p < positions.size(); ++p) {
      positions[p] = {values[3 * p], values[3 * p + 1], values[3 * p + 2]};
      if (!std::isfinite(values[3 * p]) || !std::isfinite(values[3 * p + 1]) ||
          !std::isfinite(values[3 * p + 2])) {
        in_.failAt(at, "point " + std::to_string(p) + " has a non-finite coordinate");
      }
    }
    return positions;
  }

  // CELLS in the classic layout (n, then per cell its size and ids) or, from version 5, as
  // OFFSETS and CONNECTIVITY arrays.
  void readCells(std::vector<int64_t>& offsets, std::vector<int32_t>& ids) {
    const long long first = readCount("CELLS count");
    const long long second = readCount("CELLS size");
    in_.endLine("the CELLS counts");
    cellsOffset_ = in_.offset();
    if (in_.acceptWord("OFFSETS")) {
      const LegacyType offsetType = readType();
      in_.endLine("the OFFSETS type");
      if (first < 1) in_.fail("CELLS needs at least one offset");
      offsets = readIntegers<int64_t>(static_cast<std::size_t>(first), offsetType, "OFFSETS");
      if (!in_.acceptWord("CONNECTIVITY")) in_.fail("expected CONNECTIVITY after the OFFSETS");
      const LegacyType idType = readType();
      in_.endLine("the CONNECTIVITY type");
      cellsOffset_ = in_.offset();
      ids = readIntegers<int32_t>(static_cast<std::size_t>(second), idType, "CONNECTIVITY");
      if (offsets.front() != 0 || offsets.back() != second) {
        in_.fail("OFFSETS must run from 0 to the CONNECTIVITY size " + std::to_string(second));
      }
      for (std::size_t c = 1; c < offsets.size(); ++c) {
        if (offsets[c] < offsets[c - 1]) {
          in_.fail("OFFSETS decrease at cell " + std::to_string(c - 1));
        }
      }
      return;
    }
    const std::vector<int32_t> list =
        readIntegers<int32_t>(static_cast<std::size_t>(second), {SampleType::I32}, "CELLS");
    offsets.assign(1, 0);
    // Each cell takes at least its size entry from the list: a larger count fails in the loop
    // below, so it must not size the reservation (a corrupt count would exhaust memory first).
    offsets.reserve(std::min(static_cast<std::size_t>(first), list.size()) + 1);
    ids.reserve(list.size());
    std::size_t pos = 0;
    for (long long c = 0; c < first; ++c) {
      if (pos >= list.size()) {
        in_.failAt(cellsOffset_, "CELLS size " + std::to_string(second) + " ends inside cell " +
                                     std::to_string(c) + " of " + std::to_string(first));
      }
      const int32_t size = list[pos++];
      if (size < 0 || static_cast<std::size_t>(size) > list.size() - pos) {
        in_.failAt(cellsOffset_, "cell " + std::to_string(c) + " claims " + std::to_string(size) +
                                     " points, beyond the CELLS size " + std::to_string(second));
      }
      ids.insert(ids.end(), list.begin() + static_cast<std::ptrdiff_t>(pos),
                 list.begin() + static_cast<std::ptrdiff_t>(pos) + size);
      pos += static_cast<std::size_t>(size);
      offsets.push_back(static_cast<int64_t>(ids.size()));
    }
    if (pos != list.size()) {
      in_.failAt(cellsOffset_, "CELLS size " + std::to_string(second) + " but the " +
                                   std::to_string(first) + " cells use " + std::to_string(pos));
    }
  }

  // Reads past the sections that both dataset kinds allow and volflow does not use (cell data,
  // field data, metadata); false when the keyword is none of them.
  bool skipIgnoredSection(const std::string& keyword) {
    if (keyword == "cell_data") {
      const long long count = readCount("CELL_DATA count");
      in_.endLine("the CELL_DATA count");
      readAttributes(static_cast<std::size_t>(count), nullptr);
    } else if (keyword == "field") {
      readField(0, nullptr);
    } else if (keyword == "metadata") {
      skipMetadata();
    } else {
      return false;
    }
    return true;
  }

  // Skips "METADATA" blocks (VTK 5 writes them after arrays): lines up to a blank one.
  void skipMetadata() {
    in_.endLine("METADATA");
    while (in_.remaining() > 0) {
      const std::string_view line = in_.restOfLine();
      if (std::all_of(line.begin(), line.end(), TextCursor::isBlank)) return;
    }
  }

  // Keeps a one-component point array as a field (and its file type in `*sample`, if asked).
  void keep(std::vector<ScalarField>* fields, std::string name, std::vector<float> values,
            SampleType type, SampleType* sample) {
    if (fields == nullptr) return;
    if (sample != nullptr && fields->empty()) *sample = type;
    fields->push_back({std::move(name), std::move(values)});
  }

  // The attribute arrays of a POINT_DATA or CELL_DATA section of `count` tuples, up to the next
  // section keyword. One-component arrays are kept in `fields` when it is given.
  void readAttributes(std::size_t count, std::vector<ScalarField>* fields,
                      SampleType* sample = nullptr) {
    while (!in_.atEnd()) {
      const std::size_t keywordOffset = in_.offset();
      const std::string keyword = asciiLower(in_.peekToken());
      if (keyword == "scalars") {
        in_.token();
        const std::string name = decodedName(in_.token());
        const LegacyType type = readType();
        long long components = 1;
        if (!in_.atLineEnd()) components = in_.integer("the number of components");
        if (components < 1 || components > 4) {
          in_.failAt(keywordOffset, "SCALARS '" + name + "' has " + std::to_string(components) +
                                        " components (1 to 4 allowed)");
        }
        in_.endLine("SCALARS");
        if (in_.acceptWord("LOOKUP_TABLE")) {
          in_.token();
          in_.endLine("LOOKUP_TABLE");
        }
        const std::size_t values = count * static_cast<std::size_t>(components);
        if (components == 1 && fields != nullptr && !type.bit) {
          keep(fields, name, readFloats(values, type, "SCALARS"), type.sample, sample);
        } else {
          skipValues(values, type, "SCALARS");
        }
      } else if (keyword == "color_scalars") {
        // VTK writes unsigned char scalars this way: bytes in binary files, bytes / 255 in ASCII.
        in_.token();
        const std::string name = decodedName(in_.token());
        const long long components = in_.integer("the number of color components");
        if (components < 1 || components > 4) in_.fail("COLOR_SCALARS needs 1 to 4 components");
        in_.endLine("COLOR_SCALARS");
        const LegacyType type{binary_ ? SampleType::U8 : SampleType::F32, false};
        const std::size_t values = count * static_cast<std::size_t>(components);
        if (components == 1 && fields != nullptr) {
          std::vector<float> colors = readFloats(values, type, "COLOR_SCALARS");
          if (!binary_) {
            for (float& c : colors) c = std::round(std::clamp(c, 0.0f, 1.0f) * 255.0f);
          }
          keep(fields, name, std::move(colors), SampleType::U8, sample);
        } else {
          skipValues(values, type, "COLOR_SCALARS");
        }
      } else if (keyword == "lookup_table") {
        in_.token();
        in_.token();
        const long long entries = readCount("LOOKUP_TABLE size");
        in_.endLine("LOOKUP_TABLE");
        const LegacyType type{binary_ ? SampleType::U8 : SampleType::F32, false};
        skipValues(static_cast<std::size_t>(entries) * 4, type, "LOOKUP_TABLE");
      } else if (keyword == "vectors" || keyword == "normals" || keyword == "tensors" ||
                 keyword == "tensors6") {
        in_.token();
        in_.token();
        const LegacyType type = readType();
        in_.endLine("the attribute type");
        const std::size_t perTuple = keyword == "tensors" ? 9 : keyword == "tensors6" ? 6 : 3;
        skipValues(count * perTuple, type, "the attribute data");
      } else if (keyword == "texture_coordinates") {
        in_.token();
        in_.token();
        const long long dimension = in_.integer("the texture dimension");
        if (dimension < 1 || dimension > 3) in_.fail("TEXTURE_COORDINATES needs dimension 1 to 3");
        const LegacyType type = readType();
        in_.endLine("TEXTURE_COORDINATES");
        skipValues(count * static_cast<std::size_t>(dimension), type, "TEXTURE_COORDINATES");
      } else if (keyword == "global_ids" || keyword == "pedigree_ids") {
        in_.token();
        in_.token();
        const LegacyType type = readType();
        in_.endLine("the id type");
        skipValues(count, type, "the ids");
      } else if (keyword == "field") {
        in_.token();
        readField(count, fields, sample);
      } else if (keyword == "metadata") {
        in_.token();
        skipMetadata();
      } else {
        return;  // the next section
      }
    }
  }

  // FIELD name n, then n arrays "name components tuples type" with their data. In a data section
  // (`tuples` > 0) one-component arrays of `tuples` tuples are kept in `fields`.
  void readField(std::size_t tuples, std::vector<ScalarField>* fields,
                 SampleType* sample = nullptr) {
    in_.token();
    const long long arrays = readCount("the FIELD array count");
    in_.endLine("FIELD");
    for (long long a = 0; a < arrays; ++a) {
      while (in_.acceptWord("METADATA")) skipMetadata();
      const std::size_t at = in_.offset();
      const std::string name = decodedName(in_.token());
      if (name.empty()) in_.fail("unexpected end of file in a FIELD");
      if (name == "NULL_ARRAY") continue;
      const long long components = readCount("the number of components");
      const long long count = readCount("the number of tuples");
      const LegacyType type = readType();
      in_.endLine("the FIELD array header");
      if (components == 0) in_.failAt(at, "FIELD array '" + name + "' has no components");
      const std::size_t values =
          static_cast<std::size_t>(components) * static_cast<std::size_t>(count);
      if (components == 1 && fields != nullptr && static_cast<std::size_t>(count) == tuples &&
          !type.bit) {
        keep(fields, name, readFloats(values, type, "FIELD array"), type.sample, sample);
      } else {
        skipValues(values, type, "FIELD array");
      }
    }
  }

  detail::FileBuffer buffer_;
  TextCursor in_;
  bool binary_ = false;
  std::size_t cellsOffset_ = 0;
};

}  // namespace

TetMesh readVtkLegacyMesh(const std::filesystem::path& path) {
  LegacyReader reader(path);
  const std::string type = reader.readHeader();
  if (type == "STRUCTURED_POINTS") {
    throw DataError(path.string() + ": holds a volume (STRUCTURED_POINTS), not a mesh");
  }
  if (type != "UNSTRUCTURED_GRID") {
    throw DataError(path.string() + ": DATASET " + type +
                    " is not supported (only UNSTRUCTURED_GRID meshes)");
  }
  return reader.readUnstructuredGrid();
}

Volume readVtkStructuredPoints(const std::filesystem::path& path) {
  LegacyReader reader(path);
  const std::string type = reader.readHeader();
  if (type != "STRUCTURED_POINTS") {
    throw DataError(path.string() + ": DATASET " + type +
                    " is not a volume (only STRUCTURED_POINTS)");
  }
  return reader.readStructuredPoints();
}

}  // namespace vf
