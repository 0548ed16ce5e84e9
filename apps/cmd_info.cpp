// `volflow info FILE | --builtin [--json]`: what a mesh or volume holds and what it costs.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "datasets/volume_io.h"
#include "engine/ascii_case.h"
#include "engine/error.h"
#include "engine/mesh.h"
#include "engine/mesh_quality.h"
#include "engine/stats.h"
#include "engine/volume.h"

namespace vf::app {
namespace {

using Json = nlohmann::ordered_json;

struct InfoOptions {
  std::string file;
  bool builtin = false;
  bool json = false;
  std::string field;
  std::string qFile;
};

Json vec3(const glm::dvec3& v) {
  return Json::array({v.x, v.y, v.z});
}

std::string formatBytes(std::size_t bytes) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << static_cast<double>(bytes) / (1024.0 * 1024.0)
      << " MiB";
  return out.str();
}

// The defects found, in the words of the text output; empty for a clean mesh.
Json defectNames(const MeshQuality& q) {
  Json names = Json::array();
  const std::pair<std::size_t, const char*> counts[] = {
      {q.zeroVolumeTets, "zero-volume tets"},
      {q.repeatedIndexTets, "repeated vertex indices"},
      {q.degenerateTets, "degenerate tets"},
      {q.sliverTets, "slivers"},
      {q.duplicatedVertices, "duplicated vertices"},
      {q.nonManifoldFaces, "non-manifold faces"},
      {q.nonConformingFaces, "non-conforming faces"},
      {q.foldedFaces, "folded faces"}};
  for (const auto& [n, name] : counts) {
    if (n > 0) names.push_back(name);
  }
  if (q.overlapVolume > q.overlapTolerance) names.push_back("overlapping cells");
  if (q.positiveTets > 0 && q.negativeTets > 0) names.push_back("mixed orientation");
  return names;
}

Json meshInfo(const TetMesh& mesh, const std::string& name, double readSeconds) {
  const Stopwatch build;
  const MeshTopology topo = buildTopology(mesh);
  const double buildSeconds = build.seconds();
  Json j;
  j["file"] = name;
  j["kind"] = "tetrahedral mesh";
  j["vertices"] = mesh.vertexCount();
  j["tets"] = mesh.tetCount();
  glm::dvec3 lo(0.0), hi(0.0);
  if (!mesh.positions.empty()) {
    lo = hi = glm::dvec3(mesh.positions.front());
    for (const auto& p : mesh.positions) {
      lo = glm::min(lo, glm::dvec3(p));
      hi = glm::max(hi, glm::dvec3(p));
    }
  }
  j["bounds"] = {{"lo", vec3(lo)}, {"hi", vec3(hi)}};
  Json fields = Json::array();
  for (const auto& f : mesh.fields) {
    Json entry{{"name", f.name}};
    if (!f.values.empty()) {
      const auto [flo, fhi] = std::minmax_element(f.values.begin(), f.values.end());
      entry["min"] = *flo;
      entry["max"] = *fhi;
    }
    fields.push_back(entry);
  }
  j["fields"] = fields;
  j["faces"] = topo.faces.size();
  j["boundary_faces"] = topo.boundaryFaceCount;
  j["non_manifold_faces"] = topo.nonManifoldFaceCount;
  const Stopwatch analysis;
  const MeshQualityOptions qo;
  const MeshQuality q = analyzeMeshQuality(mesh, topo, qo);
  const double qualitySeconds = analysis.seconds();
  j["orientation"] = {
      {"positive", q.positiveTets}, {"negative", q.negativeTets}, {"degenerate", q.degenerateTets}};
  j["sum_abs_volume"] = q.sumAbsVolume;
  j["quality"] = {
      {"zero_volume_tets", q.zeroVolumeTets},
      {"zero_volume_rel", qo.zeroVolumeRel},
      {"repeated_index_tets", q.repeatedIndexTets},
      {"sliver_tets", q.sliverTets},
      {"sliver_radius_ratio", qo.sliverRadiusRatio},
      {"min_radius_ratio", q.minRadiusRatio},
      {"duplicated_vertices", q.duplicatedVertices},
      {"unused_vertices", q.unusedVertices},
      {"folded_faces", q.foldedFaces},
      {"non_conforming_faces", q.nonConformingFaces},
      {"non_conforming_area", q.nonConformingArea},
      {"overlap_volume", q.overlapVolume},
      {"overlap_tolerance", q.overlapTolerance},
      {"overlap_lattice",
       {{"rays", q.latticeRays}, {"spacing", q.latticeSpacing}, {"volume", q.latticeVolume}}},
      {"defects", defectNames(q)}};
  const std::size_t total = mesh.bytes() + topo.bytes();
  j["memory_bytes"] = {
      {"mesh", mesh.bytes()},
      {"topology", topo.bytes()},
      {"total", total},
      {"per_tet", mesh.tetCount() > 0 ? static_cast<double>(total) / mesh.tetCount() : 0.0}};
  j["read_seconds"] = readSeconds;
  j["build_seconds"] = buildSeconds;
  j["quality_seconds"] = qualitySeconds;
  return j;
}

Json volumeInfo(const Volume& v, const std::string& name, double readSeconds) {
  Json j;
  j["file"] = name;
  j["kind"] = "rectilinear volume";
  j["dims"] = Json::array({v.dims.x, v.dims.y, v.dims.z});
  j["voxels"] = v.voxelCount();
  j["spacing"] = vec3(v.spacing);
  j["origin"] = vec3(v.origin);
  const Bounds3 bounds = volumeBounds(v);
  j["bounds"] = {{"lo", vec3(bounds.lo)}, {"hi", vec3(bounds.hi)}};
  j["scalar_type"] = scalarTypeName(v.sourceType);
  Json field{{"name", v.fieldName}};
  if (!v.voxels.empty()) {
    const auto [lo, hi] = std::minmax_element(v.voxels.begin(), v.voxels.end());
    field["min"] = *lo;
    field["max"] = *hi;
  }
  j["fields"] = Json::array({field});
  j["memory_bytes"] = {{"volume", v.bytes()}, {"total", v.bytes()}};
  j["read_seconds"] = readSeconds;
  return j;
}

// A .pvtu's pieces: each piece's counts, and where the pieces meet (shared faces, and faces of two
// pieces that lie on each other without sharing their points).
Json piecesInfo(const PvtuIndex& index, std::vector<TetMesh>& pieces) {
  Json list = Json::array();
  for (std::size_t p = 0; p < index.pieces.size(); ++p) {
    std::size_t ghosts = 0;
    pieces.push_back(readPvtuPiece(index, p, &ghosts));
    list.push_back({{"file", index.pieces[p].string()},
                    {"vertices", pieces.back().vertexCount()},
                    {"tets", pieces.back().tetCount()},
                    {"ghost_cells", ghosts}});
  }
  const PieceSeams seams = findPieceSeams(pieces);
  Json cracks = Json::array();
  for (const PieceSeams::Crack& c : seams.cracks) {
    cracks.push_back({{"pieces", Json::array({c.pieceA, c.pieceB})}, {"faces", c.faces}});
  }
  return {{"ghost_level", index.ghostLevel},
          {"list", list},
          {"shared_faces", seams.sharedFaces},
          {"cracks", cracks}};
}

std::string number(const Json& j) {
  if (j.is_number_float()) {
    std::ostringstream out;
    out << std::setprecision(7) << j.get<double>();
    return out.str();
  }
  return j.dump();
}

std::string range(const Json& lo, const Json& hi) {
  return "[" + number(lo) + ", " + number(hi) + "]";
}

void printText(const Json& j) {
  std::ostream& out = std::cout;
  out << "file: " << j["file"].get<std::string>() << "\n";
  out << "kind: " << j["kind"].get<std::string>() << "\n";
  const bool mesh = j.contains("tets");
  if (mesh) {
    out << "vertices: " << j["vertices"] << "\n";
    out << "tets: " << j["tets"] << "\n";
  } else {
    out << "dims: " << j["dims"][0] << " x " << j["dims"][1] << " x " << j["dims"][2] << " ("
        << j["voxels"] << " voxels, " << j["scalar_type"].get<std::string>() << ")\n";
    out << "spacing: " << number(j["spacing"][0]) << " " << number(j["spacing"][1]) << " "
        << number(j["spacing"][2]) << "\n";
  }
  const Json& b = j["bounds"];
  out << "bounds: x " << range(b["lo"][0], b["hi"][0]) << "  y " << range(b["lo"][1], b["hi"][1])
      << "  z " << range(b["lo"][2], b["hi"][2]) << "\n";
  for (const auto& f : j["fields"]) {
    out << "field '" << f["name"].get<std::string>() << "': ";
    if (f.contains("min")) {
      out << range(f["min"], f["max"]) << "\n";
    } else {
      out << "empty\n";
    }
  }
  if (mesh) {
    out << "faces: " << j["faces"] << "\n";
    out << "boundary faces: " << j["boundary_faces"] << "\n";
    out << "non-manifold faces: " << j["non_manifold_faces"] << "\n";
    const Json& o = j["orientation"];
    out << "orientation: " << o["positive"] << " positive, " << o["negative"] << " negative, "
        << o["degenerate"] << " degenerate\n";
    out << "sum |volume|: " << number(j["sum_abs_volume"]) << "\n";
    const Json& q = j["quality"];
    out << "zero-volume tets: " << q["zero_volume_tets"]
        << " (|V| <= " << number(q["zero_volume_rel"]) << " S^3; " << q["repeated_index_tets"]
        << " with a repeated vertex index)\n";
    out << "slivers: " << q["sliver_tets"] << " (radius ratio < "
        << number(q["sliver_radius_ratio"]) << "; smallest " << number(q["min_radius_ratio"])
        << ")\n";
    out << "duplicated vertices: " << q["duplicated_vertices"]
        << ", unused vertices: " << q["unused_vertices"] << "\n";
    out << "non-conforming faces: " << q["non_conforming_faces"] << " (interface area "
        << number(q["non_conforming_area"]) << ")\n";
    out << "folded faces: " << q["folded_faces"] << "\n";
    const Json& l = q["overlap_lattice"];
    out << "overlap volume: " << number(q["overlap_volume"]) << " (" << l["rays"]
        << " rays along z, spacing " << number(l["spacing"]) << "; lattice sum |volume| "
        << number(l["volume"]) << ")\n";
    out << "defects: ";
    if (q["defects"].empty()) out << "none";
    for (std::size_t i = 0; i < q["defects"].size(); ++i)
      out << (i > 0 ? ", " : "") << q["defects"][i].get<std::string>();
    out << "\n";
    const Json& m = j["memory_bytes"];
    out << "memory: mesh " << formatBytes(m["mesh"].get<std::size_t>()) << ", topology "
        << formatBytes(m["topology"].get<std::size_t>()) << ", total "
        << formatBytes(m["total"].get<std::size_t>()) << " (" << std::fixed << std::setprecision(1)
        << m["per_tet"].get<double>() << " bytes/tet)\n";
    out << std::defaultfloat;
  } else {
    out << "memory: " << formatBytes(j["memory_bytes"]["total"].get<std::size_t>()) << "\n";
  }
  if (j.contains("pieces")) {
    const Json& p = j["pieces"];
    out << "pieces: " << p["list"].size() << " (ghost level " << p["ghost_level"] << ")\n";
    for (std::size_t i = 0; i < p["list"].size(); ++i) {
      const Json& piece = p["list"][i];
      out << "  piece " << i << ": " << piece["file"].get<std::string>() << ": "
          << piece["vertices"] << " vertices, " << piece["tets"] << " tets";
      if (piece["ghost_cells"].get<std::size_t>() > 0) {
        out << " (" << piece["ghost_cells"] << " ghost cells left out)";
      }
      out << "\n";
    }
    out << "faces shared by pieces: " << p["shared_faces"] << "\n";
    out << "cracks between pieces: ";
    if (p["cracks"].empty()) out << "none";
    for (std::size_t i = 0; i < p["cracks"].size(); ++i) {
      const Json& c = p["cracks"][i];
      out << (i > 0 ? "; " : "") << "pieces " << c["pieces"][0] << " and " << c["pieces"][1] << ": "
          << c["faces"] << " faces whose points do not match";
    }
    out << "\n";
  }
  out << std::fixed << std::setprecision(3) << "read seconds: " << j["read_seconds"].get<double>();
  if (mesh) out << ", build seconds: " << j["build_seconds"].get<double>();
  out << "\n";
  if (mesh) out << "quality seconds: " << j["quality_seconds"].get<double>() << "\n";
  out << std::defaultfloat;
}

void runInfo(const InfoOptions& o) {
  if (o.builtin == !o.file.empty()) {
    throw UsageError(o.builtin ? "give either FILE or --builtin, not both"
                               : "info needs a FILE or --builtin (see volflow info --help)");
  }
  Json j;
  const Stopwatch read;
  if (o.builtin) {
    if (!o.field.empty() || !o.qFile.empty()) throw UsageError("--field and --q need a FILE");
    const TetMesh mesh = makeSpxStyleMesh();
    j = meshInfo(mesh, "<built-in SPX-style mesh>", read.seconds());
  } else {
    const std::filesystem::path path(o.file);
    if (!std::filesystem::exists(path)) throw DataError(o.file + ": no such file");
    if (isVolumeFile(path)) {
      if (!o.qFile.empty()) throw UsageError("--q is for PLOT3D meshes, not volumes");
      const Volume v = readVolume(path);
      if (!o.field.empty() && o.field != v.fieldName) {
        throw DataError(o.file + ": no field named '" + o.field + "' (have: " + v.fieldName + ")");
      }
      j = volumeInfo(v, o.file, read.seconds());
    } else {
      if (lowerExtension(path) == ".pvtu") {
        const PvtuIndex index = readPvtuIndex(path);
        std::vector<TetMesh> pieces;
        Json pieceJson = piecesInfo(index, pieces);
        const TetMesh mesh = joinPieces(std::move(pieces));
        if (mesh.tets.empty()) throw DataError(o.file + ": no piece holds a cell");
        j = meshInfo(mesh, o.file, read.seconds());
        j["pieces"] = std::move(pieceJson);
      } else {
        MeshReadOptions options;
        if (!o.field.empty()) options.plot3dField = o.field;
        options.plot3dQ = o.qFile;
        const TetMesh mesh = readMesh(path, options);
        j = meshInfo(mesh, o.file, read.seconds());
      }
    }
  }
  if (o.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    printText(j);
  }
}

}  // namespace

void addInfoCommand(CLI::App& root) {
  auto* sub = root.add_subcommand("info",
                                  "Counts, bounds, scalar ranges, faces, orientation, mesh defects "
                                  "and memory of a mesh or volume");
  auto o = std::make_shared<InfoOptions>();
  sub->add_option("file", o->file,
                  "mesh (.off, .vtk, .vtu, .pvtu, PLOT3D *xyz.bin) or volume file");
  sub->add_flag("--builtin", o->builtin, "describe the built-in SPX-style mesh");
  sub->add_flag("--json", o->json, "machine-readable output");
  sub->add_option("--field", o->field, "PLOT3D: the q variable (density, pressure, ...)");
  sub->add_option("--q", o->qFile, "PLOT3D: the q file (default: derived from the xyz name)");
  sub->callback([o] { runInfo(*o); });
}

}  // namespace vf::app
