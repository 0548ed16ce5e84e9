// ParaView's partitioned unstructured grids (.pvtu): the XML index, its pieces (each a .vtu read
// by vtk_xml.cpp, ghost cells left out), pieces joined into one mesh, the seams where pieces meet,
// and the spatially cut writer.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "datasets/mesh_io.h"
#include "datasets/vtk_xml_codec.h"
#include "engine/atomic_file.h"
#include "engine/error.h"

namespace vf {
namespace {

using detail::VtkXmlFile;

// The exact bits of a point's position.
struct PointKey {
  std::array<uint32_t, 3> position;
  bool operator==(const PointKey& o) const { return position == o.position; }
};

struct PointKeyHash {
  std::size_t operator()(const PointKey& k) const {
    std::uint64_t h = 1469598103934665603ull;
    for (const uint32_t v : k.position) h = (h ^ v) * 1099511628211ull;
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

PointKey keyOf(const glm::vec3& p) {
  PointKey k{};
  std::memcpy(k.position.data(), &p.x, sizeof(k.position));
  return k;
}

glm::dvec3 tetCentroid(const TetMesh& mesh, const Tet& t) {
  glm::dvec3 c(0.0);
  for (const int32_t v : t) c += glm::dvec3(mesh.positions[static_cast<std::size_t>(v)]);
  return 0.25 * c;
}

// Splits cells [begin, end) of `order` into `pieces` parts of about equal counts by recursive
// bisection of their centroids along the longest axis; part k starts at starts[k].
void bisect(const std::vector<glm::dvec3>& centroids, std::vector<int32_t>& order,
            std::size_t begin, std::size_t end, int firstPiece, int pieces,
            std::vector<std::size_t>& starts) {
  starts[static_cast<std::size_t>(firstPiece)] = begin;
  if (pieces <= 1 || end - begin < 2) {
    for (int k = 1; k < pieces; ++k) starts[static_cast<std::size_t>(firstPiece + k)] = end;
    return;
  }
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
  for (std::size_t i = begin; i < end; ++i) {
    lo = glm::min(lo, centroids[static_cast<std::size_t>(order[i])]);
    hi = glm::max(hi, centroids[static_cast<std::size_t>(order[i])]);
  }
  const glm::dvec3 extent = hi - lo;
  const int axis =
      extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
  const int lowPieces = pieces / 2;
  const std::size_t mid = begin + (end - begin) * static_cast<std::size_t>(lowPieces) /
                                      static_cast<std::size_t>(pieces);
  std::nth_element(order.begin() + static_cast<std::ptrdiff_t>(begin),
                   order.begin() + static_cast<std::ptrdiff_t>(mid),
                   order.begin() + static_cast<std::ptrdiff_t>(end), [&](int32_t a, int32_t b) {
                     const double ca = centroids[static_cast<std::size_t>(a)][axis];
                     const double cb = centroids[static_cast<std::size_t>(b)][axis];
                     return ca < cb || (ca == cb && a < b);
                   });
  bisect(centroids, order, begin, mid, firstPiece, lowPieces, starts);
  bisect(centroids, order, mid, end, firstPiece + lowPieces, pieces - lowPieces, starts);
}

// The tets `cells` of `mesh` with the vertices they use (in ascending id) and their values.
TetMesh subMesh(const TetMesh& mesh, const std::vector<int32_t>& cells) {
  std::vector<int32_t> remap(mesh.positions.size(), -1);
  for (const int32_t c : cells) {
    for (const int32_t v : mesh.tets[static_cast<std::size_t>(c)]) {
      remap[static_cast<std::size_t>(v)] = 0;
    }
  }
  TetMesh part;
  for (const ScalarField& f : mesh.fields) part.fields.push_back({f.name, {}});
  for (std::size_t v = 0; v < remap.size(); ++v) {
    if (remap[v] < 0) continue;
    remap[v] = static_cast<int32_t>(part.positions.size());
    part.positions.push_back(mesh.positions[v]);
    for (std::size_t f = 0; f < mesh.fields.size(); ++f) {
      part.fields[f].values.push_back(mesh.fields[f].values[v]);
    }
  }
  for (const int32_t c : cells) {
    Tet t = mesh.tets[static_cast<std::size_t>(c)];
    for (int32_t& v : t) v = remap[static_cast<std::size_t>(v)];
    part.tets.push_back(t);
  }
  return part;
}

// A triangle's vertex positions, sorted, as exact bits: equal for the same face in two pieces.
using FaceKey = std::array<uint32_t, 9>;

struct FaceKeyHash {
  std::size_t operator()(const FaceKey& k) const {
    std::uint64_t h = 1469598103934665603ull;
    for (const uint32_t v : k) h = (h ^ v) * 1099511628211ull;
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

}  // namespace

PvtuIndex readPvtuIndex(const std::filesystem::path& path) {
  VtkXmlFile file(path);
  detail::parseVtkXml(file, "PUnstructuredGrid");
  const pugi::xml_node grid = file.root.child("PUnstructuredGrid");
  if (!grid) file.failAtNode(file.root, "no <PUnstructuredGrid> element");
  PvtuIndex index;
  index.path = path;
  if (const pugi::xml_attribute ghost = grid.attribute("GhostLevel")) {
    long long level = 0;
    if (!detail::TextCursor::parseNumber(ghost.value(), level) || level < 0 || level > 1000) {
      file.failAtNode(
          grid, std::string("GhostLevel '") + ghost.value() + "' is not a count in [0, 1000]");
    }
    index.ghostLevel = static_cast<int>(level);
  }
  if (!grid.child("PPoints").child("PDataArray")) {
    file.failAtNode(grid, "no <PPoints> with a <PDataArray> (the points' header)");
  }
  for (const pugi::xml_node& array : grid.child("PPointData").children("PDataArray")) {
    if (array.attribute("NumberOfComponents").as_llong(1) != 1) continue;
    const std::string name = array.attribute("Name").as_string();
    index.pointFields.push_back(name.empty() ? "scalar" : name);
  }
  const std::filesystem::path folder = path.parent_path();
  for (const pugi::xml_node& piece : grid.children("Piece")) {
    const std::string source = piece.attribute("Source").as_string();
    if (source.empty()) file.failAtNode(piece, "<Piece> without a Source file");
    const std::filesystem::path sourcePath(source);
    index.pieces.push_back(sourcePath.is_absolute() ? sourcePath : folder / sourcePath);
  }
  if (index.pieces.empty()) file.failAtNode(grid, "no <Piece Source=...> elements");
  return index;
}

TetMesh readPvtuPiece(const PvtuIndex& index, std::size_t piece,
                      std::size_t* duplicateCellsLeftOut) {
  const std::filesystem::path& path = index.pieces.at(piece);
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    throw DataError(path.string() + ": cannot open piece " + std::to_string(piece) + " of " +
                    index.path.string() + " (no such file)");
  }
  TetMesh mesh = detail::readVtuFile(path, true, duplicateCellsLeftOut);
  for (const std::string& name : index.pointFields) {
    const bool found = std::any_of(mesh.fields.begin(), mesh.fields.end(),
                                   [&](const ScalarField& f) { return f.name == name; });
    if (!found) {
      throw DataError(path.string() + ": piece " + std::to_string(piece) + " of " +
                      index.path.string() + " has no point field '" + name +
                      "', which the index declares");
    }
  }
  return mesh;
}

TetMesh joinPieces(std::vector<TetMesh> pieces) {
  TetMesh joined;
  bool first = true;
  std::unordered_map<PointKey, int32_t, PointKeyHash> taken;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    TetMesh& piece = pieces[p];
    if (first) {
      for (const ScalarField& f : piece.fields) joined.fields.push_back({f.name, {}});
      first = false;
    } else {
      bool same = piece.fields.size() == joined.fields.size();
      for (std::size_t f = 0; same && f < piece.fields.size(); ++f) {
        same = piece.fields[f].name == joined.fields[f].name;
      }
      if (!same) {
        throw DataError("piece " + std::to_string(p) +
                        " has other point fields than piece 0 (every piece needs the same)");
      }
    }
    std::vector<int32_t> remap(piece.positions.size());
    for (std::size_t v = 0; v < piece.positions.size(); ++v) {
      const auto [at, inserted] = taken.try_emplace(keyOf(piece.positions[v]),
                                                    static_cast<int32_t>(joined.positions.size()));
      bool merge = !inserted;
      for (std::size_t f = 0; merge && f < piece.fields.size(); ++f) {
        const float a = piece.fields[f].values[v];
        const float b = joined.fields[f].values[static_cast<std::size_t>(at->second)];
        merge = std::memcmp(&a, &b, sizeof a) == 0;
      }
      if (merge) {
        remap[v] = at->second;
        continue;
      }
      if (joined.positions.size() >=
          static_cast<std::size_t>(std::numeric_limits<int32_t>::max())) {
        throw DataError("more than 2147483647 points in all pieces");
      }
      remap[v] = static_cast<int32_t>(joined.positions.size());
      joined.positions.push_back(piece.positions[v]);
      for (std::size_t f = 0; f < piece.fields.size(); ++f) {
        joined.fields[f].values.push_back(piece.fields[f].values[v]);
      }
    }
    for (Tet t : piece.tets) {
      for (int32_t& v : t) v = remap[static_cast<std::size_t>(v)];
      joined.tets.push_back(t);
    }
    piece = TetMesh();
  }
  return joined;
}

TetMesh readPvtuMesh(const std::filesystem::path& path) {
  const PvtuIndex index = readPvtuIndex(path);
  std::vector<TetMesh> pieces;
  for (std::size_t p = 0; p < index.pieces.size(); ++p) pieces.push_back(readPvtuPiece(index, p));
  TetMesh mesh = joinPieces(std::move(pieces));
  if (mesh.tets.empty()) throw DataError(path.string() + ": no piece holds a cell");
  return mesh;
}

PieceSeams findPieceSeams(const std::vector<TetMesh>& pieces) {
  struct OpenFace {
    std::size_t piece;
    glm::dvec3 centroid;
  };
  PieceSeams seams;
  std::vector<OpenFace> unmatched;
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
  std::vector<std::pair<FaceKey, OpenFace>> boundary;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    const TetMesh& piece = pieces[p];
    if (piece.tets.empty()) continue;
    const Bounds3 pieceBounds = meshBounds(piece);
    lo = glm::min(lo, pieceBounds.lo);
    hi = glm::max(hi, pieceBounds.hi);
    const MeshTopology topology = buildTopology(piece);
    for (std::size_t f = 0; f < topology.faces.size(); ++f) {
      if (topology.faceCells[f][1] >= 0) continue;
      std::array<PointKey, 3> corners;
      glm::dvec3 centroid(0.0);
      for (int k = 0; k < 3; ++k) {
        const glm::vec3& q = piece.positions[static_cast<std::size_t>(topology.faces[f][k])];
        corners[static_cast<std::size_t>(k)] = keyOf(q);
        centroid += glm::dvec3(q) / 3.0;
      }
      std::sort(corners.begin(), corners.end(),
                [](const PointKey& a, const PointKey& b) { return a.position < b.position; });
      FaceKey key{};
      for (int k = 0; k < 3; ++k) {
        std::copy(corners[static_cast<std::size_t>(k)].position.begin(),
                  corners[static_cast<std::size_t>(k)].position.end(), key.begin() + 3 * k);
      }
      boundary.push_back({key, OpenFace{p, centroid}});
    }
  }
  // Exact matches between two pieces are shared faces; the rest are the mesh's boundary or cracks.
  std::unordered_map<FaceKey, int, FaceKeyHash> uses;
  for (const auto& face : boundary) ++uses[face.first];
  std::unordered_map<FaceKey, std::size_t, FaceKeyHash> firstPiece;
  for (const auto& face : boundary) {
    if (uses[face.first] > 1) {
      const auto [at, inserted] = firstPiece.try_emplace(face.first, face.second.piece);
      if (!inserted && at->second != face.second.piece) ++seams.sharedFaces;
    } else {
      unmatched.push_back(face.second);
    }
  }
  const double tolerance = 1e-6 * std::max(glm::length(hi - lo), 1e-30);
  // Unmatched faces of different pieces whose centroids lie within the tolerance: a grid of cells
  // of that size, each face compared with the faces of its cell's 27 neighbours.
  std::unordered_map<std::int64_t, std::vector<std::size_t>> grid;
  auto cellKey = [&](const glm::ivec3& c) {
    return (static_cast<std::int64_t>(c.x) * 73856093) ^
           (static_cast<std::int64_t>(c.y) * 19349663) ^
           (static_cast<std::int64_t>(c.z) * 83492791);
  };
  auto cellOf = [&](const glm::dvec3& p) { return glm::ivec3(glm::floor((p - lo) / tolerance)); };
  for (std::size_t i = 0; i < unmatched.size(); ++i) {
    grid[cellKey(cellOf(unmatched[i].centroid))].push_back(i);
  }
  std::map<std::pair<std::size_t, std::size_t>, std::size_t> cracked;
  for (std::size_t i = 0; i < unmatched.size(); ++i) {
    const glm::ivec3 c = cellOf(unmatched[i].centroid);
    bool found = false;
    for (int dz = -1; dz <= 1 && !found; ++dz) {
      for (int dy = -1; dy <= 1 && !found; ++dy) {
        for (int dx = -1; dx <= 1 && !found; ++dx) {
          const auto at = grid.find(cellKey(c + glm::ivec3(dx, dy, dz)));
          if (at == grid.end()) continue;
          for (const std::size_t j : at->second) {
            if (unmatched[j].piece <= unmatched[i].piece) continue;
            if (glm::length(unmatched[j].centroid - unmatched[i].centroid) <= tolerance) {
              ++cracked[{unmatched[i].piece, unmatched[j].piece}];
              found = true;
              break;
            }
          }
        }
      }
    }
  }
  for (const auto& [pair, faces] : cracked) {
    seams.cracks.push_back({pair.first, pair.second, faces});
  }
  return seams;
}

void writePvtuMesh(const TetMesh& mesh, const std::filesystem::path& path,
                   const PvtuWriteOptions& options) {
  if (options.pieces < 1) throw UsageError("--pieces must be at least 1");
  if (mesh.tets.empty()) throw DataError(path.string() + ": the mesh has no tetrahedra");
  const std::size_t pieceCount = static_cast<std::size_t>(options.pieces);
  std::vector<glm::dvec3> centroids;
  centroids.reserve(mesh.tets.size());
  for (const Tet& t : mesh.tets) centroids.push_back(tetCentroid(mesh, t));
  std::vector<int32_t> order(mesh.tets.size());
  std::iota(order.begin(), order.end(), 0);
  std::vector<std::size_t> starts(pieceCount + 1, 0);
  bisect(centroids, order, 0, order.size(), 0, options.pieces, starts);
  starts[pieceCount] = order.size();
  std::vector<int32_t> pieceOf(mesh.tets.size(), 0);
  for (std::size_t k = 0; k < pieceCount; ++k) {
    for (std::size_t i = starts[k]; i < starts[k + 1]; ++i) {
      pieceOf[static_cast<std::size_t>(order[i])] = static_cast<int32_t>(k);
    }
  }

  const std::string stem = path.stem().string();
  const std::filesystem::path folder = path.parent_path() / stem;
  std::error_code error;
  std::filesystem::create_directories(folder, error);
  if (error)
    throw DataError(folder.string() + ": cannot create the pieces' folder (" + error.message() +
                    ")");
  std::string pieceLines;
  std::vector<uint8_t> usedHere;
  for (std::size_t k = 0; k < pieceCount; ++k) {
    std::vector<int32_t> cells;
    for (std::size_t c = 0; c < mesh.tets.size(); ++c) {
      if (pieceOf[c] == static_cast<int32_t>(k)) cells.push_back(static_cast<int32_t>(c));
    }
    std::vector<uint8_t> ghost(cells.size(), 0);
    if (options.ghostLayer) {
      usedHere.assign(mesh.positions.size(), 0);
      for (const int32_t c : cells) {
        for (const int32_t v : mesh.tets[static_cast<std::size_t>(c)])
          usedHere[static_cast<std::size_t>(v)] = 1;
      }
      for (std::size_t c = 0; c < mesh.tets.size(); ++c) {
        if (pieceOf[c] == static_cast<int32_t>(k)) continue;
        const Tet& t = mesh.tets[c];
        if (usedHere[static_cast<std::size_t>(t[0])] || usedHere[static_cast<std::size_t>(t[1])] ||
            usedHere[static_cast<std::size_t>(t[2])] || usedHere[static_cast<std::size_t>(t[3])]) {
          cells.push_back(static_cast<int32_t>(c));
          ghost.push_back(static_cast<uint8_t>(detail::kVtkDuplicateCell));
        }
      }
    }
    const std::string name = stem + "_" + std::to_string(k) + ".vtu";
    writeVtuMesh(subMesh(mesh, cells), folder / name,
                 options.ghostLayer ? std::span<const uint8_t>(ghost) : std::span<const uint8_t>());
    pieceLines += "    <Piece Source=\"" + detail::xmlEscaped(stem + "/" + name) + "\"/>\n";
  }

  std::string xml = "<?xml version=\"1.0\"?>\n";
  xml +=
      "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n";
  xml +=
      "  <PUnstructuredGrid GhostLevel=\"" + std::to_string(options.ghostLayer ? 1 : 0) + "\">\n";
  xml += "    <PPointData";
  if (!mesh.fields.empty())
    xml += " Scalars=\"" + detail::xmlEscaped(mesh.fields.front().name) + "\"";
  xml += ">\n";
  for (const ScalarField& f : mesh.fields) {
    xml += "      <PDataArray type=\"Float32\" Name=\"" + detail::xmlEscaped(f.name) + "\"/>\n";
  }
  xml += "    </PPointData>\n";
  if (options.ghostLayer) {
    xml +=
        "    <PCellData>\n      <PDataArray type=\"UInt8\" Name=\"vtkGhostType\"/>\n    "
        "</PCellData>\n";
  }
  xml +=
      "    <PPoints>\n      <PDataArray type=\"Float32\" Name=\"Points\" "
      "NumberOfComponents=\"3\"/>\n";
  xml += "    </PPoints>\n";
  xml += "    <PCells>\n";
  xml += "      <PDataArray type=\"Int32\" Name=\"connectivity\"/>\n";
  xml += "      <PDataArray type=\"Int32\" Name=\"offsets\"/>\n";
  xml += "      <PDataArray type=\"UInt8\" Name=\"types\"/>\n";
  xml += "    </PCells>\n";
  xml += pieceLines;
  xml += "  </PUnstructuredGrid>\n</VTKFile>\n";
  writeFileAtomically(path, xml);
}

}  // namespace vf
