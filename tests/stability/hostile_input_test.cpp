// Hostile input: every reader refuses sizes its file cannot hold before allocating them,
// `--max-memory` is honoured by loading and rendering with a clear error, and a failed render
// leaves no partial file and clobbers nothing.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "datasets/scene_loader.h"
#include "datasets/volume_io.h"
#include "engine/error.h"
#include "engine/memory_budget.h"
#include "engine/render_options.h"
#include "engine/scene.h"
#include "engine/stats.h"
#include "passes/render_methods.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

namespace fs = std::filesystem;

constexpr int kDataErrorExit = 1;
// A reader that sized its arrays from a header claim before checking the file would fault in at
// least gigabytes here (1e9+ elements, value-initialized); the tests themselves need a few MiB.
constexpr std::size_t kMaxPeakGrowthBytes = std::size_t{256} << 20;

void writeFile(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string readText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string bigEndian32(int32_t v) {
  const auto u = static_cast<uint32_t>(v);
  return {static_cast<char>(u >> 24), static_cast<char>(u >> 16), static_cast<char>(u >> 8),
          static_cast<char>(u)};
}

struct Claim {
  std::string file;
  std::string bytes;
  std::function<void(const fs::path&)> read;
};

TEST(HostileInput, EveryReaderRefusesHugeClaimsBeforeAllocating) {
  const fs::path dir = test::scratchDir("hostile_claims");
  const std::string vtk = "# vtk DataFile Version 3.0\nt\n";
  std::string plot3d;
  for (int i = 0; i < 3; ++i) plot3d += bigEndian32(10000);  // 1e12 points
  plot3d += std::string(64, '\0');
  writeFile(dir / "d.raw", std::string(8, '\0'));
  const auto mesh = [](const fs::path& p) { readMesh(p); };
  const auto volume = [](const fs::path& p) { readVolume(p); };
  const std::vector<Claim> claims = {
      {"a.off", "1000000000000 1\n", mesh},
      {"b.off", "1000000000 1\n" + std::string(60, ' '), mesh},
      {"a.vtk", vtk + "ASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 1000000000000 float\n", mesh},
      {"b.vtk",
       vtk + "BINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 2000000000 float\n" + std::string(64, '\0'),
       mesh},
      {"c.vtk",
       vtk + "ASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
             "CELLS 1000000000 5000000000\n4 0 1 2 3\n",
       mesh},
      {"a.vtu",
       "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\"><UnstructuredGrid>"
       "<Piece NumberOfPoints=\"1000000000000\" NumberOfCells=\"1\"></Piece>"
       "</UnstructuredGrid></VTKFile>",
       mesh},
      {"b.vtu",
       "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\"><UnstructuredGrid>"
       "<Piece NumberOfPoints=\"2000000000\" NumberOfCells=\"2000000000\"><Points>"
       "<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0</DataArray>"
       "</Points></Piece></UnstructuredGrid></VTKFile>",
       mesh},
      {"gridxyz.bin", plot3d, mesh},
      {"a.nrrd", "NRRD0004\ntype: float\ndimension: 3\nsizes: 10000 10000 10000\nencoding: raw\n\n",
       volume},
      {"b.nrrd",
       "NRRD0004\ntype: float\ndimension: 3\nsizes: 1000 1000 1000\nencoding: gzip\n\n"
       "\x1f\x8b\x08\x00\x00\x00\x00\x00",
       volume},
      {"a.json", R"({"file": "d.raw", "dims": [10000, 10000, 10000], "type": "f32"})", volume},
      {"s.vtk",
       vtk + "BINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 10000 10000 10000\nSPACING 1 1 1\n"
             "ORIGIN 0 0 0\nPOINT_DATA 1000000000000\nSCALARS s float\nLOOKUP_TABLE default\n",
       volume},
      {"a.vti",
       "<VTKFile type=\"ImageData\" version=\"1.0\"><ImageData WholeExtent=\"0 9999 0 9999 0 "
       "9999\" Origin=\"0 0 0\" Spacing=\"1 1 1\"><Piece Extent=\"0 9999 0 9999 0 9999\">"
       "<PointData Scalars=\"s\"><DataArray type=\"Float32\" Name=\"s\" format=\"ascii\">0"
       "</DataArray></PointData></Piece></ImageData></VTKFile>",
       volume},
      {"a.mhd",
       "NDims = 3\nDimSize = 10000 10000 10000\nElementType = MET_FLOAT\nElementDataFile = d.raw\n",
       volume},
      {"b.mhd",
       "NDims = 3\nDimSize = 1000 1000 1000\nElementType = MET_FLOAT\nCompressedData = True\n"
       "ElementDataFile = d.raw\n",
       volume},
      {"a.slc", "11111\n10000 10000 10000 8\n1 1 1\n1 6 0 1\n0 0 X2 X\x01\x01", volume},
  };
  const std::size_t peakBefore = peakResidentBytes();
  for (const Claim& c : claims) {
    const fs::path path = dir / c.file;
    writeFile(path, c.bytes);
    try {
      c.read(path);
      ADD_FAILURE() << c.file << ": read a file claiming far more than it holds";
    } catch (const DataError& e) {
      // The message names the file at fault: the header, or the data file it points to.
      const std::string message = e.what();
      EXPECT_TRUE(message.find(c.file) != std::string::npos ||
                  message.find("d.raw") != std::string::npos)
          << message;
    } catch (const std::exception& e) {
      ADD_FAILURE() << c.file << ": not a DataError: " << e.what();
    }
  }
  const std::size_t peakAfter = peakResidentBytes();
  if (peakBefore > 0) {
    EXPECT_LE(peakAfter - peakBefore, kMaxPeakGrowthBytes);
  }
}

TEST(HostileInput, ByteSizesParseWithUnits) {
  EXPECT_EQ(parseByteSize("4096", "t", "max_memory"), 4096u);
  EXPECT_EQ(parseByteSize("64K", "t", "max_memory"), 64u << 10);
  EXPECT_EQ(parseByteSize("512m", "t", "max_memory"), 512u << 20);
  EXPECT_EQ(parseByteSize("2G", "t", "max_memory"), std::size_t{2} << 30);
  EXPECT_EQ(parseByteSize("2GiB", "t", "max_memory"), std::size_t{2} << 30);
  EXPECT_EQ(parseByteSize("3GB", "t", "max_memory"), std::size_t{3} << 30);
  EXPECT_EQ(parseByteSize("1T", "t", "max_memory"), std::size_t{1} << 40);
  for (const char* bad :
       {"", "G", "1.5G", "-1", "2X", "2 G", "99999999999999999999", "99999999999T"}) {
    EXPECT_THROW(parseByteSize(bad, "t", "max_memory"), DataError) << bad;
  }
  RenderOptions o;
  setRenderOption(o, "max_memory", "8M", "t");
  EXPECT_EQ(o.maxMemoryBytes, std::size_t{8} << 20);
}

// The built-in scene needs a few MiB: 1M is too little for its mesh and topology. In process
// (each volflow run costs seconds of start-up on a loaded CI machine).
TEST(HostileInput, MaxMemoryRefusesTheMeshBeforeItsTopologyIsBuilt) {
  Scene scene = builtInScene();
  scene.render.maxMemoryBytes = std::size_t{1} << 20;
  try {
    loadBuiltInData(scene, scene.render.maxMemoryBytes);
    ADD_FAILURE() << "loaded past the limit";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("<built-in> (mesh and topology): needs about"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("memory limit (max_memory) of 1.0 MiB"), std::string::npos)
        << e.what();
  }
  scene.render.maxMemoryBytes = std::size_t{1} << 30;
  EXPECT_NO_THROW(loadBuiltInData(scene, scene.render.maxMemoryBytes));
}

TEST(HostileInput, MaxMemoryRefusesAFileLargerThanTheLimitBeforeReadingIt) {
  const fs::path dir = test::scratchDir("hostile_file_budget");
  writeMesh(makeBoxMesh({0, 0, 0}, {1, 1, 1}, {4, 4, 4}, 5, 0.0, {1, 0, 0}), dir / "box.off");
  writeFile(dir / "scene.json", R"({"mesh": "box.off", "render": {"max_memory": "2K"}})");
  const Scene scene = parseSceneFile(dir / "scene.json");
  EXPECT_EQ(scene.render.maxMemoryBytes, 2048u);
  try {
    loadSceneData(scene, scene.render.maxMemoryBytes);
    ADD_FAILURE() << "read a file larger than the limit";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("box.off: needs about"), std::string::npos) << e.what();
  }
}

// The render check (data, setup and images) through the command: a 4096^2 float image alone is
// 256 MiB.
TEST(HostileInput, MaxMemoryRefusesTheRenderThroughTheCommand) {
  const fs::path dir = test::scratchDir("hostile_max_memory");
  const fs::path out = dir / "out.png";
  auto r = test::runVolflow("render --size 4096x4096 --max-memory 64M -o " + out.string());
  EXPECT_EQ(r.exitCode, kDataErrorExit) << r.output;
  EXPECT_NE(r.output.find("render (data, setup and images): needs about"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out));
  r = test::runVolflow("render --size 32x32 --max-memory 2G -o " + out.string());
  EXPECT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(fs::exists(out));
}

// The footprint --max-memory is checked against counts what each renderer's setup holds by name
// (index, integrator tables, bricks), beside the data and the frames' images.
TEST(HostileInput, RenderFootprintCountsEverySetupStructure) {
  const Scene scene = builtInScene();
  const SceneData data = loadBuiltInData(scene, 0);
  const std::size_t dataBytes = data.mesh->bytes() + data.topology->bytes();
  RenderOptions exact;
  exact.method = MethodKind::ZSweep;
  RunStats exactStats;
  const auto zsweep = makeRenderer(data, exact, exactStats);
  EXPECT_GE(zsweep->setupBytes(), static_cast<std::size_t>(exactStats.counts.at("index_bytes")));
  EXPECT_EQ(renderFootprintBytes(data, *zsweep, 2, 100, 50),
            dataBytes + zsweep->setupBytes() + 2 * 100 * 50 * 16);

  RenderOptions table = exact;
  table.integrator.kind = IntegratorKind::Preintegrated;
  table.integrator.preintegratedTableSize = 32;
  RunStats tableStats;
  const auto preintegrated = makeRenderer(data, table, tableStats);
  // The 32^3 table of float RGBA on top of the same index.
  EXPECT_GE(preintegrated->setupBytes(), zsweep->setupBytes() + 32 * 32 * 32 * 16);

  const SceneData volume = volumeSceneData(makeRampVolume(glm::ivec3(20)), scene, 0);
  RenderOptions bricks;
  bricks.method = MethodKind::Bricks;
  RunStats bricksStats;
  const auto cast = makeRenderer(volume, bricks, bricksStats);
  // Every brick holds its voxels and a halo: at least the volume again.
  EXPECT_GE(cast->setupBytes(), volume.volume->bytes());
  EXPECT_EQ(renderFootprintBytes(volume, *cast, 1, 8, 8),
            volume.volume->bytes() + cast->setupBytes() + 8 * 8 * 16);
}

TEST(HostileInput, FailedRenderLeavesExistingOutputUntouchedAndNoTemporaries) {
  const fs::path dir = test::scratchDir("hostile_clobber");
  const fs::path out = dir / "out.png";
  writeFile(out, "precious");
  writeFile(dir / "broken.off", "4 1\n0 0 0 0\n1 0 0 0\n0 1 0 0\n");  // truncated
  writeFile(dir / "scene.json", R"({"mesh": "broken.off"})");
  for (const std::string& args :
       {"render " + (dir / "scene.json").string() + " -o " + out.string(),
        "render --size 32x32 --frames 3 --max-memory 1M -o " + out.string()}) {
    const auto r = test::runVolflow(args);
    EXPECT_NE(r.exitCode, 0) << args << "\n" << r.output;
    EXPECT_EQ(readText(out), "precious") << args;
  }
  // Nothing but the inputs and the untouched output is left in the folder.
  int entries = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    ++entries;
    EXPECT_TRUE(entry.path().filename() == "out.png" || entry.path().filename() == "broken.off" ||
                entry.path().filename() == "scene.json")
        << "left behind: " << entry.path();
  }
  EXPECT_EQ(entries, 3);
}

}  // namespace
}  // namespace vf
