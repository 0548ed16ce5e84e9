// `volflow mesh subdivide|convert`: mesh files in, .vtu/.off out (written atomically by the
// writers, so a failed run never clobbers an existing output).
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "apps/commands.h"
#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "engine/ascii_case.h"
#include "engine/error.h"
#include "engine/stats.h"

namespace vf::app {
namespace {

struct MeshOptions {
  std::string input;
  std::string output;
  int levels = 1;
  std::string field;
  std::string qFile;
  int pieces = 0;  // 0: not given
  bool ghostLayer = false;
};

bool isPlot3d(const std::filesystem::path& path) {
  return lowerFileName(path).ends_with("xyz.bin");
}

// Refuses an output name no writer takes, and piece options without a .pvtu output, before any
// work is done.
void checkOutput(const MeshOptions& o) {
  const std::string ext = lowerExtension(o.output);
  if (ext != ".vtu" && ext != ".off" && ext != ".pvtu") {
    throw UsageError(o.output + ": unknown output mesh format (expected .vtu, .pvtu or .off)");
  }
  if (ext != ".pvtu" && (o.pieces > 0 || o.ghostLayer)) {
    throw UsageError("--pieces and --ghost-layer need a .pvtu output, not " + o.output);
  }
}

void writeOutput(const TetMesh& mesh, const MeshOptions& o) {
  if (lowerExtension(o.output) == ".pvtu") {
    writePvtuMesh(mesh, o.output, PvtuWriteOptions{std::max(o.pieces, 1), o.ghostLayer});
  } else {
    writeMesh(mesh, o.output);
  }
}

TetMesh readInput(const MeshOptions& o) {
  const std::filesystem::path path(o.input);
  if (!std::filesystem::exists(path)) throw DataError(o.input + ": no such file");
  const bool plot3d = isPlot3d(path);
  if (!o.qFile.empty() && !plot3d) throw UsageError("--q is only for PLOT3D (*xyz.bin) inputs");
  MeshReadOptions options;
  options.plot3dQ = o.qFile;
  if (plot3d && !o.field.empty()) options.plot3dField = o.field;
  TetMesh mesh = readMesh(path, options);
  if (!plot3d && !o.field.empty()) {
    // Other formats may carry several fields: keep the one asked for.
    const ScalarField* kept = nullptr;
    try {
      kept = &mesh.field(o.field);
    } catch (const DataError& e) {
      std::string message = e.what();
      const std::string key = "key 'field'";
      if (message.compare(0, key.size(), key) == 0) message.replace(0, key.size(), "--field");
      throw DataError(o.input + ": " + message);
    }
    ScalarField only = *kept;
    mesh.fields.clear();
    mesh.fields.push_back(std::move(only));
  }
  return mesh;
}

void report(const TetMesh& mesh, const MeshOptions& o, double seconds) {
  std::cout << "wrote " << o.output << ": " << mesh.vertexCount() << " vertices, "
            << mesh.tetCount() << " tets, " << mesh.fields.size() << " field(s)";
  if (lowerExtension(o.output) == ".pvtu") {
    std::cout << " in " << std::max(o.pieces, 1) << " piece(s)"
              << (o.ghostLayer ? " with a ghost layer" : "");
  }
  std::cout << " in " << seconds << " s\n";
}

void runSubdivide(const MeshOptions& o) {
  checkOutput(o);
  const Stopwatch watch;
  const TetMesh mesh = readInput(o);
  const TetMesh fine = subdivideMesh(mesh, o.levels);
  writeOutput(fine, o);
  report(fine, o, watch.seconds());
}

void runConvert(const MeshOptions& o) {
  checkOutput(o);
  const Stopwatch watch;
  const TetMesh mesh = readInput(o);
  writeOutput(mesh, o);
  report(mesh, o, watch.seconds());
}

void addCommonOptions(CLI::App* sub, MeshOptions& o) {
  sub->add_option("input", o.input, "input mesh (.off, .vtk, .vtu, .pvtu, PLOT3D *xyz.bin)")
      ->required();
  sub->add_option("-o,--output", o.output,
                  "output mesh (.vtu, .off, or .pvtu with its pieces in a folder beside it)")
      ->required();
  sub->add_option("--pieces", o.pieces,
                  ".pvtu: spatial pieces of about equal tet counts (default 1)")
      ->check(CLI::Range(1, 65536));
  sub->add_flag("--ghost-layer", o.ghostLayer,
                ".pvtu: each piece also holds its neighbours' tets, flagged as ghost cells");
  sub->add_option("--field", o.field,
                  "PLOT3D: the q variable (density, velocity_magnitude, pressure, energy, "
                  "momentum_x|y|z); other formats: keep only this field");
  sub->add_option("--q", o.qFile, "PLOT3D: the q file (default: derived from the xyz name)");
}

}  // namespace

void addMeshCommand(CLI::App& root) {
  auto* mesh = root.add_subcommand("mesh", "Mesh tools: 1:8 subdivision and format conversion");
  mesh->require_subcommand(1);
  auto subdivideOptions = std::make_shared<MeshOptions>();
  auto* subdivide = mesh->add_subcommand(
      "subdivide", "Split every tet into 8 (edge midpoints; the field is unchanged), N times");
  addCommonOptions(subdivide, *subdivideOptions);
  subdivide->add_option("--levels", subdivideOptions->levels, "subdivision levels (each x8 tets)")
      ->check(CLI::Range(0, 6));
  subdivide->callback([subdivideOptions] { runSubdivide(*subdivideOptions); });

  auto convertOptions = std::make_shared<MeshOptions>();
  auto* convert =
      mesh->add_subcommand("convert", "Read any supported mesh and write .vtu, .off or .pvtu");
  addCommonOptions(convert, *convertOptions);
  convert->callback([convertOptions] { runConvert(*convertOptions); });
}

}  // namespace vf::app
