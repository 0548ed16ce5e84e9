// VTK XML files: .vtu (UnstructuredGrid) meshes and .vti (ImageData) volumes, read piece by piece
// and written with raw appended data. Their DataArrays decode in vtk_xml_codec.cpp (ascii, inline
// base64 or appended raw or base64 data, optionally zlib-compressed).
#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "datasets/cell_tetrahedralize.h"
#include "datasets/mesh_io.h"
#include "datasets/reader_support.h"
#include "datasets/volume_decode.h"
#include "datasets/volume_io.h"
#include "datasets/vtk_xml_codec.h"
#include "engine/atomic_file.h"
#include "engine/error.h"

namespace vf {
namespace {

using detail::DecodedArray;
using detail::decodeDataArray;
using detail::integerRange;
using detail::parseVtkXml;
using detail::toFloats;
using detail::toIntegers;
using detail::VtkXmlFile;

long long countAttribute(const VtkXmlFile& file, const pugi::xml_node& node, const char* name) {
  const pugi::xml_attribute attribute = node.attribute(name);
  if (!attribute) file.failAtNode(node, std::string("missing attribute ") + name);
  long long value = 0;
  const std::string_view text = attribute.value();
  if (!detail::TextCursor::parseNumber(text, value) || value < 0 ||
      value > std::numeric_limits<int32_t>::max()) {
    file.failAtNode(
        node, std::string(name) + " '" + std::string(text) + "' is not a count in [0, 2147483647]");
  }
  return value;
}

pugi::xml_node namedArray(const pugi::xml_node& parent, const char* name) {
  for (const pugi::xml_node& node : parent.children("DataArray")) {
    if (std::string_view(node.attribute("Name").as_string()) == name) return node;
  }
  return {};
}

// Per cell of a piece: 1 when its vtkGhostType cell data has the duplicate bit (the cell belongs
// to another piece and is there only as its neighbour); empty without that array.
std::vector<uint8_t> duplicateCells(const VtkXmlFile& file, const pugi::xml_node& piece,
                                    long long cells) {
  const pugi::xml_node node = namedArray(piece.child("CellData"), "vtkGhostType");
  if (!node) return {};
  const DecodedArray array = decodeDataArray(file, node, static_cast<std::size_t>(cells), 1);
  std::vector<uint8_t> flags = toIntegers<uint8_t>(file, node, array);
  for (uint8_t& f : flags) f = (f & detail::kVtkDuplicateCell) != 0 ? 1 : 0;
  return flags;
}

// Appends one piece's cells as tets (vertex ids offset by `base`), leaving out the cells flagged
// in `dropped` (empty: none).
void readCells(const VtkXmlFile& file, const pugi::xml_node& piece, long long points,
               long long cells, int32_t base, const std::vector<uint8_t>& dropped,
               std::vector<Tet>& tets) {
  const pugi::xml_node cellsNode = piece.child("Cells");
  if (!cellsNode) file.failAtNode(piece, "Piece has no <Cells>");
  const pugi::xml_node typesNode = namedArray(cellsNode, "types");
  const pugi::xml_node offsetsNode = namedArray(cellsNode, "offsets");
  const pugi::xml_node connectivityNode = namedArray(cellsNode, "connectivity");
  if (!typesNode || !offsetsNode || !connectivityNode) {
    file.failAtNode(cellsNode, "<Cells> needs DataArrays named connectivity, offsets and types");
  }
  const auto cellCount = static_cast<std::size_t>(cells);
  const DecodedArray typesArray = decodeDataArray(file, typesNode, cellCount, 1);
  const DecodedArray offsetsArray = decodeDataArray(file, offsetsNode, cellCount, 1);
  int64_t lastOffset = 0;
  if (cellCount > 0) integerRange(file, offsetsNode, offsetsArray, cellCount - 1, 1, &lastOffset);
  if (lastOffset < 0 || lastOffset > std::numeric_limits<int32_t>::max()) {
    file.failAtNode(offsetsNode, "DataArray 'offsets': last offset " + std::to_string(lastOffset) +
                                     " is not a valid connectivity size");
  }
  const auto connectivitySize = static_cast<std::size_t>(lastOffset);
  const DecodedArray connectivityArray =
      decodeDataArray(file, connectivityNode, connectivitySize, 1);

  // Meshes of tetrahedra only (as writeVtuMesh writes them) decode straight into the tets; the
  // check reads types and offsets in chunks rather than holding them all.
  bool allTets = detail::isIntegerSample(connectivityArray.type);
  constexpr std::size_t kChunk = 4096;
  std::array<int32_t, kChunk> typeChunk;
  std::array<int64_t, kChunk> offsetChunk;
  for (std::size_t c0 = 0; c0 < cellCount && allTets; c0 += kChunk) {
    const std::size_t n = std::min(kChunk, cellCount - c0);
    integerRange(file, typesNode, typesArray, c0, n, typeChunk.data());
    integerRange(file, offsetsNode, offsetsArray, c0, n, offsetChunk.data());
    for (std::size_t i = 0; i < n; ++i) {
      allTets = allTets && typeChunk[i] == detail::kVtkTetra &&
                offsetChunk[i] == 4 * static_cast<int64_t>(c0 + i + 1);
    }
  }
  if (allTets) {
    const std::size_t first = tets.size();
    tets.resize(first + cellCount);
    static_assert(sizeof(Tet) == 4 * sizeof(int32_t));  // decoded as one int32 array
    if (cellCount > 0) {
      detail::decodeIntegers(connectivityArray.data, 4 * cellCount, connectivityArray.type,
                             connectivityArray.bigEndian, tets[first].data());
    }
    for (std::size_t c = first; c < tets.size(); ++c) {
      for (int32_t& id : tets[c]) {
        if (id < 0 || id >= points) {
          file.failAtNode(connectivityNode, detail::pointIndexMessage(c - first, id, points));
        }
        id += base;
      }
    }
    if (!dropped.empty()) {
      std::size_t kept = first;
      for (std::size_t c = 0; c < cellCount; ++c) {
        if (!dropped[c]) tets[kept++] = tets[first + c];
      }
      tets.resize(kept);
    }
    return;
  }
  const std::vector<int32_t> types = toIntegers<int32_t>(file, typesNode, typesArray);
  const std::vector<int64_t> offsets = toIntegers<int64_t>(file, offsetsNode, offsetsArray);
  const std::vector<int32_t> connectivity =
      toIntegers<int32_t>(file, connectivityNode, connectivityArray);

  tets.reserve(tets.size() + cellCount);
  int64_t start = 0;
  for (std::size_t c = 0; c < cellCount; ++c) {
    const int64_t end = offsets[c];
    if (end < start || end > static_cast<int64_t>(connectivity.size())) {
      file.failAtNode(offsetsNode, "DataArray 'offsets': cell " + std::to_string(c) + " ends at " +
                                       std::to_string(end) + ", outside [" + std::to_string(start) +
                                       ", " + std::to_string(connectivity.size()) + "]");
    }
    const int needed = detail::tetrahedralizedPointCount(types[c]);
    if (needed == 0) {
      file.failAtNode(
          typesNode, "cell " + std::to_string(c) + ": " + detail::unsupportedCellMessage(types[c]));
    }
    if (end - start != needed) {
      file.failAtNode(offsetsNode, detail::cellPointCountMessage(c, types[c], end - start, needed));
    }
    int32_t ids[8];
    for (int i = 0; i < needed; ++i) {
      const int32_t id = connectivity[static_cast<std::size_t>(start + i)];
      if (id < 0 || id >= points) {
        file.failAtNode(connectivityNode, detail::pointIndexMessage(c, id, points));
      }
      ids[i] = id + base;
    }
    if (dropped.empty() || !dropped[c]) detail::appendCellTets(types[c], ids, tets);
    start = end;
  }
}

std::vector<glm::vec3> readPoints(const VtkXmlFile& file, const pugi::xml_node& piece,
                                  long long points) {
  const pugi::xml_node node = piece.child("Points").child("DataArray");
  if (!node) file.failAtNode(piece, "Piece has no <Points> DataArray");
  const DecodedArray array = decodeDataArray(file, node, static_cast<std::size_t>(points), 3);
  std::vector<glm::vec3> positions(static_cast<std::size_t>(points));
  static_assert(sizeof(glm::vec3) == 3 * sizeof(float));  // decoded as one float array
  if (!positions.empty()) {
    detail::decodeSamples(array.data, 3 * positions.size(), array.type, array.bigEndian,
                          &positions[0].x);
  }
  for (std::size_t p = 0; p < positions.size(); ++p) {
    const glm::vec3& v = positions[p];
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
      file.failAtNode(node, "point " + std::to_string(p) + " has a non-finite coordinate");
    }
  }
  return positions;
}

void writeAll(std::FILE* stream, const void* data, std::size_t size, bool& ok) {
  if (ok && size > 0) ok = std::fwrite(data, 1, size, stream) == size;
}

std::array<double, 3> tripleAttribute(const VtkXmlFile& file, const pugi::xml_node& node,
                                      const char* name, double fallback) {
  std::array<double, 3> result{fallback, fallback, fallback};
  const pugi::xml_attribute attribute = node.attribute(name);
  if (!attribute) return result;
  detail::TextCursor cursor(attribute.value(), file.name);
  for (double& v : result) {
    const std::string_view token = cursor.token();
    if (!detail::TextCursor::parseNumber(token, v) || !std::isfinite(v)) {
      file.failAtNode(node, std::string("attribute ") + name + " '" + attribute.value() +
                                "' needs three finite numbers");
    }
  }
  return result;
}

std::array<long long, 6> extentAttribute(const VtkXmlFile& file, const pugi::xml_node& node,
                                         const char* name) {
  std::array<long long, 6> extent{};
  const pugi::xml_attribute attribute = node.attribute(name);
  if (!attribute) file.failAtNode(node, std::string("missing attribute ") + name);
  detail::TextCursor cursor(attribute.value(), file.name);
  for (int i = 0; i < 6; ++i) {
    const std::string_view token = cursor.token();
    long long& v = extent[static_cast<std::size_t>(i)];
    if (!detail::TextCursor::parseNumber(token, v) || std::llabs(v) > (1LL << 30)) {
      file.failAtNode(node, std::string("attribute ") + name + " '" + attribute.value() +
                                "' needs six integers");
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    if (extent[2 * axis + 1] < extent[2 * axis]) {
      file.failAtNode(node, std::string("attribute ") + name + " '" + attribute.value() +
                                "' is empty on axis " + std::to_string(axis));
    }
  }
  return extent;
}

}  // namespace

namespace detail {

TetMesh readVtuFile(const std::filesystem::path& path, bool allowNoCells,
                    std::size_t* duplicateCellsLeftOut) {
  VtkXmlFile file(path);
  parseVtkXml(file, "UnstructuredGrid");
  const pugi::xml_node grid = file.root.child("UnstructuredGrid");
  if (!grid) file.failAtNode(file.root, "no <UnstructuredGrid> element");
  TetMesh mesh;
  bool first = true;
  for (const pugi::xml_node& piece : grid.children("Piece")) {
    const long long points = countAttribute(file, piece, "NumberOfPoints");
    const long long cells = countAttribute(file, piece, "NumberOfCells");
    if (static_cast<long long>(mesh.positions.size()) + points >
        std::numeric_limits<int32_t>::max()) {
      file.failAtNode(piece, "more than 2147483647 points in all pieces");
    }
    const auto base = static_cast<int32_t>(mesh.positions.size());
    std::vector<glm::vec3> positions = readPoints(file, piece, points);

    std::vector<ScalarField> fields;
    for (const pugi::xml_node& node : piece.child("PointData").children("DataArray")) {
      if (node.attribute("NumberOfComponents").as_llong(1) != 1) continue;
      DecodedArray array = decodeDataArray(file, node, static_cast<std::size_t>(points), 1);
      std::string name = array.name.empty() ? "scalar" : array.name;
      fields.push_back({std::move(name), toFloats(array)});
    }
    if (first) {
      mesh.fields = std::move(fields);
    } else {
      // Later pieces must carry the same fields; their values are appended.
      if (fields.size() != mesh.fields.size()) {
        file.failAtNode(piece, "Piece has " + std::to_string(fields.size()) +
                                   " point fields, the first piece has " +
                                   std::to_string(mesh.fields.size()));
      }
      for (std::size_t f = 0; f < fields.size(); ++f) {
        if (fields[f].name != mesh.fields[f].name) {
          file.failAtNode(piece, "Piece field '" + fields[f].name +
                                     "' where the first piece has '" + mesh.fields[f].name + "'");
        }
        auto& values = mesh.fields[f].values;
        values.insert(values.end(), fields[f].values.begin(), fields[f].values.end());
      }
    }
    const std::vector<uint8_t> dropped = duplicateCells(file, piece, cells);
    if (duplicateCellsLeftOut != nullptr) {
      *duplicateCellsLeftOut +=
          static_cast<std::size_t>(std::count(dropped.begin(), dropped.end(), 1));
    }
    readCells(file, piece, points, cells, base, dropped, mesh.tets);
    if (mesh.positions.empty()) {
      mesh.positions = std::move(positions);
    } else {
      mesh.positions.insert(mesh.positions.end(), positions.begin(), positions.end());
    }
    first = false;
  }
  if (mesh.tets.empty() && !allowNoCells) file.failAtNode(grid, "the file holds no cells");
  if (mesh.tets.size() > static_cast<std::size_t>(std::numeric_limits<int32_t>::max())) {
    file.failAtNode(grid, "more than 2147483647 tetrahedra");
  }
  return mesh;
}

}  // namespace detail

TetMesh readVtuMesh(const std::filesystem::path& path) {
  return detail::readVtuFile(path, false, nullptr);
}

void writeVtuMesh(const TetMesh& mesh, const std::filesystem::path& path,
                  std::span<const uint8_t> ghostTypes) {
  if (!ghostTypes.empty() && ghostTypes.size() != mesh.tets.size()) {
    throw std::logic_error("writeVtuMesh: one ghost type per tet");
  }
  for (const ScalarField& field : mesh.fields) {
    if (field.values.size() != mesh.positions.size()) {
      throw DataError(path.string() + ": field '" + field.name + "' has " +
                      std::to_string(field.values.size()) + " values for " +
                      std::to_string(mesh.positions.size()) + " vertices");
    }
  }
  static_assert(std::endian::native == std::endian::little,
                "writeVtuMesh writes native bytes and labels them LittleEndian");
  const std::size_t points = mesh.positions.size();
  const std::size_t cells = mesh.tets.size();
  const bool wideOffsets =
      cells * 4 > static_cast<std::size_t>(std::numeric_limits<int32_t>::max());
  const std::size_t offsetBytes = wideOffsets ? 8 : 4;

  // Appended blocks in order: fields, points, connectivity, offsets, types; each is a UInt64
  // byte count followed by the bytes.
  std::vector<std::size_t> blockSizes;
  for (std::size_t f = 0; f < mesh.fields.size(); ++f) blockSizes.push_back(points * sizeof(float));
  if (!ghostTypes.empty()) blockSizes.push_back(cells);
  blockSizes.push_back(points * 3 * sizeof(float));
  blockSizes.push_back(cells * 4 * sizeof(int32_t));
  blockSizes.push_back(cells * offsetBytes);
  blockSizes.push_back(cells);
  std::vector<std::size_t> blockOffsets;
  std::size_t offset = 0;
  for (const std::size_t size : blockSizes) {
    blockOffsets.push_back(offset);
    offset += 8 + size;
  }

  std::string xml;
  xml += "<?xml version=\"1.0\"?>\n";
  xml +=
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n";
  xml += "  <UnstructuredGrid>\n";
  xml += "    <Piece NumberOfPoints=\"" + std::to_string(points) + "\" NumberOfCells=\"" +
         std::to_string(cells) + "\">\n";
  std::size_t block = 0;
  xml += "      <PointData";
  if (!mesh.fields.empty())
    xml += " Scalars=\"" + detail::xmlEscaped(mesh.fields.front().name) + "\"";
  xml += ">\n";
  for (const ScalarField& field : mesh.fields) {
    xml += "        <DataArray type=\"Float32\" Name=\"" + detail::xmlEscaped(field.name) +
           "\" format=\"appended\" offset=\"" + std::to_string(blockOffsets[block++]) + "\"/>\n";
  }
  xml += "      </PointData>\n";
  if (!ghostTypes.empty()) {
    xml += "      <CellData>\n";
    xml += "        <DataArray type=\"UInt8\" Name=\"vtkGhostType\" format=\"appended\" offset=\"" +
           std::to_string(blockOffsets[block++]) + "\"/>\n";
    xml += "      </CellData>\n";
  }
  xml += "      <Points>\n";
  xml +=
      "        <DataArray type=\"Float32\" Name=\"Points\" NumberOfComponents=\"3\" "
      "format=\"appended\" offset=\"" +
      std::to_string(blockOffsets[block++]) + "\"/>\n";
  xml += "      </Points>\n";
  xml += "      <Cells>\n";
  xml += "        <DataArray type=\"Int32\" Name=\"connectivity\" format=\"appended\" offset=\"" +
         std::to_string(blockOffsets[block++]) + "\"/>\n";
  xml += std::string("        <DataArray type=\"") + (wideOffsets ? "Int64" : "Int32") +
         "\" Name=\"offsets\" format=\"appended\" offset=\"" +
         std::to_string(blockOffsets[block++]) + "\"/>\n";
  xml += "        <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"" +
         std::to_string(blockOffsets[block++]) + "\"/>\n";
  xml += "      </Cells>\n";
  xml += "    </Piece>\n";
  xml += "  </UnstructuredGrid>\n";
  xml += "  <AppendedData encoding=\"raw\">\n   _";

  AtomicFile target(path);
  std::FILE* stream = std::fopen(target.temporaryPath().c_str(), "wb");
  if (stream == nullptr) throw DataError(path.string() + ": cannot write: " + std::strerror(errno));
  bool ok = true;
  writeAll(stream, xml.data(), xml.size(), ok);
  block = 0;
  const auto writeHeader = [&]() {
    const std::uint64_t size = blockSizes[block++];
    writeAll(stream, &size, sizeof(size), ok);
  };
  for (const ScalarField& field : mesh.fields) {
    writeHeader();
    writeAll(stream, field.values.data(), field.values.size() * sizeof(float), ok);
  }
  if (!ghostTypes.empty()) {
    writeHeader();
    writeAll(stream, ghostTypes.data(), ghostTypes.size(), ok);
  }
  writeHeader();
  // glm::vec3 is three packed floats.
  static_assert(sizeof(glm::vec3) == 3 * sizeof(float));
  writeAll(stream, mesh.positions.data(), points * sizeof(glm::vec3), ok);
  writeHeader();
  static_assert(sizeof(Tet) == 4 * sizeof(int32_t));
  writeAll(stream, mesh.tets.data(), cells * sizeof(Tet), ok);
  writeHeader();
  constexpr std::size_t kChunk = 1 << 16;
  std::vector<unsigned char> chunk;
  for (std::size_t c = 0; c < cells; c += kChunk) {
    const std::size_t n = std::min(kChunk, cells - c);
    chunk.resize(n * offsetBytes);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint64_t end = 4 * (c + i + 1);
      if (wideOffsets) {
        std::memcpy(chunk.data() + 8 * i, &end, 8);
      } else {
        const auto narrow = static_cast<std::uint32_t>(end);
        std::memcpy(chunk.data() + 4 * i, &narrow, 4);
      }
    }
    writeAll(stream, chunk.data(), chunk.size(), ok);
  }
  writeHeader();
  chunk.assign(std::min(kChunk, cells), static_cast<unsigned char>(detail::kVtkTetra));
  for (std::size_t c = 0; c < cells; c += kChunk) {
    writeAll(stream, chunk.data(), std::min(kChunk, cells - c), ok);
  }
  const std::string tail = "\n  </AppendedData>\n</VTKFile>\n";
  writeAll(stream, tail.data(), tail.size(), ok);
  const bool closed = std::fclose(stream) == 0;
  if (!ok || !closed) throw DataError(path.string() + ": cannot write: " + std::strerror(errno));
  target.commit();
}

namespace {

// An ImageData's grid, as its attributes give it.
struct VtiGrid {
  pugi::xml_node image;
  std::array<long long, 6> whole{};
  std::array<long long, 3> dims{};
  Volume geometry;  // dims, spacing, origin; no voxels
  std::size_t voxelCount = 0;
};

VtiGrid vtiGrid(const VtkXmlFile& file) {
  VtiGrid grid;
  const pugi::xml_node image = file.root.child("ImageData");
  if (!image) file.failAtNode(file.root, "no <ImageData> element");
  const std::array<long long, 6> whole = extentAttribute(file, image, "WholeExtent");
  const std::array<double, 3> origin = tripleAttribute(file, image, "Origin", 0.0);
  const std::array<double, 3> spacing = tripleAttribute(file, image, "Spacing", 1.0);
  if (const pugi::xml_attribute direction = image.attribute("Direction")) {
    detail::TextCursor cursor(direction.value(), file.name);
    for (int i = 0; i < 9; ++i) {
      double v = 0.0;
      if (!detail::TextCursor::parseNumber(cursor.token(), v) || v != (i % 4 == 0 ? 1.0 : 0.0)) {
        file.failAtNode(image,
                        std::string("Direction '") + direction.value() +
                            "' is not the identity (only axis-aligned volumes are supported)");
      }
    }
  }
  std::array<long long, 3> dims{};
  for (int axis = 0; axis < 3; ++axis) dims[axis] = whole[2 * axis + 1] - whole[2 * axis] + 1;
  const long long line =
      file.lineAt(static_cast<std::size_t>(std::max<std::ptrdiff_t>(image.offset_debug(), 0)));
  grid.image = image;
  grid.whole = whole;
  grid.dims = dims;
  grid.voxelCount = detail::checkedVoxelCount(dims, sizeof(float), file.name, line);
  Volume& volume = grid.geometry;
  volume.dims = {static_cast<int>(dims[0]), static_cast<int>(dims[1]), static_cast<int>(dims[2])};
  volume.spacing = {spacing[0], spacing[1], spacing[2]};
  volume.origin = {origin[0] + static_cast<double>(whole[0]) * spacing[0],
                   origin[1] + static_cast<double>(whole[2]) * spacing[1],
                   origin[2] + static_cast<double>(whole[4]) * spacing[2]};
  return grid;
}

// The piece's array of the volume: the one PointData names as Scalars, else its first array of
// one component.
pugi::xml_node chosenPointArray(const VtkXmlFile& file, const pugi::xml_node& piece) {
  const pugi::xml_node pointData = piece.child("PointData");
  const std::string wanted = pointData.attribute("Scalars").as_string();
  pugi::xml_node chosen;
  for (const pugi::xml_node& node : pointData.children("DataArray")) {
    const bool named = !wanted.empty() && wanted == node.attribute("Name").as_string();
    if (named || (!chosen && node.attribute("NumberOfComponents").as_llong(1) == 1)) chosen = node;
    if (named) break;
  }
  if (!chosen) file.failAtNode(piece, "Piece has no one-component PointData array");
  return chosen;
}

}  // namespace

Volume readVtiVolume(const std::filesystem::path& path) {
  VtkXmlFile file(path);
  parseVtkXml(file, "ImageData");
  const VtiGrid grid = vtiGrid(file);
  const pugi::xml_node image = grid.image;
  const std::array<long long, 6>& whole = grid.whole;
  const std::array<long long, 3>& dims = grid.dims;
  const std::size_t voxelCount = grid.voxelCount;

  // Decode every piece before allocating the volume, so its size is backed by real data.
  struct PieceData {
    std::array<long long, 6> extent;
    DecodedArray array;
  };
  std::vector<PieceData> pieces;
  std::size_t covered = 0;
  std::string fieldName;
  for (const pugi::xml_node& piece : image.children("Piece")) {
    const std::array<long long, 6> extent = extentAttribute(file, piece, "Extent");
    std::size_t count = 1;
    for (int axis = 0; axis < 3; ++axis) {
      if (extent[2 * axis] < whole[2 * axis] || extent[2 * axis + 1] > whole[2 * axis + 1]) {
        file.failAtNode(piece, "Piece Extent lies outside the WholeExtent");
      }
      count *= static_cast<std::size_t>(extent[2 * axis + 1] - extent[2 * axis] + 1);
    }
    PieceData data{extent, decodeDataArray(file, chosenPointArray(file, piece), count, 1)};
    if (fieldName.empty()) fieldName = data.array.name;
    covered += count;
    if (covered > voxelCount)
      file.failAtNode(piece, "Pieces hold more points than the WholeExtent");
    pieces.push_back(std::move(data));
  }
  if (covered != voxelCount) {
    file.failAtNode(image, "Pieces hold " + std::to_string(covered) + " points, the WholeExtent " +
                               std::to_string(voxelCount));
  }

  Volume volume = grid.geometry;
  volume.fieldName = fieldName.empty() ? "scalars" : fieldName;
  volume.sourceType = detail::closestScalarType(pieces.front().array.declaredType);
  volume.voxels.resize(voxelCount);
  for (const PieceData& piece : pieces) {
    const std::vector<float> values = toFloats(piece.array);
    const long long nx = piece.extent[1] - piece.extent[0] + 1;
    const long long ny = piece.extent[3] - piece.extent[2] + 1;
    const long long nz = piece.extent[5] - piece.extent[4] + 1;
    std::size_t source = 0;
    for (long long k = 0; k < nz; ++k) {
      for (long long j = 0; j < ny; ++j) {
        const auto x = static_cast<std::size_t>(piece.extent[0] - whole[0]);
        const auto y = static_cast<std::size_t>(piece.extent[2] - whole[2] + j);
        const auto z = static_cast<std::size_t>(piece.extent[4] - whole[4] + k);
        const std::size_t target =
            x + static_cast<std::size_t>(dims[0]) * (y + static_cast<std::size_t>(dims[1]) * z);
        std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(source), nx,
                    volume.voxels.begin() + static_cast<std::ptrdiff_t>(target));
        source += static_cast<std::size_t>(nx);
      }
    }
  }
  return volume;
}

namespace detail {

std::optional<RawSampleRun> vtiSampleRun(const std::filesystem::path& path) {
  // The XML up to the appended data's '_' marker, read in growing pieces.
  const std::uintmax_t size = fileSizeOrThrow(path);
  std::size_t want = std::size_t{1} << 20;
  while (true) {
    const auto n = static_cast<std::size_t>(std::min<std::uintmax_t>(size, want));
    VtkXmlFile head(path, n);
    const std::string_view text = head.buffer.text();
    const std::size_t tag = text.find("<AppendedData");
    const std::size_t tagEnd = tag == std::string_view::npos ? tag : text.find('>', tag);
    std::size_t marker = tagEnd == std::string_view::npos ? tagEnd : tagEnd + 1;
    while (marker < text.size() && TextCursor::isSpace(text[marker])) ++marker;
    if (n < size && marker >= text.size()) {
      want *= 4;
      continue;
    }
    if (tag == std::string_view::npos) return std::nullopt;  // no appended data
    parseVtkXml(head, "ImageData");
    const VtiGrid grid = vtiGrid(head);
    const auto pieces = grid.image.children("Piece");
    if (std::distance(pieces.begin(), pieces.end()) != 1) return std::nullopt;
    const pugi::xml_node piece = *pieces.begin();
    const std::array<long long, 6> extent = extentAttribute(head, piece, "Extent");
    if (extent != grid.whole) return std::nullopt;
    const pugi::xml_node array = chosenPointArray(head, piece);
    const std::optional<SampleType> type = sampleTypeOf(array.attribute("type").as_string());
    if (std::string_view(array.attribute("format").as_string()) != "appended" ||
        !head.hasAppended || head.appendedBase64 || head.zlib || !type ||
        array.attribute("NumberOfComponents").as_llong(1) != 1) {
      return std::nullopt;
    }
    const long long offset = array.attribute("offset").as_llong(-1);
    if (offset < 0) return std::nullopt;
    // The block: its byte count (UInt32 or UInt64), then the samples.
    const std::uintmax_t block = head.appendedBegin + static_cast<std::uintmax_t>(offset);
    const std::size_t headerBytes = head.headerUInt64 ? 8 : 4;
    const std::uintmax_t dataBytes = grid.voxelCount * sampleBytes(*type);
    if (block + headerBytes + dataBytes > size) return std::nullopt;  // readVolume says why
    const std::vector<unsigned char> count = readFileRange(path, block, headerBytes);
    std::uint64_t stored = 0;
    decodeIntegers(count.data(), 1, head.headerUInt64 ? SampleType::U64 : SampleType::U32,
                   head.bigEndian, &stored);
    if (stored != dataBytes) return std::nullopt;
    RawSampleRun run;
    run.geometry = grid.geometry;
    const std::string name = array.attribute("Name").as_string();
    run.geometry.fieldName = name.empty() ? "scalars" : name;
    run.geometry.sourceType = closestScalarType(*type);
    run.file = path;
    run.offset = block + headerBytes;
    run.type = *type;
    run.bigEndian = head.bigEndian;
    return run;
  }
}

}  // namespace detail

}  // namespace vf
