// `mpirun -np N volflow render --distribute ...` at 1 to 4 ranks (oversubscribed on this
// machine's cores): bit for bit the single-node image in image mode (zsweep, bricks) and data
// mode (exact, sepia; against `--blend pipeline`), idle ranks, a failing rank, a mismatched
// request. Data mode for meshes: mesh_mpirun_test.cpp. Every mpirun runs under `timeout`, so that a
// hang fails the test instead of blocking.
#include <sys/wait.h>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/image.h"
#include "engine/image_io.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

// The settings Open MPI needs in CI: as root, oversubscribed, no single-copy mechanism in the
// containers' shared memory.
void setMpiEnvironment() {
  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  setenv("OMPI_MCA_btl_vader_single_copy_mechanism", "none", 1);
  // Open MPI does not free what its components (loaded with dlopen) allocate by MPI_Finalize, so
  // LeakSanitizer would fail every rank of a sanitizer build; the ranks inherit this setting.
  // Leaks of volflow's own code are caught by every other test, which does not start MPI.
  setenv("LSAN_OPTIONS", "detect_leaks=0", 1);
}

std::string quoted(const std::filesystem::path& p) {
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

const std::string kMpirun =
    std::string("timeout 60 \"") + VF_MPIEXEC + "\" --oversubscribe --bind-to none ";
const std::string kVolflow = std::string("\"") + VF_VOLFLOW_EXE + "\" ";

// mpirun -np N volflow ARGS
test::CommandResult mpirun(int ranks, const std::string& args) {
  setMpiEnvironment();
  return runShell(kMpirun + "-np " + std::to_string(ranks) + " " + kVolflow + args);
}

// A 23x19x17 float volume: two blobs in an empty box, so that some bricks are empty. The scene
// reads `volumeFile` (blobs.json, the raw file's sidecar, unless told otherwise).
std::filesystem::path writeVolumeScene(const std::filesystem::path& dir, const std::string& name,
                                       const std::string& extra,
                                       const std::string& volumeFile = "blobs.json") {
  const int nx = 23, ny = 19, nz = 17;
  std::vector<float> v(static_cast<std::size_t>(nx) * ny * nz);
  std::size_t at = 0;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const float a = (i - 7.0f) * (i - 7.0f) + (j - 8.0f) * (j - 8.0f) + (k - 6.0f) * (k - 6.0f);
        const float b =
            (i - 16.0f) * (i - 16.0f) + (j - 11.0f) * (j - 11.0f) + (k - 11.0f) * (k - 11.0f);
        v[at++] = std::max(0.0f, 1.0f - a / 30.0f) + std::max(0.0f, 0.8f - b / 25.0f);
      }
    }
  }
  std::ofstream(dir / "blobs.raw", std::ios::binary)
      .write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * 4));
  std::ofstream(dir / "blobs.json")
      << R"({"file": "blobs.raw", "dims": [23, 19, 17], "type": "f32", "spacing": [1, 1.2, 0.9]})";
  const auto scene = dir / name;
  std::ofstream(scene) << R"({"volume": ")" << volumeFile
                       << R"(", "image": {"width": 61, "height": 47},
    "transfer_function": {"color": [[0, 0.2, 0.4, 1], [1.2, 1, 0.6, 0.1]],
                          "opacity": [[0, 0], [0.05, 0], [0.6, 0.4], [1.2, 0.9]],
                          "unit_distance": 2.0}, )"
                       << extra << "}";
  return scene;
}

bool sameBits(const std::filesystem::path& a, const std::filesystem::path& b) {
  const Image x = readImage(a), y = readImage(b);
  return x.width == y.width && x.height == y.height &&
         std::memcmp(x.pixels.data(), y.pixels.data(), x.pixels.size() * sizeof(glm::vec4)) == 0;
}

std::string readText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The blobs of writeVolumeScene (blobs.raw) in the other formats: NRRD with attached and with
// detached raw data, a .vti with appended raw data (read in parts), and ASCII NRRD (rank 0 reads
// it whole).
void writeBlobFormats(const std::filesystem::path& dir) {
  const std::string raw = readText(dir / "blobs.raw");
  const std::string nrrd =
      "NRRD0004\ntype: float\ndimension: 3\nsizes: 23 19 17\nspacings: 1 1.2 0.9\n"
      "endian: little\n";
  std::ofstream(dir / "blobs.nrrd", std::ios::binary) << nrrd << "encoding: raw\n\n" << raw;
  std::ofstream(dir / "blobs.nhdr", std::ios::binary)
      << nrrd << "encoding: raw\ndata file: blobs.raw\n";
  std::ofstream ascii(dir / "blobs_ascii.nrrd", std::ios::binary);
  ascii << nrrd << "encoding: ascii\n\n";
  char number[32];
  for (std::size_t i = 0; i < raw.size(); i += 4) {
    float v = 0.0f;
    std::memcpy(&v, raw.data() + i, 4);
    std::snprintf(number, sizeof number, "%.9g\n", static_cast<double>(v));
    ascii << number;
  }
  ascii.close();
  const auto count = static_cast<std::uint32_t>(raw.size());
  std::ofstream vti(dir / "blobs.vti", std::ios::binary);
  vti << R"(<?xml version="1.0"?>
<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" header_type="UInt32">
  <ImageData WholeExtent="0 22 0 18 0 16" Origin="0 0 0" Spacing="1 1.2 0.9">
    <Piece Extent="0 22 0 18 0 16">
      <PointData Scalars="blobs">
        <DataArray type="Float32" Name="blobs" format="appended" offset="0"/>
      </PointData>
    </Piece>
  </ImageData>
  <AppendedData encoding="raw">
   _)";
  vti.write(reinterpret_cast<const char*>(&count), 4);
  vti << raw << "\n  </AppendedData>\n</VTKFile>\n";
}

// An oblique camera from a corner, so that the ranks' visibility order is not the index order.
const char* kVolumeRender =
    R"("camera": {"position": [-20, 40, -25], "focal_point": [11, 11, 7], "view_up": [0, 1, 0]},
    "render": {"method": "bricks", "bricks": "3x3x2"})";

TEST(Mpirun, DataAndImageModesAreBitIdenticalToOneNodeAtOneToFourRanks) {
  const auto dir = test::scratchDir("mpirun_modes");
  const auto scene = writeVolumeScene(dir, "s.json", kVolumeRender);
  const auto single = dir / "single.exr";
  auto r = test::runVolflow("render " + quoted(scene) + " --blend pipeline -o " + quoted(single));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  // Every rank count with direct send; the other two at a few (each launch costs seconds in CI).
  const std::pair<int, const char*> runs[] = {
      {1, "data --composite exact"}, {2, "data --composite exact"}, {3, "data --composite exact"},
      {4, "data --composite exact"}, {3, "data --composite sepia"}, {4, "data --composite sepia"},
      {2, "image --tiles 5x4"},      {4, "image --tiles 5x4"}};
  for (const auto& [ranks, modeText] : runs) {
    {
      const std::string mode = modeText;
      const auto out = dir / ("d" + std::to_string(ranks) + ".exr");
      r = mpirun(ranks, "render " + quoted(scene) + " --threads 1 --distribute " + mode + " -o " +
                            quoted(out));
      ASSERT_EQ(r.exitCode, 0) << ranks << " ranks, " << mode << ": " << r.output;
      EXPECT_TRUE(sameBits(out, single)) << ranks << " ranks, " << mode;
    }
  }
}

TEST(Mpirun, ImageModeZSweepIsBitIdenticalOverFramesAndRanks) {
  const auto dir = test::scratchDir("mpirun_zsweep");
  const std::string args = "render --size 48x40 --frames 2 --orbit 90 --tiles 6x5 ";
  auto r = test::runVolflow(args + "-o " + quoted(dir / "single.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  for (const int ranks : {2, 3}) {
    const auto stats = dir / "stats.json";
    r = mpirun(ranks, args + "--distribute image -o " + quoted(dir / "d.exr") + " --stats " +
                          quoted(stats));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    for (const char* frame : {"_0000.exr", "_0001.exr"}) {
      EXPECT_TRUE(sameBits(dir / (std::string("d") + frame), dir / (std::string("single") + frame)))
          << ranks << " ranks, frame " << frame;
    }
    // Rank 0's stats hold a row per rank; the ranks rendered every tile between them.
    std::ifstream in(stats);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("\"rank_stats\""), std::string::npos);
    EXPECT_NE(text.find("\"rank_render_imbalance\""), std::string::npos);
    std::size_t rows = 0;
    for (std::size_t at = text.find("\"bytes_sent\""); at != std::string::npos;
         at = text.find("\"bytes_sent\"", at + 1)) {
      ++rows;
    }
    EXPECT_EQ(rows, static_cast<std::size_t>(ranks));
  }
}

TEST(Mpirun, MoreRanksThanBricksOrTilesLeaveIdleRanksThatFinish) {
  const auto dir = test::scratchDir("mpirun_idle");
  const auto scene =
      writeVolumeScene(dir, "s.json", R"("render": {"method": "bricks", "bricks": "1x1x2"})");
  const auto single = dir / "single.exr";
  auto r = test::runVolflow("render " + quoted(scene) + " -o " + quoted(single));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  for (const std::string mode :
       {"data --composite exact", "data --composite sepia", "image --tiles 1x2"}) {
    r = mpirun(4, "render " + quoted(scene) + " --threads 1 --distribute " + mode + " -o " +
                      quoted(dir / "d.exr"));
    ASSERT_EQ(r.exitCode, 0) << mode << ": " << r.output;
    EXPECT_TRUE(sameBits(dir / "d.exr", single)) << mode;
  }
}

TEST(Mpirun, DataModeRanksReadTheirBoxesFromRawFilesAndRankZeroSendsTheOthers) {
  const auto dir = test::scratchDir("mpirun_formats");
  writeVolumeScene(dir, "s.json", kVolumeRender);
  writeBlobFormats(dir);
  const auto reference = dir / "reference.exr";
  auto r = test::runVolflow("render " + quoted(dir / "s.json") + " --blend pipeline -o " +
                            quoted(reference));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  // volume file, read in parts by every rank
  const std::pair<const char*, bool> volumes[] = {{"blobs.json", true},
                                                  {"blobs.nrrd", true},
                                                  {"blobs.nhdr", true},
                                                  {"blobs.vti", true},
                                                  {"blobs_ascii.nrrd", false}};
  for (const auto& [volumeText, inParts] : volumes) {
    const std::string volume = volumeText;
    const auto scene = writeVolumeScene(dir, "s_" + volume + ".json", kVolumeRender, volume);
    const auto single = dir / ("single_" + volume + ".exr");
    r = test::runVolflow("render " + quoted(scene) + " --blend pipeline -o " + quoted(single));
    ASSERT_EQ(r.exitCode, 0) << volume << ": " << r.output;
    EXPECT_TRUE(sameBits(single, reference)) << volume << " reads other voxels than blobs.json";
    const auto out = dir / ("d_" + volume + ".exr");
    const auto stats = dir / ("stats_" + volume + ".json");
    r = mpirun(3, "render " + quoted(scene) + " --threads 1 --distribute data -o " + quoted(out) +
                      " --stats " + quoted(stats));
    ASSERT_EQ(r.exitCode, 0) << volume << ": " << r.output;
    EXPECT_TRUE(sameBits(out, single)) << volume;
    const auto j = nlohmann::json::parse(readText(stats));
    ASSERT_EQ(j["rank_stats"].size(), 3u) << volume;
    const auto wholeBytes = static_cast<std::int64_t>(23 * 19 * 17 * 4);
    for (const auto& row : j["rank_stats"]) {
      const auto read = row["file_bytes_read"].get<std::int64_t>();
      if (inParts) {
        // Its slab of the survey and its box, far from the whole file on every rank.
        EXPECT_GT(read, 0) << volume;
        EXPECT_LT(read, wholeBytes) << volume << ", rank " << row["rank"];
      } else {
        EXPECT_EQ(read, 0) << volume;
      }
      EXPECT_GT(row["rank_volume_bytes"].get<std::int64_t>(), 0) << volume;
    }
  }
}

TEST(Mpirun, DataModeDefaultTransferFunctionFromVolumeReadInPartsIsTheSingleNodeOne) {
  const auto dir = test::scratchDir("mpirun_default_tf");
  writeVolumeScene(dir, "unused.json", kVolumeRender);
  std::ofstream(dir / "s.json") << R"({"volume": "blobs.json", "image": {"width": 40, "height": 32},
    "render": {"method": "bricks", "bricks": "2x2x2"}})";
  const auto single = dir / "single.exr";
  auto r = test::runVolflow("render " + quoted(dir / "s.json") + " --blend pipeline -o " +
                            quoted(single));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  r = mpirun(2, "render " + quoted(dir / "s.json") + " --threads 1 --distribute data -o " +
                    quoted(dir / "d.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(sameBits(dir / "d.exr", single));
}

TEST(Mpirun, DataModeRankHoldsAndReadsAboutItsShareOfTheVolume) {
  // A tall volume shown everywhere, so that the split balances voxels: four slabs of two bricks.
  const auto dir = test::scratchDir("mpirun_box_bytes");
  const int nx = 20, ny = 16, nz = 65, ranks = 4;
  std::vector<float> v(static_cast<std::size_t>(nx) * ny * nz);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = 0.5f + 0.5f * std::sin(0.01f * i);
  std::ofstream(dir / "tall.raw", std::ios::binary)
      .write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * 4));
  std::ofstream(dir / "tall.json")
      << R"({"file": "tall.raw", "dims": [20, 16, 65], "type": "f32"})";
  std::ofstream(dir / "s.json") << R"({"volume": "tall.json", "image": {"width": 32, "height": 48},
    "camera": {"position": [60, 40, 20], "focal_point": [10, 8, 32], "view_up": [0, 0, 1]},
    "transfer_function": {"color": [[0, 0.2, 0.4, 1], [1, 1, 0.6, 0.1]],
                          "opacity": [[0, 0.2], [1, 0.6]], "unit_distance": 8.0},
    "render": {"method": "bricks", "bricks": "1x1x8"}})";
  const auto single = dir / "single.exr";
  auto r = test::runVolflow("render " + quoted(dir / "s.json") + " --blend pipeline -o " +
                            quoted(single));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const auto stats = dir / "stats.json";
  r = mpirun(ranks, "render " + quoted(dir / "s.json") + " --threads 1 --distribute data -o " +
                        quoted(dir / "d.exr") + " --stats " + quoted(stats));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(sameBits(dir / "d.exr", single));
  const auto j = nlohmann::json::parse(readText(stats));
  ASSERT_EQ(j["rank_stats"].size(), static_cast<std::size_t>(ranks));
  const double whole = 4.0 * static_cast<double>(v.size());
  const double plane = 4.0 * nx * ny;
  // A slab of 64/4 cells holds its 17 planes and one halo plane on each cut side.
  const double share = whole / ranks;
  for (const auto& row : j["rank_stats"]) {
    const auto held = static_cast<double>(row["rank_volume_bytes"].get<std::int64_t>());
    const auto read = static_cast<double>(row["file_bytes_read"].get<std::int64_t>());
    EXPECT_LE(held, 1.1 * share + 2.0 * plane) << "rank " << row["rank"];
    EXPECT_GE(held, share - plane) << "rank " << row["rank"];
    // Its slab of the survey (1/N of the planes, rounded up) and its box.
    EXPECT_LE(read, share + plane + held) << "rank " << row["rank"];
  }
}

// The number of times `needle` occurs in `text`.
int occurrences(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos;
       at = text.find(needle, at + 1)) {
    ++n;
  }
  return n;
}

TEST(Mpirun, AFailingRankEndsEveryRankWithOneMessageAndClobbersNothing) {
  const auto dir = test::scratchDir("mpirun_fail");
  std::filesystem::create_directories(dir / "a");
  std::filesystem::create_directories(dir / "b");
  // The same scene text in two folders; only a/ has the volume beside it.
  writeVolumeScene(dir / "a", "s.json", kVolumeRender);
  writeVolumeScene(dir / "b", "s.json", kVolumeRender);
  std::filesystem::remove(dir / "b" / "blobs.raw");
  const auto out = dir / "out.exr";
  std::ofstream(out) << "keep me";
  setMpiEnvironment();
  const std::string args = "render --threads 1 --distribute image -o " + quoted(out) + " ";
  const auto r = runShell(kMpirun + "-np 1 " + kVolflow + args + quoted(dir / "a" / "s.json") +
                          " : -np 1 " + kVolflow + args + quoted(dir / "b" / "s.json"));
  EXPECT_NE(r.exitCode, 0) << r.output;
  EXPECT_NE(r.exitCode, 124) << "timed out: " << r.output;
  EXPECT_EQ(occurrences(r.output, "volflow: error: rank 1 of 2 failed in load:"), 1) << r.output;
  EXPECT_NE(r.output.find("blobs.raw"), std::string::npos) << r.output;
  std::ifstream in(out);
  std::string kept;
  std::getline(in, kept);
  EXPECT_EQ(kept, "keep me");
}

TEST(Mpirun, RanksWithDifferentRequestsAreRefused) {
  const auto dir = test::scratchDir("mpirun_mismatch");
  const auto scene = writeVolumeScene(dir, "s.json", kVolumeRender);
  setMpiEnvironment();
  const std::string args =
      "render " + quoted(scene) + " --distribute data -o " + quoted(dir / "o.exr");
  const auto r = runShell(kMpirun + "-np 1 " + kVolflow + args + " : -np 1 " + kVolflow + args +
                          " --step 0.5");
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_EQ(occurrences(r.output, "rank 1 of 2 runs a different scene or different options"), 1)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "o.exr"));
}

TEST(Mpirun, UsageErrorsArePrintedOnceAndEveryRankExitsNonZero) {
  const auto dir = test::scratchDir("mpirun_usage");
  const std::pair<const char*, const char*> cases[] = {
      {"render --no-such-flag", "--no-such-flag"},
      {"render --size 16x16 --distribute image --composite nonsense", "nonsense"},
      {"render --size 16x16 --distribute sideways", "sideways"},
      {"render --size 16x16 --distribute image --tiles 0x3", "tiles"}};
  setMpiEnvironment();
  for (const auto& [args, needle] : cases) {
    // Every rank runs to its end (mpirun does not stop the others at the first failure) and
    // says how it exited.
    const auto r =
        runShell(kMpirun + "--mca orte_abort_on_non_zero_status 0 -np 3 sh -c '" + kVolflow + args +
                 " -o " + quoted(dir / "o.png") + "; echo \"rank exit $?\"'");
    EXPECT_NE(r.exitCode, 124) << "timed out: " << r.output;
    EXPECT_EQ(occurrences(r.output, "rank exit "), 3) << args << ": " << r.output;
    EXPECT_EQ(occurrences(r.output, "rank exit 0"), 0) << args << ": " << r.output;
    EXPECT_EQ(occurrences(r.output, needle), 1) << args << ": " << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "o.png")) << args;
  }
}

}  // namespace
}  // namespace vf
