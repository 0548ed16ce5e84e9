#include <algorithm>
#include <string>

#include "datasets/mesh_io.h"
#include "engine/ascii_case.h"
#include "engine/error.h"

namespace vf {
namespace {}  // namespace

TetMesh readMesh(const std::filesystem::path& path, const MeshReadOptions& options) {
  const std::string name = lowerFileName(path);
  if (name.ends_with(".off")) return readOffMesh(path);
  if (name.ends_with(".vtk")) return readVtkLegacyMesh(path);
  if (name.ends_with(".vtu")) return readVtuMesh(path);
  if (name.ends_with(".pvtu")) return readPvtuMesh(path);
  if (name.ends_with("xyz.bin")) {
    std::filesystem::path q = options.plot3dQ;
    if (q.empty()) {
      std::string qName = path.filename().string();
      qName.replace(qName.size() - 7, 3, "q");
      q = path.parent_path() / qName;
    }
    return readPlot3dMesh(path, q, options.plot3dField);
  }
  throw DataError(path.string() +
                  ": unknown mesh format (expected .off, .vtk, .vtu, .pvtu or a PLOT3D *xyz.bin)");
}

void writeMesh(const TetMesh& mesh, const std::filesystem::path& path) {
  const std::string name = lowerFileName(path);
  if (name.ends_with(".vtu")) return writeVtuMesh(mesh, path);
  if (name.ends_with(".off")) return writeOffMesh(mesh, path);
  if (name.ends_with(".pvtu")) return writePvtuMesh(mesh, path, PvtuWriteOptions{});
  throw UsageError(path.string() + ": unknown output mesh format (expected .vtu, .pvtu or .off)");
}

}  // namespace vf
