// `volflow mesh convert ... -o OUT.pvtu --pieces K` and `volflow info` on a .pvtu, through the
// real binary: the pieces, their ghost cells, the faces they share, a cracked partition, the
// refusals; and rendering a .pvtu on one node as its single file renders.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "engine/image_io.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

namespace fs = std::filesystem;
using test::runVolflow;

std::string quoted(const fs::path& p) {
  return "'" + p.string() + "'";
}

TEST(CliPvtu, ConvertWritesPiecesThatInfoDescribes) {
  const fs::path dir = test::scratchDir("cli_pvtu");
  const TetMesh mesh = makeSpxStyleMesh();
  writeVtuMesh(mesh, dir / "spx.vtu");
  auto r = runVolflow("mesh convert " + quoted(dir / "spx.vtu") + " -o " +
                      quoted(dir / "spx.pvtu") + " --pieces 3 --ghost-layer");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("in 3 piece(s) with a ghost layer"), std::string::npos) << r.output;
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(fs::exists(dir / "spx" / ("spx_" + std::to_string(k) + ".vtu")));
  }
  r = runVolflow("info " + quoted(dir / "spx.pvtu"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("tets: " + std::to_string(mesh.tetCount())), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("vertices: " + std::to_string(mesh.vertexCount())), std::string::npos);
  EXPECT_NE(r.output.find("pieces: 3 (ghost level 1)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ghost cells left out"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cracks between pieces: none"), std::string::npos) << r.output;

  r = runVolflow("info --json " + quoted(dir / "spx.pvtu"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  ASSERT_EQ(j["pieces"]["list"].size(), 3u);
  std::size_t tets = 0;
  for (const auto& piece : j["pieces"]["list"]) tets += piece["tets"].get<std::size_t>();
  EXPECT_EQ(tets, mesh.tetCount());
  EXPECT_GT(j["pieces"]["shared_faces"].get<std::size_t>(), 0u);
  EXPECT_TRUE(j["pieces"]["cracks"].empty());
}

TEST(CliPvtu, InfoReportsACrackedPartition) {
  const fs::path dir = test::scratchDir("cli_pvtu_crack");
  writePvtuMesh(makeSpxStyleMesh(), dir / "spx.pvtu", PvtuWriteOptions{2, false});
  // Piece 1's points that piece 0 also has move a little: the shared faces no longer match.
  const PvtuIndex index = readPvtuIndex(dir / "spx.pvtu");
  const TetMesh first = readPvtuPiece(index, 0);
  TetMesh second = readPvtuPiece(index, 1);
  std::set<std::array<float, 3>> shared;
  for (const glm::vec3& p : first.positions) shared.insert({p.x, p.y, p.z});
  for (glm::vec3& p : second.positions) {
    if (shared.count({p.x, p.y, p.z}) > 0) p.y += 1e-6f * (1.0f + std::abs(p.y));
  }
  writeVtuMesh(second, index.pieces[1]);
  const auto r = runVolflow("info " + quoted(dir / "spx.pvtu"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("cracks between pieces: pieces 0 and 1: "), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("faces whose points do not match"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("faces shared by pieces: 0"), std::string::npos) << r.output;
}

TEST(CliPvtu, PieceOptionsNeedAPvtuOutput) {
  const fs::path dir = test::scratchDir("cli_pvtu_refuse");
  writeVtuMesh(makeSpxStyleMesh(), dir / "spx.vtu");
  const auto r = runVolflow("mesh convert " + quoted(dir / "spx.vtu") + " -o " +
                            quoted(dir / "out.vtu") + " --pieces 3");
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("need a .pvtu output"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out.vtu"));
}

TEST(CliPvtu, APvtuRendersAsItsSingleFileOnOneNode) {
  const fs::path dir = test::scratchDir("cli_pvtu_render");
  const TetMesh mesh = makeSpxStyleMesh();
  writeVtuMesh(mesh, dir / "spx.vtu");
  writePvtuMesh(mesh, dir / "spx.pvtu", PvtuWriteOptions{4, true});
  auto r =
      runVolflow("render " + quoted(dir / "spx.vtu") + " --size 48x40 -o " + quoted(dir / "a.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  r = runVolflow("render " + quoted(dir / "spx.pvtu") + " --size 48x40 -o " +
                 quoted(dir / "b.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const Image a = readImage(dir / "a.exr"), b = readImage(dir / "b.exr");
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  double most = 0.0, alpha = 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    alpha += a.pixels[i].a;
    for (int c = 0; c < 4; ++c) {
      most = std::max(most, static_cast<double>(std::abs(a.pixels[i][c] - b.pixels[i][c])));
    }
  }
  EXPECT_GT(alpha, 50.0);
  EXPECT_LE(most, 1e-6);  // the same cells; only their ids and order differ
}

}  // namespace
}  // namespace vf
