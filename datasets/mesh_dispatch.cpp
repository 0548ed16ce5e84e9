#include <algorithm>
#include <string>

#include "datasets/mesh_io.h"
#include "engine/error.h"

namespace vf {
namespace {

std::string lowerName(const std::filesystem::path& path) {
  std::string name = path.filename().string();
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return name;
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

TetMesh readMesh(const std::filesystem::path& path, const MeshReadOptions& options) {
  const std::string name = lowerName(path);
  if (endsWith(name, ".off")) return readOffMesh(path);
  if (endsWith(name, ".vtk")) return readVtkLegacyMesh(path);
  if (endsWith(name, ".vtu")) return readVtuMesh(path);
  if (endsWith(name, "xyz.bin")) {
    std::filesystem::path q = options.plot3dQ;
    if (q.empty()) {
      std::string qName = path.filename().string();
      qName.replace(qName.size() - 7, 3, "q");
      q = path.parent_path() / qName;
    }
    return readPlot3dMesh(path, q, options.plot3dField);
  }
  throw DataError(path.string() +
                  ": unknown mesh format (expected .off, .vtk, .vtu or a PLOT3D *xyz.bin)");
}

void writeMesh(const TetMesh& mesh, const std::filesystem::path& path) {
  const std::string name = lowerName(path);
  if (endsWith(name, ".vtu")) return writeVtuMesh(mesh, path);
  if (endsWith(name, ".off")) return writeOffMesh(mesh, path);
  throw UsageError(path.string() + ": unknown output mesh format (expected .vtu or .off)");
}

}  // namespace vf
