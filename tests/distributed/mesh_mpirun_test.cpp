// `mpirun -np N volflow render MESH --distribute data` at 1 to 4 ranks (oversubscribed): the
// data-parallel ZSWEEP from a .pvtu (each rank reading its pieces) and from a single file (rank 0
// reading and sending), within 1e-6 of the single-node zsweep image; a non-convex mesh whose boxes
// cut its gap, with the camera outside and inside the mesh; ghost cells; the per-rank stats; the
// errors of a missing and a corrupt piece and of --max-memory per rank. Every mpirun runs under
// `timeout`, so that a hang fails the test instead of blocking.
#include <sys/wait.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "engine/image.h"
#include "engine/image_io.h"
#include "engine/memory_budget.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

namespace fs = std::filesystem;

// The accuracy the data mode promises against the single-node image (re-association of the
// compositing and the rounding of the clipped sub-segments).
constexpr double kTolerance = 1e-6;

void setMpiEnvironment() {
  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  setenv("OMPI_MCA_btl_vader_single_copy_mechanism", "none", 1);
  // Open MPI's components keep their allocations past MPI_Finalize (see mpirun_test.cpp).
  setenv("LSAN_OPTIONS", "detect_leaks=0", 1);
}

std::string quoted(const fs::path& p) {
  return "\"" + p.string() + "\"";
}

test::CommandResult runShell(const std::string& command) {
  test::CommandResult result;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

test::CommandResult mpirun(int ranks, const std::string& args) {
  setMpiEnvironment();
  return runShell(std::string("timeout 60 \"") + VF_MPIEXEC + "\" --oversubscribe --bind-to none " +
                  "-np " + std::to_string(ranks) + " \"" + VF_VOLFLOW_EXE + "\" " + args);
}

double maxAbsDifference(const fs::path& a, const fs::path& b) {
  const Image x = readImage(a), y = readImage(b);
  if (x.width != y.width || x.height != y.height) return 1e30;
  double most = 0.0;
  for (std::size_t i = 0; i < x.pixels.size(); ++i) {
    for (int c = 0; c < 4; ++c) {
      most = std::max(most, static_cast<double>(std::fabs(x.pixels[i][c] - y.pixels[i][c])));
    }
  }
  return most;
}

// Pixels with some opacity: an empty image would match an empty image.
std::size_t coveredPixels(const fs::path& path) {
  const Image image = readImage(path);
  return static_cast<std::size_t>(std::count_if(image.pixels.begin(), image.pixels.end(),
                                                [](const glm::vec4& p) { return p.a > 0.01f; }));
}

int occurrences(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos;
       at = text.find(needle, at + 1)) {
    ++n;
  }
  return n;
}

// The rank that reads piece p of `pieces` at `ranks` ranks: rank r reads [K r / N, K (r + 1) / N).
int readerOf(int piece, int pieces, int ranks) {
  int r = 0;
  while (pieces * (r + 1) / ranks <= piece) ++r;
  return r;
}

// Two boxes side by side along x with a gap between them, joined below by a third: a U, so that
// rays along x cross the gap, and a k-d split over the cells cuts through the gap.
TetMesh makeUMesh() {
  const glm::dvec3 gradient(0.3, 0.5, 0.2);
  const TetMesh parts[] = {makeBoxMesh({0, 0, 0}, {1, 1, 1}, {3, 3, 3}, 5, 0.1, gradient),
                           makeBoxMesh({1.7, 0, 0}, {2.7, 1, 1}, {3, 3, 3}, 6, 0.1, gradient),
                           makeBoxMesh({0, 0, -0.5}, {2.7, 1, 0}, {8, 3, 2}, 5, 0.1, gradient)};
  std::vector<TetMesh> pieces(std::begin(parts), std::end(parts));
  return joinPieces(std::move(pieces));  // the bottom box shares the others' faces
}

// A scene over `mesh` with a transfer function that keeps every cell translucent.
fs::path writeScene(const fs::path& dir, const std::string& name, const std::string& mesh,
                    const std::string& camera) {
  const fs::path scene = dir / name;
  std::ofstream(scene) << R"({"mesh": ")" << mesh << R"(", "image": {"width": 56, "height": 44},
    "transfer_function": {"color": [[0, 0.2, 0.4, 1], [2, 1, 0.6, 0.1]],
                          "opacity": [[0, 0.2], [1, 0.5], [2, 0.9]], "unit_distance": 0.8})"
                       << (camera.empty() ? "" : ", " + camera) << "}";
  return scene;
}

// Renders `scene` on one node, then with --distribute data (and `extra`) at each rank count, and
// checks each distributed image against the single-node one.
void expectDataModeMatches(const fs::path& dir, const fs::path& scene, const std::string& extra,
                           const std::vector<int>& rankCounts, const std::string& label) {
  const fs::path single = dir / "single.exr";
  const test::CommandResult r =
      test::runVolflow("render " + quoted(scene) + " -o " + quoted(single));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  ASSERT_GT(coveredPixels(single), 100u) << label;
  for (const int ranks : rankCounts) {
    const fs::path out = dir / ("d" + std::to_string(ranks) + ".exr");
    const test::CommandResult d =
        mpirun(ranks, "render " + quoted(scene) + " " + extra +
                          " --threads 1 --distribute data -o " + quoted(out));
    ASSERT_EQ(d.exitCode, 0) << label << ", " << ranks << " ranks: " << d.output;
    const double error = maxAbsDifference(out, single);
    EXPECT_LE(error, kTolerance) << label << ", " << ranks << " ranks";
  }
}

TEST(MeshDataMode, SpxFromPiecesAndFromOneFileMatchesOneNodeAtOneToFourRanks) {
  const fs::path dir = test::scratchDir("mesh_data_spx");
  writeVtuMesh(makeSpxStyleMesh(), dir / "spx.vtu");
  auto r = test::runVolflow("mesh convert " + quoted(dir / "spx.vtu") + " -o " +
                            quoted(dir / "spx.pvtu") + " --pieces 5");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const fs::path fromFile = writeScene(dir, "file.json", "spx.vtu", "");
  const fs::path fromPieces = writeScene(dir, "pieces.json", "spx.pvtu", "");
  expectDataModeMatches(dir, fromPieces, "", {1, 2, 3, 4}, "spx.pvtu");
  expectDataModeMatches(dir, fromFile, "", {1, 2, 3, 4}, "spx.vtu");
  expectDataModeMatches(dir, fromPieces, "--composite sepia", {3}, "spx.pvtu, sepia");
}

TEST(MeshDataMode, SubdividedSpxFromPiecesAndFromOneFileMatchesOneNode) {
  const fs::path dir = test::scratchDir("mesh_data_spx8");
  const TetMesh fine = subdivideMesh(makeSpxStyleMesh(), 1);
  writeVtuMesh(fine, dir / "spx8.vtu");
  writePvtuMesh(fine, dir / "spx8.pvtu", PvtuWriteOptions{4, false});
  const std::string camera =
      R"("camera": {"position": [30, 24, 16], "focal_point": [7, 3.5, -4], "view_up": [0, 0, 1]})";
  expectDataModeMatches(dir, writeScene(dir, "pieces.json", "spx8.pvtu", camera), "", {2, 3},
                        "spx8.pvtu");
  expectDataModeMatches(dir, writeScene(dir, "file.json", "spx8.vtu", camera), "", {4}, "spx8.vtu");
}

TEST(MeshDataMode, NonConvexMeshWithTheCameraOutsideAndInside) {
  const fs::path dir = test::scratchDir("mesh_data_u");
  writePvtuMesh(makeUMesh(), dir / "u.pvtu", PvtuWriteOptions{3, false});
  // From outside, looking along x through both arms and the gap between them.
  const fs::path outside = writeScene(
      dir, "outside.json", "u.pvtu",
      R"("camera": {"position": [-2.5, 0.8, 0.9], "focal_point": [1.35, 0.5, 0.3], "view_up": [0, 0, 1]})");
  expectDataModeMatches(dir, outside, "", {2, 3, 4}, "outside");
  // From inside the first arm, through the gap into the second.
  const fs::path inside = writeScene(
      dir, "inside.json", "u.pvtu",
      R"("camera": {"position": [0.3, 0.45, 0.55], "focal_point": [2.2, 0.5, 0.4], "view_up": [0, 0, 1], "view_angle": 70})");
  expectDataModeMatches(dir, inside, "", {2, 4}, "inside");
}

TEST(MeshDataMode, GhostCellsAreRenderedOnce) {
  const fs::path dir = test::scratchDir("mesh_data_ghost");
  writeVtuMesh(makeSpxStyleMesh(), dir / "spx.vtu");
  auto r = test::runVolflow("mesh convert " + quoted(dir / "spx.vtu") + " -o " +
                            quoted(dir / "spx.pvtu") + " --pieces 4 --ghost-layer");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  // The single-node image of the single file is the reference for both.
  const fs::path single = dir / "file.exr";
  r = test::runVolflow("render " + quoted(writeScene(dir, "file.json", "spx.vtu", "")) + " -o " +
                       quoted(single));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const fs::path scene = writeScene(dir, "pieces.json", "spx.pvtu", "");
  const fs::path joined = dir / "joined.exr";
  r = test::runVolflow("render " + quoted(scene) + " -o " + quoted(joined));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_LE(maxAbsDifference(joined, single), kTolerance);
  for (const int ranks : {2, 3}) {
    const fs::path out = dir / "d.exr";
    r = mpirun(ranks,
               "render " + quoted(scene) + " --threads 1 --distribute data -o " + quoted(out));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_LE(maxAbsDifference(out, single), kTolerance) << ranks << " ranks";
  }
}

TEST(MeshDataMode, ACrackedPartitionRendersAsTheCellsSay) {
  const fs::path dir = test::scratchDir("mesh_data_crack");
  writePvtuMesh(makeSpxStyleMesh(), dir / "spx.pvtu", PvtuWriteOptions{2, false});
  // Piece 1's points that piece 0 also has move a little: the pieces no longer share faces, and
  // every rank count renders the two pieces' cells as one node does.
  const PvtuIndex index = readPvtuIndex(dir / "spx.pvtu");
  const TetMesh first = readPvtuPiece(index, 0);
  TetMesh second = readPvtuPiece(index, 1);
  std::set<std::array<float, 3>> shared;
  for (const glm::vec3& p : first.positions) shared.insert({p.x, p.y, p.z});
  for (glm::vec3& p : second.positions) {
    if (shared.count({p.x, p.y, p.z}) > 0) p.y += 1e-6f * (1.0f + std::abs(p.y));
  }
  writeVtuMesh(second, index.pieces[1]);
  expectDataModeMatches(dir, writeScene(dir, "s.json", "spx.pvtu", ""), "", {2, 3}, "cracked");
}

TEST(MeshDataMode, StatsCountEveryCellOnceAsOwned) {
  const fs::path dir = test::scratchDir("mesh_data_stats");
  const TetMesh mesh = makeSpxStyleMesh();
  writePvtuMesh(mesh, dir / "spx.pvtu", PvtuWriteOptions{3, false});
  const fs::path stats = dir / "stats.json";
  const auto r = mpirun(3, "render " + quoted(writeScene(dir, "s.json", "spx.pvtu", "")) +
                               " --threads 1 --distribute data -o " + quoted(dir / "d.exr") +
                               " --stats " + quoted(stats));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::ifstream in(stats);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(occurrences(text, "\"cells_owned\""), 3) << text;
  EXPECT_EQ(occurrences(text, "\"redistribution_bytes_received\""), 3);
  EXPECT_NE(text.find("\"cells_duplicated_fraction\""), std::string::npos);
  // The owned counts sum to the mesh's tets.
  long long owned = 0;
  for (std::size_t at = text.find("\"cells_owned\": "); at != std::string::npos;
       at = text.find("\"cells_owned\": ", at + 1)) {
    owned += std::atoll(text.c_str() + at + 15);
  }
  EXPECT_EQ(owned, static_cast<long long>(mesh.tetCount()));
}

TEST(MeshDataMode, AMissingOrCorruptPieceIsNamedOnEveryRankCount) {
  const fs::path dir = test::scratchDir("mesh_data_bad");
  writePvtuMesh(makeSpxStyleMesh(), dir / "spx.pvtu", PvtuWriteOptions{4, false});
  const fs::path scene = writeScene(dir, "s.json", "spx.pvtu", "");
  const fs::path out = dir / "out.exr";
  std::ofstream(out) << "keep me";
  const fs::path missing = dir / "spx" / "spx_2.vtu";
  const fs::path corrupt = dir / "spx" / "spx_3.vtu";
  fs::remove(missing);
  {
    std::ofstream bad(corrupt, std::ios::trunc);
    bad << "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"x\"";
  }
  for (const int ranks : {1, 2, 3, 4}) {
    const auto r = mpirun(
        ranks, "render " + quoted(scene) + " --threads 1 --distribute data -o " + quoted(out));
    EXPECT_EQ(r.exitCode, 1) << ranks << " ranks: " << r.output;
    EXPECT_EQ(occurrences(r.output, "failed in load:"), 1) << ranks << " ranks: " << r.output;
    // The first failing rank is the one reading piece 2, the missing one.
    const int reader = readerOf(2, 4, ranks);
    EXPECT_NE(r.output.find("rank " + std::to_string(reader) + " of " + std::to_string(ranks)),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("spx_2.vtu"), std::string::npos) << r.output;
    if (ranks == 4) {
      EXPECT_NE(r.output.find("and 1 more ranks failed"), std::string::npos) << r.output;
    }
  }
  // The missing piece restored, the corrupt one alone fails.
  writePvtuMesh(makeSpxStyleMesh(), dir / "spx.pvtu", PvtuWriteOptions{4, false});
  {
    std::ofstream bad(corrupt, std::ios::trunc);
    bad << "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"x\"";
  }
  for (const int ranks : {1, 2, 3, 4}) {
    const auto r = mpirun(
        ranks, "render " + quoted(scene) + " --threads 1 --distribute data -o " + quoted(out));
    EXPECT_EQ(r.exitCode, 1) << ranks << " ranks: " << r.output;
    EXPECT_EQ(occurrences(r.output, "failed in load:"), 1) << ranks << " ranks: " << r.output;
    EXPECT_NE(r.output.find("rank " + std::to_string(readerOf(3, 4, ranks)) + " of "),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("spx_3.vtu"), std::string::npos) << r.output;
  }
  std::ifstream in(out);
  std::string kept;
  std::getline(in, kept);
  EXPECT_EQ(kept, "keep me");
}

TEST(MeshDataMode, MaxMemoryAppliesPerRank) {
  const fs::path dir = test::scratchDir("mesh_data_memory");
  const TetMesh fine = subdivideMesh(makeSpxStyleMesh(), 1);
  writePvtuMesh(fine, dir / "spx8.pvtu", PvtuWriteOptions{4, false});
  const fs::path scene = writeScene(dir, "s.json", "spx8.pvtu", "");
  // A rank of four holds about a quarter of the mesh and its topology (with the duplicated
  // cells): 60% of the whole fits each of four ranks, not one rank holding everything.
  const std::size_t whole =
      fine.bytes() + estimatedTopologyBytes(fine.tetCount(), fine.vertexCount());
  const std::string limit = std::to_string(whole * 6 / 10);
  auto r = mpirun(4, "render " + quoted(scene) + " --threads 1 --distribute data --max-memory " +
                         limit + " -o " + quoted(dir / "d4.exr"));
  EXPECT_EQ(r.exitCode, 0) << r.output;
  r = mpirun(1, "render " + quoted(scene) + " --threads 1 --distribute data --max-memory " + limit +
                    " -o " + quoted(dir / "d1.exr"));
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find("rank 0 of 1 failed in"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rank 0: its cells and their topology"), std::string::npos) << r.output;
}

TEST(MeshDataMode, OtherMethodsAreRefusedOnEveryRank) {
  const fs::path dir = test::scratchDir("mesh_data_method");
  const auto r = mpirun(
      2, "render --size 16x16 --method raycast --distribute data -o " + quoted(dir / "o.png"));
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_EQ(occurrences(r.output, "renders tetrahedral meshes with --method zsweep"), 1)
      << r.output;
}

}  // namespace
}  // namespace vf
