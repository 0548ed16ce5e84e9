// `volflow info` and `volflow mesh`: exit codes, output and no clobbering, through the real binary.
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "engine/mesh.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

using test::runVolflow;

constexpr int kOk = 0;
constexpr int kDataError = 1;
constexpr int kUsageError = 2;

std::string quoted(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

std::string readText(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The JSON document printed by `--json` (the whole output).
nlohmann::json jsonOf(const test::CommandResult& r) {
  try {
    return nlohmann::json::parse(r.output);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not JSON: " << e.what() << "\n" << r.output;
    return {};
  }
}

TEST(CliInfo, BuiltinText) {
  const auto r = runVolflow("info --builtin");
  ASSERT_EQ(r.exitCode, kOk) << r.output;
  const TetMesh mesh = makeSpxStyleMesh();
  EXPECT_NE(r.output.find("tets: " + std::to_string(mesh.tetCount())), std::string::npos)
      << r.output;
  for (const char* line : {"vertices:", "bounds:", "field 'scalar': [0.2, 1]", "boundary faces:",
                           "non-manifold faces: 0", "orientation:", "0 degenerate",
                           "sum |volume|:", "bytes/tet", "build seconds:"}) {
    EXPECT_NE(r.output.find(line), std::string::npos) << line << "\n" << r.output;
  }
}

TEST(CliInfo, BuiltinJsonMatchesTheLibrary) {
  const auto r = runVolflow("info --builtin --json");
  ASSERT_EQ(r.exitCode, kOk) << r.output;
  const auto j = jsonOf(r);
  const TetMesh mesh = makeSpxStyleMesh();
  const MeshTopology topo = buildTopology(mesh);
  EXPECT_EQ(j["vertices"], mesh.vertexCount());
  EXPECT_EQ(j["tets"], mesh.tetCount());
  EXPECT_EQ(j["faces"], topo.faces.size());
  EXPECT_EQ(j["boundary_faces"], topo.boundaryFaceCount);
  EXPECT_EQ(j["non_manifold_faces"], 0);
  const auto& o = j["orientation"];
  EXPECT_EQ(o["positive"].get<std::size_t>() + o["negative"].get<std::size_t>(), mesh.tetCount());
  EXPECT_EQ(o["degenerate"], 0);
  EXPECT_EQ(j["memory_bytes"]["total"], mesh.bytes() + topo.bytes());
  EXPECT_EQ(j["fields"][0]["name"], "scalar");
  EXPECT_FLOAT_EQ(j["fields"][0]["min"].get<float>(), 0.2f);
  EXPECT_FLOAT_EQ(j["fields"][0]["max"].get<float>(), 1.0f);
}

TEST(CliInfo, RealSpx) {
  VF_REAL_DATA_OR_SKIP(path, "spx/spx.off");
  const auto r = runVolflow("info --json " + quoted(path));
  ASSERT_EQ(r.exitCode, kOk) << r.output;
  const auto j = jsonOf(r);
  EXPECT_EQ(j["vertices"], 2896);
  EXPECT_EQ(j["tets"], 12936);
  EXPECT_EQ(j["faces"], 27252);
  EXPECT_EQ(j["boundary_faces"], 2760);
  EXPECT_EQ(j["orientation"]["positive"], 12);
  EXPECT_EQ(j["orientation"]["negative"], 12924);
  EXPECT_EQ(j["orientation"]["degenerate"], 0);
}

TEST(CliInfo, UsageAndDataErrors) {
  EXPECT_EQ(runVolflow("info").exitCode, kUsageError);
  EXPECT_EQ(runVolflow("info --builtin somefile.off").exitCode, kUsageError);
  EXPECT_EQ(runVolflow("info --no-such-flag --builtin").exitCode, kUsageError);
  const auto help = runVolflow("info --help");
  EXPECT_EQ(help.exitCode, kOk);
  EXPECT_NE(help.output.find("--json"), std::string::npos) << help.output;

  const auto dir = test::scratchDir("info");
  const auto missing = runVolflow("info " + quoted(dir / "missing.off"));
  EXPECT_EQ(missing.exitCode, kDataError);
  EXPECT_NE(missing.output.find("missing.off"), std::string::npos) << missing.output;
  const auto bad = dir / "bad.off";
  std::ofstream(bad) << "4 1\n0 0 0 1\n1 0 0 1\n";  // truncated: 2 of 4 vertices
  const auto truncated = runVolflow("info " + quoted(bad));
  EXPECT_EQ(truncated.exitCode, kDataError);
  EXPECT_NE(truncated.output.find("bad.off"), std::string::npos) << truncated.output;
}

TEST(CliMesh, SubdivideAndConvertRoundTrip) {
  const auto dir = test::scratchDir("mesh");
  const TetMesh box = makeBoxMesh({0, 0, 0}, {1, 1, 1}, {2, 2, 2}, 5, 0.5, {1, 0, 0});
  writeOffMesh(box, dir / "box.off");
  const auto sub = runVolflow("mesh subdivide " + quoted(dir / "box.off") + " -o " +
                              quoted(dir / "fine.vtu") + " --levels 2");
  ASSERT_EQ(sub.exitCode, kOk) << sub.output;
  const auto info = runVolflow("info --json " + quoted(dir / "fine.vtu"));
  ASSERT_EQ(info.exitCode, kOk) << info.output;
  const auto j = jsonOf(info);
  EXPECT_EQ(j["tets"], 64 * box.tetCount());
  // Two levels: the 2x2x2 box's 48 boundary triangles become 16 times as many.
  EXPECT_EQ(j["boundary_faces"], 16 * 48);
  EXPECT_NEAR(j["sum_abs_volume"].get<double>(), 1.0, 1e-6);

  const auto conv =
      runVolflow("mesh convert " + quoted(dir / "fine.vtu") + " -o " + quoted(dir / "fine.off"));
  ASSERT_EQ(conv.exitCode, kOk) << conv.output;
  const TetMesh back = readOffMesh(dir / "fine.off");
  EXPECT_EQ(back.tetCount(), 64 * box.tetCount());

  const auto keep = runVolflow("mesh convert " + quoted(dir / "box.off") + " -o " +
                               quoted(dir / "only.vtu") + " --field scalar");
  EXPECT_EQ(keep.exitCode, kOk) << keep.output;
  const auto noField = runVolflow("mesh convert " + quoted(dir / "box.off") + " -o " +
                                  quoted(dir / "x.vtu") + " --field pressure");
  EXPECT_EQ(noField.exitCode, kDataError);
  EXPECT_NE(noField.output.find("--field"), std::string::npos) << noField.output;
}

TEST(CliMesh, FailuresNeverClobberTheOutput) {
  const auto dir = test::scratchDir("clobber");
  const auto out = dir / "out.vtu";
  std::ofstream(out) << "precious";
  const auto bad = dir / "bad.off";
  std::ofstream(bad) << "4 1\n0 0 0 1\n1 0 0 1\n0 1 0 1\n0 0 1 1\n0 1 2 9\n";  // index 9 of 4
  const auto r = runVolflow("mesh subdivide " + quoted(bad) + " -o " + quoted(out));
  EXPECT_EQ(r.exitCode, kDataError) << r.output;
  EXPECT_EQ(readText(out), "precious");
  const auto c = runVolflow("mesh convert " + quoted(dir / "missing.off") + " -o " + quoted(out));
  EXPECT_EQ(c.exitCode, kDataError) << c.output;
  EXPECT_EQ(readText(out), "precious");
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos)
        << "temporary left behind: " << entry.path();
  }
}

TEST(CliMesh, UsageErrors) {
  const auto dir = test::scratchDir("usage");
  const TetMesh box = makeBoxMesh({0, 0, 0}, {1, 1, 1}, {1, 1, 1}, 6, 0.0, {0, 0, 0});
  writeOffMesh(box, dir / "box.off");
  const std::string in = quoted(dir / "box.off");
  EXPECT_EQ(runVolflow("mesh").exitCode, kUsageError);
  EXPECT_EQ(runVolflow("mesh subdivide " + in).exitCode, kUsageError);  // no -o
  EXPECT_EQ(
      runVolflow("mesh subdivide " + in + " -o " + quoted(dir / "a.vtu") + " --levels -1").exitCode,
      kUsageError);
  EXPECT_EQ(runVolflow("mesh convert " + in + " -o " + quoted(dir / "a.png")).exitCode,
            kUsageError);
  EXPECT_EQ(runVolflow("mesh convert " + in + " -o " + quoted(dir / "a.vtu") + " --q " +
                       quoted(dir / "q.bin"))
                .exitCode,
            kUsageError);
  const auto meshHelp = runVolflow("mesh --help");
  EXPECT_EQ(meshHelp.exitCode, kOk) << meshHelp.output;
  EXPECT_NE(meshHelp.output.find("subdivide"), std::string::npos) << meshHelp.output;
  for (const char* help : {"mesh subdivide --help", "mesh convert --help"}) {
    const auto r = runVolflow(help);
    EXPECT_EQ(r.exitCode, kOk) << help << "\n" << r.output;
    EXPECT_NE(r.output.find("--output"), std::string::npos) << help << "\n" << r.output;
  }
}

}  // namespace
}  // namespace vf
