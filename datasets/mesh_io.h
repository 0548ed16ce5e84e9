#pragma once
// Tetrahedral mesh readers and writers. Readers throw DataError naming the file and the line or
// byte offset; they never allocate what a header merely claims before checking the file can hold
// it.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "engine/mesh.h"

namespace vf {

struct MeshReadOptions {
  std::string plot3dField =
      "density";                  // density, velocity_magnitude, pressure, energy, momentum_x|y|z
  std::filesystem::path plot3dQ;  // the q file; empty: derived from the xyz name (xyz -> q)
};

TetMesh readOffMesh(const std::filesystem::path& path);
TetMesh readVtkLegacyMesh(const std::filesystem::path& path);
// Cells that vtkGhostType cell data flags as duplicates (owned by another piece) are left out.
TetMesh readVtuMesh(const std::filesystem::path& path);
// A PLOT3D single-block grid (xyz with optional IBLANK, q) as 5 tets per hex, alternating by cell
// parity so that shared faces conform; cells with a blanked corner are dropped.
TetMesh readPlot3dMesh(const std::filesystem::path& xyz, const std::filesystem::path& q,
                       const std::string& field);
// ParaView's partitioned unstructured grid: an XML index (.pvtu: PUnstructuredGrid with its
// PPointData, PPoints, PCells headers) naming one .vtu file per piece.
struct PvtuIndex {
  std::filesystem::path path;
  std::vector<std::filesystem::path> pieces;  // each <Piece Source>, relative to the index's folder
  std::vector<std::string> pointFields;       // the one-component PPointData arrays
  int ghostLevel = 0;
};
PvtuIndex readPvtuIndex(const std::filesystem::path& path);

// One piece of an index: its .vtu without the cells flagged as duplicates (ghost cells), which may
// leave it empty. Errors name the piece's file; a piece without a field the index declares is
// refused. *duplicateCellsLeftOut counts the ghost cells left out.
TetMesh readPvtuPiece(const PvtuIndex& index, std::size_t piece,
                      std::size_t* duplicateCellsLeftOut = nullptr);

// Pieces joined into one mesh: a point of one piece at exactly the position, and with exactly the
// field values, of a point already taken is that vertex, so that pieces meeting at shared faces
// join into one conforming mesh as the one they were cut from. Every piece has the same fields.
TetMesh joinPieces(std::vector<TetMesh> pieces);

// Every piece of the index read and joined; refused when no piece holds a cell.
TetMesh readPvtuMesh(const std::filesystem::path& path);

// Where pieces meet: faces on the boundary of one piece that another piece's boundary face
// matches exactly (shared), and "cracks": boundary faces of two pieces that lie within a small
// distance of each other (a millionth of the pieces' diagonal) without sharing their points.
struct PieceSeams {
  struct Crack {
    std::size_t pieceA = 0, pieceB = 0;  // pieceA < pieceB
    std::size_t faces = 0;
  };
  std::size_t sharedFaces = 0;
  std::vector<Crack> cracks;  // by piece pair
};
PieceSeams findPieceSeams(const std::vector<TetMesh>& pieces);

// Writes `pieces` spatial pieces of about equal tet counts (recursive bisection of the tets'
// centroids along the longest axis) as <stem>/<stem>_<k>.vtu beside the index, then the index.
// With ghostLayer, each piece also holds the other pieces' tets that share a vertex with its own,
// flagged as duplicates in vtkGhostType cell data (as ParaView writes ghost levels).
struct PvtuWriteOptions {
  int pieces = 1;
  bool ghostLayer = false;
};
void writePvtuMesh(const TetMesh& mesh, const std::filesystem::path& path,
                   const PvtuWriteOptions& options);

// Chooses a reader by extension: .off, .vtk, .vtu, .pvtu, *xyz.bin (PLOT3D).
TetMesh readMesh(const std::filesystem::path& path, const MeshReadOptions& options = {});

// Writers go through a temporary file renamed into place: a failed write never clobbers `path`.
// ghostTypes (one per tet, or empty for none) becomes vtkGhostType cell data.
void writeVtuMesh(const TetMesh& mesh, const std::filesystem::path& path,
                  std::span<const std::uint8_t> ghostTypes = {});
void writeOffMesh(const TetMesh& mesh, const std::filesystem::path& path);
// By extension: .vtu, .off, or .pvtu (one piece).
void writeMesh(const TetMesh& mesh, const std::filesystem::path& path);

}  // namespace vf
