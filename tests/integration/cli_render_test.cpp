// `volflow render` and `volflow compare` end to end: outputs, exit codes, errors naming the key,
// and the promise that a failed run writes nothing and clobbers nothing.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/image_io.h"
#include "engine/render_options.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

using test::runVolflow;

std::string quoted(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

std::string readText(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// One tet with a scalar per vertex: enough for a scene that parses and renders.
std::filesystem::path writeTinyMesh(const std::filesystem::path& dir) {
  const auto path = dir / "tet.off";
  std::ofstream(path) << "4 1\n0 0 0 0\n1 0 0 1\n0 1 0 0.5\n0 0 1 0.2\n0 1 2 3\n";
  return path;
}

const char* kGoodTf =
    R"("transfer_function": {"color": [[0, 1, 0, 0], [1, 0, 0, 1]],
        "opacity": [[0, 0.5], [1, 2.0]], "unit_distance": 0.5})";
const char* kGoodCamera =
    R"("camera": {"position": [0.3, 0.3, 4], "focal_point": [0.3, 0.3, 0], "view_up": [0, 1, 0]})";

std::filesystem::path writeScene(const std::filesystem::path& dir, const std::string& name,
                                 const std::string& body) {
  const auto path = dir / name;
  std::ofstream(path) << "{\"mesh\": \"tet.off\", " << body << "}";
  return path;
}

TEST(CliRender, BuiltInSceneToPngAndExrWithStats) {
  const auto dir = test::scratchDir("builtin");
  const auto png = dir / "out.png";
  const auto exr = dir / "out.exr";
  const auto stats = dir / "stats.json";
  auto r = runVolflow("render --method reference --size 48x40 -o " + quoted(png) + " --stats " +
                      quoted(stats));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  r = runVolflow("render --method reference --size 48x40 --threads 1 -o " + quoted(exr));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const Image a = readImage(png);
  const Image b = readImage(exr);
  EXPECT_EQ(a.width, 48);
  EXPECT_EQ(a.height, 40);
  // The built-in mesh is in view: some pixel is visibly opaque.
  float maxAlpha = 0;
  for (const auto& p : b.pixels) maxAlpha = std::max(maxAlpha, p.a);
  EXPECT_GT(maxAlpha, 0.1f);
  // The PNG is the EXR quantized to 8 bits (image_io.h: within 1 / 255).
  EXPECT_LE(compareImages(a, b, 0.0).overall.maxAbs, 1.0 / 255 + 1e-6);

  const auto j = nlohmann::json::parse(readText(stats));
  EXPECT_EQ(j["image"]["width"], 48);
  EXPECT_EQ(j["options"]["method"], "reference");
  ASSERT_EQ(j["frames"].size(), 1u);
  EXPECT_GT(j["frames"][0]["counts"]["segments"].get<long long>(), 0);
  EXPECT_TRUE(j["frames"][0]["seconds"].contains("trace"));
  EXPECT_TRUE(j["summary"].contains("tets_per_second"));
  EXPECT_GT(j["summary"]["peak_rss_bytes"].get<long long>(), 0);
  // Every option of the table, with the value the run used.
  ASSERT_EQ(j["options"].size(), renderOptionTable().size()) << j["options"].dump();
  for (const OptionSpec& spec : renderOptionTable()) {
    EXPECT_TRUE(j["options"].contains(spec.key)) << spec.key;
  }
  EXPECT_EQ(j["options"]["threads"], 0);
  EXPECT_EQ(j["options"]["bvh_quality"], "medium");
  EXPECT_EQ(j["options"]["vector_spans"], true);
}

TEST(CliRender, OrbitFramesAreNumberedAndTimed) {
  const auto dir = test::scratchDir("orbit");
  writeTinyMesh(dir);
  const auto scene = writeScene(dir, "s.json", std::string(kGoodTf) + ", " + kGoodCamera);
  const auto stats = dir / "stats.json";
  const auto r = runVolflow("render " + quoted(scene) +
                            " --method reference --size 16x16 --frames 3 --orbit 90 -o " +
                            quoted(dir / "f.png") + " --stats " + quoted(stats));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  for (const char* name : {"f_0000.png", "f_0001.png", "f_0002.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / name)) << name;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "f.png"));
  const auto j = nlohmann::json::parse(readText(stats));
  ASSERT_EQ(j["frames"].size(), 3u);
  for (const auto& f : j["frames"]) EXPECT_GE(f["latency_seconds"].get<double>(), 0.0);
  EXPECT_GT(j["summary"]["sustained_fps"].get<double>(), 0.0);
}

TEST(CliRender, BadScenesExitOneNamingTheKeyAndWriteNothing) {
  const auto dir = test::scratchDir("bad");
  writeTinyMesh(dir);
  const std::string tf = kGoodTf;
  const std::string cam = kGoodCamera;
  struct Case {
    const char* name;
    std::string body;
    const char* key;
  };
  const Case cases[] = {
      {"empty_tf", R"("transfer_function": {"color": [], "opacity": [[0, 1]], "unit_distance": 1})",
       "transfer_function.color"},
      {"unsorted",
       R"("transfer_function": {"color": [[0, 1, 1, 1]], "opacity": [[1, 1], [0, 1]], "unit_distance": 1})",
       "transfer_function.opacity"},
      {"negative",
       R"("transfer_function": {"color": [[0, 1, 1, 1]], "opacity": [[0, -0.5]], "unit_distance": 1})",
       "transfer_function.opacity"},
      {"unit_distance",
       R"("transfer_function": {"color": [[0, 1, 1, 1]], "opacity": [[0, 1]], "unit_distance": 0})",
       "transfer_function.unit_distance"},
      {"eye_on_focus",
       tf +
           R"(, "camera": {"position": [1, 2, 3], "focal_point": [1, 2, 3], "view_up": [0, 1, 0]})",
       "camera.focal_point"},
      {"up_parallel",
       tf +
           R"(, "camera": {"position": [0, 0, 5], "focal_point": [0, 0, 0], "view_up": [0, 0, 2]})",
       "camera.view_up"},
      {"zero_width", tf + ", " + cam + R"(, "image": {"width": 0, "height": 64})", "image.width"},
      {"giant_height", tf + ", " + cam + R"(, "image": {"width": 64, "height": 1000000})",
       "image.height"},
      {"unknown_key", tf + R"(, "colour": 1)", "colour"},
      {"render_option", tf + R"(, "render": {"integrator": "simpson"})", "render.integrator"},
  };
  for (const Case& c : cases) {
    const auto scene = writeScene(dir, std::string(c.name) + ".json", c.body);
    const auto out = dir / (std::string(c.name) + ".png");
    const auto r = runVolflow("render " + quoted(scene) + " --method reference -o " + quoted(out));
    EXPECT_EQ(r.exitCode, 1) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.key), std::string::npos) << c.name << ": " << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.name;
  }
  // Only the scenes and the mesh remain: no temporaries either.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    files += e.path().extension() == ".png" ? 1 : 0;
  }
  EXPECT_EQ(files, 0);
}

TEST(CliRender, CommandLineValuesAreValidatedToo) {
  const auto dir = test::scratchDir("flags");
  writeTinyMesh(dir);
  const auto scene = writeScene(dir, "s.json", std::string(kGoodTf) + ", " + kGoodCamera);
  const auto out = dir / "o.png";
  auto r = runVolflow("render " + quoted(scene) + " --size 0x64 -o " + quoted(out));
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find("image.width"), std::string::npos) << r.output;
  r = runVolflow("render " + quoted(scene) + " --integrator simpson -o " + quoted(out));
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find("integrator"), std::string::npos) << r.output;
  r = runVolflow("render " + quoted(scene) + " --size big -o " + quoted(out));
  EXPECT_EQ(r.exitCode, 2) << r.output;
  r = runVolflow("render " + quoted(scene) + " -o " + quoted(dir / "o.jpg"));
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
  r = runVolflow("render " + quoted(scene) + " --method reference --size 8x8 -o " + quoted(out));
  EXPECT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(out));
}

TEST(CliRender, FailedRenderDoesNotClobberExistingOutput) {
  const auto dir = test::scratchDir("clobber");
  writeTinyMesh(dir);
  const auto out = dir / "keep.png";
  std::ofstream(out) << "previous image";
  const auto bad = writeScene(dir, "bad.json", R"("transfer_function": {"color": []})");
  auto r = runVolflow("render " + quoted(bad) + " -o " + quoted(out));
  EXPECT_EQ(r.exitCode, 1) << r.output;
  // A method that refuses the data fails after the scene loaded.
  const auto good = writeScene(dir, "good.json", std::string(kGoodTf) + ", " + kGoodCamera);
  r = runVolflow("render " + quoted(good) + " --method bricks -o " + quoted(out));
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_EQ(readText(out), "previous image");
}

TEST(CliRender, AnOptionTheMethodDoesNotReadIsAUsageError) {
  const auto dir = test::scratchDir("unread");
  writeTinyMesh(dir);
  const auto out = dir / "o.png";
  const auto good = writeScene(dir, "s.json", std::string(kGoodTf) + ", " + kGoodCamera);
  auto r = runVolflow("render " + quoted(good) + " --bricks 2x2x2 -o " + quoted(out));
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("command line: key 'bricks': method 'zsweep'"), std::string::npos)
      << r.output;
  r = runVolflow("render " + quoted(good) +
                 " --method reference --option early_termination=0.5 -o " + quoted(out));
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("early_termination"), std::string::npos) << r.output;
  const auto scene = writeScene(dir, "unread.json",
                                std::string(kGoodTf) + ", " + kGoodCamera +
                                    R"(, "render": {"method": "reference", "tiles": "4x4"})");
  r = runVolflow("render " + quoted(scene) + " -o " + quoted(out));
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("unread.json: key 'render.tiles': method 'reference'"), std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
  // The same key is fine for a method that reads it.
  r = runVolflow("render " + quoted(scene) + " --method zsweep --size 8x8 -o " + quoted(out));
  EXPECT_EQ(r.exitCode, 0) << r.output;
}

TEST(CliRender, HelpAndBadFlags) {
  auto r = runVolflow("render --help");
  EXPECT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("--integrator"), std::string::npos);
  // The help lists every option of the table, the flagless ones under --option, with choices.
  for (const OptionSpec& spec : renderOptionTable()) {
    EXPECT_NE(r.output.find(spec.flag != nullptr ? spec.flag : spec.key), std::string::npos)
        << spec.key;
  }
  EXPECT_NE(r.output.find("exact | partial | preintegrated | midpoint"), std::string::npos);
  r = runVolflow("render --no-such-flag");
  EXPECT_EQ(r.exitCode, 2) << r.output;
  r = runVolflow("compare --help");
  EXPECT_EQ(r.exitCode, 0) << r.output;
}

// The program does not link OpenImageIO: image I/O is a module loaded on first use, and without it
// every command that needs no image still runs while one that writes an image fails clearly,
// writing nothing.
TEST(CliRender, WithoutTheImageModuleOnlyImageIoFails) {
  const auto dir = test::scratchDir("no_image_module");
  const auto copy = dir / "volflow";
  std::filesystem::copy_file(VF_VOLFLOW_EXE, copy,
                             std::filesystem::copy_options::overwrite_existing);
  const auto run = [&](const std::string& arguments) {
    return test::runCommand(quoted(copy) + " " + arguments + " 2>&1");
  };
  auto r = run("info --builtin");
  EXPECT_EQ(r.exitCode, 0) << r.output;
  const auto png = dir / "out.png";
  r = run("render --size 16x16 -o " + quoted(png));
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find("volflow_image_io.so not found"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find((dir / "volflow_image_io.so").string()), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(png));
}

TEST(CliCompare, PrintsJsonAndFailsOnSizeMismatch) {
  const auto dir = test::scratchDir("compare");
  Image a(4, 4);
  Image b = a;
  b.at(1, 1) = glm::vec4(0.5f);
  writeImage(a, dir / "a.exr");
  writeImage(b, dir / "b.exr");
  writeImage(Image(5, 4), dir / "c.exr");
  auto r = runVolflow("compare " + quoted(dir / "a.exr") + " " + quoted(dir / "a.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["psnr"], "inf");  // identical: JSON has no infinity
  EXPECT_EQ(j["rmse"], 0.0);
  r = runVolflow("compare " + quoted(dir / "a.exr") + " " + quoted(dir / "b.exr") +
                 " --tolerance 0.25 --diff " + quoted(dir / "d.png"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  j = nlohmann::json::parse(r.output);
  // One pixel off by 0.5 in all four channels: RMSE = sqrt(4 * 0.25 / 64) = 0.125.
  EXPECT_DOUBLE_EQ(j["rmse"].get<double>(), 0.125);
  EXPECT_DOUBLE_EQ(j["max_abs"].get<double>(), 0.5);
  EXPECT_EQ(j["pixels_over_tolerance"], 1);
  EXPECT_DOUBLE_EQ(j["channels"]["g"]["rmse"].get<double>(), 0.125);
  EXPECT_TRUE(std::filesystem::exists(dir / "d.png"));
  r = runVolflow("compare " + quoted(dir / "a.exr") + " " + quoted(dir / "c.exr"));
  EXPECT_EQ(r.exitCode, 1) << r.output;
}

}  // namespace
}  // namespace vf
