// `volflow bench` end to end on a tiny config: records, CSV, failures, resume, dry run, isolation.
// Nothing here depends on timing; only the presence and consistency of the results is checked.
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"

namespace vf {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Two scenes x two methods. "bricks" on a mesh always fails in the factory, and the spx-file
// scene points at a file that does not exist, so its points are skipped: whatever the state of
// the other methods, the harness must record all four and go on.
constexpr const char* kConfig = R"({
  "name": "harness-test",
  "warmup": 0,
  "repeats": 1,
  "scenes": [
    {"name": "spx", "generator": "spx"},
    {"name": "absent", "generator": "spx-file", "path": "no-such-file.off"}
  ],
  "options": {"size": 16, "threads": 1},
  "points": [{"method": "reference"}, {"method": "bricks"}]
})";
constexpr std::size_t kPoints = 4;

fs::path writeConfig(const fs::path& dir, const std::string& text) {
  const fs::path path = dir / "config.json";
  std::ofstream(path) << text;
  return path;
}

std::string quoted(const fs::path& p) {
  return "\"" + p.string() + "\"";
}

std::vector<json> readJsonLines(const fs::path& path) {
  std::vector<json> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) out.push_back(json::parse(line));  // throws (fails the test) if torn
  }
  return out;
}

std::vector<std::string> readLines(const fs::path& path) {
  std::vector<std::string> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

test::CommandResult bench(const fs::path& config, const fs::path& out, const std::string& extra) {
  return test::runVolflow("bench " + quoted(config) + " -o " + quoted(out) + " --no-charts " +
                          extra);
}

TEST(BenchHarness, RecordsEveryPointAndGoesOnAfterFailures) {
  const fs::path dir = test::scratchDir("bench");
  const fs::path config = writeConfig(dir, kConfig);
  const fs::path out = dir / "out";
  const auto run = bench(config, out, "");
  ASSERT_EQ(run.exitCode, 0) << run.output;

  const auto records = readJsonLines(out / "results.jsonl");
  ASSERT_EQ(records.size(), kPoints) << run.output;
  std::set<std::string> ids;
  for (const auto& r : records) {
    ids.insert(r.at("point").get<std::string>());
    EXPECT_EQ(r.at("point").get<std::string>().size(), 16u);
    for (const char* key : {"cpu", "logical_cores", "memory_bytes", "compiler", "build_type"}) {
      EXPECT_TRUE(r.at("machine").contains(key)) << key;
    }
    EXPECT_EQ(r.at("width"), 16);
    EXPECT_EQ(r.at("threads"), 1);
    const std::string scene = r.at("scene");
    const std::string method = r.at("settings").at("method");
    const std::string status = r.at("status");
    if (scene == "absent") {
      EXPECT_EQ(status, "skipped");
      EXPECT_NE(r.at("error").get<std::string>().find("no-such-file.off"), std::string::npos);
    } else if (method == "bricks") {
      EXPECT_EQ(status, "failed");
      EXPECT_NE(r.at("error").get<std::string>().find("bricks"), std::string::npos);
    } else if (status == "ok") {
      // The reference method measured against its own cached image: renderers are
      // deterministic, so the error is exactly zero.
      EXPECT_EQ(r.at("params").at("method"), "reference");
      EXPECT_EQ(r.at("repeats"), 1);
      EXPECT_TRUE(r.at("frame_seconds").contains("median"));
      EXPECT_TRUE(r.at("memory").contains("peak_bytes"));
      ASSERT_TRUE(r.contains("accuracy")) << r.dump();
      EXPECT_EQ(r.at("accuracy").at("rmse").get<double>(), 0.0);
      EXPECT_EQ(r.at("accuracy").at("max_abs").get<double>(), 0.0);
      const fs::path cached =
          out / "reference-cache" / (r.at("accuracy").at("reference").get<std::string>() + ".exr");
      EXPECT_TRUE(fs::exists(cached));
    } else {
      // The reference method may not be built yet; its failure must be recorded like any other.
      EXPECT_EQ(status, "failed");
      EXPECT_FALSE(r.at("error").get<std::string>().empty());
    }
  }
  EXPECT_EQ(ids.size(), kPoints);

  const auto csv = readLines(out / "results.csv");
  ASSERT_EQ(csv.size(), kPoints + 1);
  EXPECT_EQ(csv[0].rfind("point,status,config,experiment,scene,", 0), 0u) << csv[0];
  for (std::size_t i = 1; i < csv.size(); ++i) {
    EXPECT_TRUE(ids.count(csv[i].substr(0, csv[i].find(',')))) << csv[i];
  }
  EXPECT_TRUE(fs::exists(out / "machine.json"));
}

TEST(BenchHarness, ResumeSkipsFinishedPointsRetriesFailedOnesAndSurvivesATornLine) {
  const fs::path dir = test::scratchDir("bench");
  const fs::path config = writeConfig(dir, kConfig);
  const fs::path out = dir / "out";
  ASSERT_EQ(bench(config, out, "").exitCode, 0);
  const auto first = readJsonLines(out / "results.jsonl");
  ASSERT_EQ(first.size(), kPoints);

  const auto refused = bench(config, out, "");
  EXPECT_EQ(refused.exitCode, 2) << refused.output;
  EXPECT_NE(refused.output.find("--resume"), std::string::npos) << refused.output;

  const auto resumed = bench(config, out, "--resume");
  ASSERT_EQ(resumed.exitCode, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("0 of 4 points to run"), std::string::npos) << resumed.output;
  EXPECT_EQ(readJsonLines(out / "results.jsonl").size(), kPoints);

  std::size_t notOk = 0;
  for (const auto& r : first) notOk += r.at("status") != "ok";
  const auto retried = bench(config, out, "--retry-failed");
  ASSERT_EQ(retried.exitCode, 0) << retried.output;
  EXPECT_EQ(readJsonLines(out / "results.jsonl").size(), kPoints + notOk);
  EXPECT_EQ(readLines(out / "results.csv").size(), kPoints + 1);  // the latest record per point

  // A crash can tear the last line; resuming warns about it, and new records start on a line of
  // their own so that only the torn one is lost.
  std::ofstream(out / "results.jsonl", std::ios::app) << R"({"point": "0123", "stat)";
  const auto torn = bench(config, out, "--retry-failed");
  ASSERT_EQ(torn.exitCode, 0) << torn.output;
  EXPECT_NE(torn.output.find("torn"), std::string::npos) << torn.output;
  std::size_t whole = 0;
  std::size_t broken = 0;
  for (const auto& line : readLines(out / "results.jsonl")) {
    (json::accept(line) ? whole : broken) += 1;
  }
  EXPECT_EQ(broken, 1u);
  EXPECT_EQ(whole, kPoints + 2 * notOk);
  EXPECT_EQ(readLines(out / "results.csv").size(), kPoints + 1);
}

TEST(BenchHarness, DryRunListsTheCrossProductWithoutRunning) {
  const fs::path dir = test::scratchDir("bench");
  const fs::path config = writeConfig(dir, R"({
    "scenes": [{"name": "spx", "generator": "spx"}],
    "options": {"size": "24x16"},
    "points": [{"method": "zsweep"}, {"method": "raycast"}],
    "grid": {"threads": [1, 2], "tiles": ["4x4", "8x8"]}
  })");
  const fs::path out = dir / "out";
  const auto run = bench(config, out, "--dry-run");
  ASSERT_EQ(run.exitCode, 0) << run.output;
  EXPECT_FALSE(fs::exists(out));
  // 2 points x 2 thread counts x 2 tilings, each listed on a line starting with its number.
  std::istringstream lines(run.output);
  std::string line;
  std::size_t listed = 0;
  while (std::getline(lines, line)) {
    if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0])) &&
        line.find("spx 24x16") != std::string::npos) {
      ++listed;
    }
  }
  EXPECT_EQ(listed, 8u) << run.output;
}

TEST(BenchHarness, ConfigErrorsNameTheKey) {
  const fs::path dir = test::scratchDir("bench");
  const fs::path config = writeConfig(dir, R"({
    "scenes": [{"name": "spx", "generator": "spx"}],
    "grid": {"metod": ["zsweep"]}
  })");
  const auto run = bench(config, dir / "out", "--dry-run");
  EXPECT_EQ(run.exitCode, 1) << run.output;
  EXPECT_NE(run.output.find("metod"), std::string::npos) << run.output;
}

TEST(BenchHarness, IsolatedPointsAreRecordedByTheChild) {
  const fs::path dir = test::scratchDir("bench");
  const fs::path config = writeConfig(dir, R"({
    "warmup": 0, "repeats": 1,
    "scenes": [{"name": "spx", "generator": "spx"}],
    "options": {"size": 8, "threads": 1},
    "points": [{"method": "bricks"}]
  })");
  const fs::path out = dir / "out";
  const auto run = bench(config, out, "--isolate --timeout 120");
  ASSERT_EQ(run.exitCode, 0) << run.output;
  const auto records = readJsonLines(out / "results.jsonl");
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].at("status"), "failed");
  EXPECT_NE(records[0].at("error").get<std::string>().find("bricks"), std::string::npos);
}

TEST(BenchHarness, PeerNamesAreValidated) {
  const fs::path dir = test::scratchDir("bench");
  const fs::path config = writeConfig(dir, R"({
    "scenes": [{"name": "spx", "generator": "spx"}],
    "points": [{"peer": "vtk-nope"}]
  })");
  const auto run = bench(config, dir / "out", "--dry-run");
  EXPECT_EQ(run.exitCode, 1) << run.output;
  EXPECT_NE(run.output.find("peer"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("vtk-zsweep"), std::string::npos) << run.output;
}

// The VTK peers (bench/peers/vtk_peer.py) on a small mesh and a small volume: recorded as skipped
// where python3-vtk9 (or a display / xvfb-run) is missing, else their images must match the exact
// reference. Bounds: the errors measured here (VTK 9.1, Mesa llvmpipe, 8-bit frame buffer) with
// 1.5x margin. The projected-tetrahedra mapper integrates each tet in closed form, so its 0.0024
// pins the camera and the transfer-function conventions (a half-pixel offset gives 7x more); the
// others carry VTK's own errors (ZSWEEP 0.053 and the Bunyk ray caster 0.028 on this small mesh,
// 0.010 and 0.006 on the real SPX at 96x80; fixed point 0.035 on a 24^3 volume).
TEST(BenchHarness, VtkPeersMatchTheReferenceWhenInstalled) {
  const fs::path dir = test::scratchDir("bench");
  const fs::path config = writeConfig(dir, R"({
    "warmup": 1, "repeats": 1,
    "scenes": [{"name": "spx", "generator": "spx"},
               {"name": "ml", "generator": "marschner-lobb", "n": 24}],
    "options": {"size": "48x40", "threads": 1},
    "experiments": [
      {"name": "mesh", "scenes": ["spx"],
       "points": [{"peer": "vtk-zsweep", "peer_integrator": "linear"},
                  {"peer": "vtk-ug-raycast", "peer_integrator": "linear"},
                  {"peer": "vtk-projected-tetrahedra"}]},
      {"name": "volume", "scenes": ["ml"], "options": {"step": 0.25},
       "points": [{"peer": "vtk-fixed-point"}]}
    ]
  })");
  const fs::path out = dir / "out";
  const auto run = bench(config, out, "");
  ASSERT_EQ(run.exitCode, 0) << run.output;
  const auto records = readJsonLines(out / "results.jsonl");
  ASSERT_EQ(records.size(), 4u);
  const std::map<std::string, double> kRmseBound = {{"vtk-zsweep", 0.08},
                                                    {"vtk-ug-raycast", 0.045},
                                                    {"vtk-projected-tetrahedra", 0.0036},
                                                    {"vtk-fixed-point", 0.053}};
  std::string skipped;
  for (const auto& r : records) {
    const std::string peer = r.at("settings").at("peer");
    if (r.at("status") == "skipped") {
      skipped += peer + ": " + r.at("error").get<std::string>() + "; ";
      continue;
    }
    ASSERT_EQ(r.at("status"), "ok") << r.dump();
    EXPECT_EQ(r.at("params").at("method"), peer);
    EXPECT_EQ(r.at("nonfinite_pixels"), 0);
    ASSERT_TRUE(r.contains("accuracy")) << r.dump();
    const double rmse = r.at("accuracy").at("rmse");
    std::cout << peer << " (" << r.at("peer").at("mapper_class").get<std::string>() << "): rmse "
              << rmse << ", max abs " << r.at("accuracy").at("max_abs") << "\n";
    EXPECT_LT(rmse, kRmseBound.at(peer)) << peer;
  }
  if (!skipped.empty()) {
    // The CI installs the peers (scripts/install-deps.sh) and sets VF_REQUIRE_PEERS=1.
    if (test::requiredByEnvironment("VF_REQUIRE_PEERS")) FAIL() << "peers skipped: " << skipped;
    GTEST_SKIP() << "peers skipped: " << skipped;
  }
}

}  // namespace
}  // namespace vf
