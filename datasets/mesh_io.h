#pragma once
// Tetrahedral mesh readers and writers. Readers throw DataError naming the file and the line or
// byte offset; they never allocate what a header merely claims before checking the file can hold
// it.
#include <filesystem>
#include <string>

#include "engine/mesh.h"

namespace vf {

struct MeshReadOptions {
  std::string plot3dField =
      "density";                  // density, velocity_magnitude, pressure, energy, momentum_x|y|z
  std::filesystem::path plot3dQ;  // the q file; empty: derived from the xyz name (xyz -> q)
};

TetMesh readOffMesh(const std::filesystem::path& path);
TetMesh readVtkLegacyMesh(const std::filesystem::path& path);
TetMesh readVtuMesh(const std::filesystem::path& path);
// A PLOT3D single-block grid (xyz with optional IBLANK, q) as 5 tets per hex, alternating by cell
// parity so that shared faces conform; cells with a blanked corner are dropped.
TetMesh readPlot3dMesh(const std::filesystem::path& xyz, const std::filesystem::path& q,
                       const std::string& field);
// Chooses a reader by extension: .off, .vtk, .vtu, *xyz.bin (PLOT3D).
TetMesh readMesh(const std::filesystem::path& path, const MeshReadOptions& options = {});

// Writers go through a temporary file renamed into place: a failed write never clobbers `path`.
void writeVtuMesh(const TetMesh& mesh, const std::filesystem::path& path);
void writeOffMesh(const TetMesh& mesh, const std::filesystem::path& path);
// By extension: .vtu or .off.
void writeMesh(const TetMesh& mesh, const std::filesystem::path& path);

}  // namespace vf
