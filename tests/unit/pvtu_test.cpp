// .pvtu: the index, pieces with and without ghost cells, joining pieces back into the mesh they
// were cut from, the seams between pieces (shared faces, cracks), and the errors of bad indexes
// and pieces.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "engine/error.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

namespace fs = std::filesystem;

template <typename F>
std::string errorOf(F&& read) {
  try {
    read();
  } catch (const DataError& error) {
    return error.what();
  }
  return "(no error)";
}

// A tet as its four corner positions, sorted: the same tet whichever vertex ids it has.
std::vector<std::array<float, 12>> tetShapes(const TetMesh& mesh) {
  std::vector<std::array<float, 12>> shapes;
  for (const Tet& t : mesh.tets) {
    std::array<std::array<float, 3>, 4> corners;
    for (int k = 0; k < 4; ++k) {
      const glm::vec3& p = mesh.positions[static_cast<std::size_t>(t[k])];
      corners[static_cast<std::size_t>(k)] = {p.x, p.y, p.z};
    }
    std::sort(corners.begin(), corners.end());
    std::array<float, 12> flat;
    for (int k = 0; k < 12; ++k) flat[static_cast<std::size_t>(k)] = corners[k / 3][k % 3];
    shapes.push_back(flat);
  }
  std::sort(shapes.begin(), shapes.end());
  return shapes;
}

TEST(Pvtu, PiecesJoinIntoTheMeshTheyWereCutFrom) {
  const TetMesh mesh = makeSpxStyleMesh();
  for (const int pieces : {1, 3, 8}) {
    for (const bool ghosts : {false, true}) {
      const fs::path dir = test::scratchDir("pvtu_join");
      const fs::path path = dir / "spx.pvtu";
      writePvtuMesh(mesh, path, PvtuWriteOptions{pieces, ghosts});
      const PvtuIndex index = readPvtuIndex(path);
      ASSERT_EQ(index.pieces.size(), static_cast<std::size_t>(pieces));
      EXPECT_EQ(index.ghostLevel, ghosts ? 1 : 0);
      ASSERT_EQ(index.pointFields.size(), mesh.fields.size());
      EXPECT_EQ(index.pointFields[0], mesh.fields[0].name);
      // About equal tets per piece; ghost cells are left out of each piece.
      std::size_t total = 0, ghostTotal = 0;
      for (std::size_t p = 0; p < index.pieces.size(); ++p) {
        EXPECT_TRUE(fs::exists(index.pieces[p]));
        std::size_t ghostCells = 0;
        const TetMesh piece = readPvtuPiece(index, p, &ghostCells);
        total += piece.tetCount();
        ghostTotal += ghostCells;
        const double share = static_cast<double>(mesh.tetCount()) / pieces;
        EXPECT_NEAR(static_cast<double>(piece.tetCount()), share, 1.0 + 1e-9 * share);
      }
      EXPECT_EQ(total, mesh.tetCount());
      if (ghosts && pieces > 1) {
        EXPECT_GT(ghostTotal, 0u);
      } else {
        EXPECT_EQ(ghostTotal, 0u);
      }
      // Joined: the same tets over the same vertices (shared points merged back into one).
      const TetMesh joined = readMesh(path);
      EXPECT_EQ(joined.vertexCount(), mesh.vertexCount()) << pieces << " pieces";
      EXPECT_EQ(tetShapes(joined), tetShapes(mesh)) << pieces << " pieces";
      const MeshTopology a = buildTopology(mesh), b = buildTopology(joined);
      EXPECT_EQ(a.faces.size(), b.faces.size());
      EXPECT_EQ(a.boundaryFaceCount, b.boundaryFaceCount);
      // Every piece boundary face inside the mesh is shared with another piece; no cracks.
      std::vector<TetMesh> read;
      for (std::size_t p = 0; p < index.pieces.size(); ++p) read.push_back(readPvtuPiece(index, p));
      const PieceSeams seams = findPieceSeams(read);
      EXPECT_TRUE(seams.cracks.empty());
      if (pieces > 1) {
        EXPECT_GT(seams.sharedFaces, 0u);
      }
    }
  }
}

TEST(Pvtu, MovedPointsAtASharedFaceAreReportedAsACrack) {
  const TetMesh mesh = makeSpxStyleMesh();
  const fs::path dir = test::scratchDir("pvtu_crack");
  const fs::path path = dir / "spx.pvtu";
  writePvtuMesh(mesh, path, PvtuWriteOptions{2, false});
  const PvtuIndex index = readPvtuIndex(path);
  std::vector<TetMesh> pieces = {readPvtuPiece(index, 0), readPvtuPiece(index, 1)};
  const PieceSeams clean = findPieceSeams(pieces);
  ASSERT_TRUE(clean.cracks.empty());
  // Points of piece 1 that piece 0 also has move by a few ulps: their faces no longer match.
  std::set<std::array<float, 3>> inPiece0;
  for (const glm::vec3& p : pieces[0].positions) inPiece0.insert({p.x, p.y, p.z});
  int moved = 0;
  for (glm::vec3& p : pieces[1].positions) {
    if (inPiece0.count({p.x, p.y, p.z}) > 0) {
      p.x = std::nextafter(std::nextafter(p.x, 1e9f), 1e9f);
      ++moved;
    }
  }
  ASSERT_GT(moved, 0);
  const PieceSeams cracked = findPieceSeams(pieces);
  ASSERT_EQ(cracked.cracks.size(), 1u);
  EXPECT_EQ(cracked.cracks[0].pieceA, 0u);
  EXPECT_EQ(cracked.cracks[0].pieceB, 1u);
  EXPECT_EQ(cracked.cracks[0].faces, clean.sharedFaces);
  EXPECT_EQ(cracked.sharedFaces, 0u);
  // Joined as the cells say: the moved points stay separate vertices.
  const TetMesh joined = joinPieces(pieces);
  EXPECT_EQ(joined.tetCount(), mesh.tetCount());
  EXPECT_GT(joined.vertexCount(), mesh.vertexCount());
}

TEST(Pvtu, GhostCellsInAVtuAreLeftOut) {
  const TetMesh mesh = makeSpxStyleMesh();
  std::vector<uint8_t> ghost(mesh.tetCount(), 0);
  for (std::size_t c = 0; c < ghost.size(); c += 3) ghost[c] = 1;
  ghost[1] = 2;  // another ghost bit (not "duplicate") keeps the cell
  const fs::path path = test::scratchDir("pvtu_ghost") / "g.vtu";
  writeVtuMesh(mesh, path, ghost);
  const TetMesh read = readVtuMesh(path);
  const auto dropped = static_cast<std::size_t>(std::count(ghost.begin(), ghost.end(), 1));
  EXPECT_EQ(read.tetCount(), mesh.tetCount() - dropped);
  EXPECT_EQ(read.tets[0], mesh.tets[1]);
}

TEST(Pvtu, BadIndexesAndPiecesNameTheFile) {
  const fs::path dir = test::scratchDir("pvtu_bad");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  const std::string head =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\">\n"
      "<PUnstructuredGrid GhostLevel=\"0\">\n<PPointData><PDataArray type=\"Float32\" "
      "Name=\"scalar\"/></PPointData>\n<PPoints><PDataArray type=\"Float32\" "
      "NumberOfComponents=\"3\"/></PPoints>\n";
  const std::string tail = "</PUnstructuredGrid>\n</VTKFile>\n";

  auto noPieces = write("none.pvtu", head + tail);
  EXPECT_NE(errorOf([&] { readPvtuIndex(noPieces); }).find("none.pvtu"), std::string::npos);
  EXPECT_NE(errorOf([&] { readPvtuIndex(noPieces); }).find("no <Piece"), std::string::npos);

  auto noPoints = write("nopoints.pvtu",
                        "<VTKFile type=\"PUnstructuredGrid\"><PUnstructuredGrid><Piece "
                        "Source=\"a.vtu\"/></PUnstructuredGrid></VTKFile>");
  EXPECT_NE(errorOf([&] { readPvtuIndex(noPoints); }).find("PPoints"), std::string::npos);

  auto wrongType = write("wrong.pvtu", "<VTKFile type=\"UnstructuredGrid\"></VTKFile>");
  EXPECT_NE(errorOf([&] { readPvtuIndex(wrongType); }).find("PUnstructuredGrid"),
            std::string::npos);

  auto missing = write("missing.pvtu", head + "<Piece Source=\"gone_0.vtu\"/>\n" + tail);
  const std::string missingError = errorOf([&] { readMesh(missing); });
  EXPECT_NE(missingError.find("gone_0.vtu"), std::string::npos) << missingError;
  EXPECT_NE(missingError.find("no such file"), std::string::npos) << missingError;

  write("corrupt_0.vtu",
        "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece "
        "NumberOfPoints=\"4\" NumberOfCells=\"1\"><Points><DataArray "
        "type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1"
        "</DataArray></Points></Piece></UnstructuredGrid></VTKFile>");
  auto corrupt = write("corrupt.pvtu", head + "<Piece Source=\"corrupt_0.vtu\"/>\n" + tail);
  const std::string corruptError = errorOf([&] { readMesh(corrupt); });
  EXPECT_NE(corruptError.find("corrupt_0.vtu"), std::string::npos) << corruptError;

  // A piece without the field the index declares.
  TetMesh other = makeSpxStyleMesh();
  other.fields[0].name = "other";
  writeVtuMesh(other, dir / "field_0.vtu");
  auto field = write("field.pvtu", head + "<Piece Source=\"field_0.vtu\"/>\n" + tail);
  const std::string fieldError = errorOf([&] { readMesh(field); });
  EXPECT_NE(fieldError.find("field_0.vtu"), std::string::npos) << fieldError;
  EXPECT_NE(fieldError.find("'scalar'"), std::string::npos) << fieldError;
}

TEST(Pvtu, MorePiecesThanTetsLeavesEmptyPiecesThatRead) {
  TetMesh tiny = makeSpxStyleMesh();
  tiny.tets.resize(3);
  const fs::path path = test::scratchDir("pvtu_tiny") / "tiny.pvtu";
  writePvtuMesh(tiny, path, PvtuWriteOptions{5, false});
  const TetMesh joined = readMesh(path);
  EXPECT_EQ(joined.tetCount(), 3u);
}

}  // namespace
}  // namespace vf
