// `volflow render FILE` for a data file, and the ParaView-style flags: --field, --colormap,
// --opacity, --view, --azimuth, --elevation, --zoom, --background.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "engine/image_io.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

using test::runVolflow;

std::string quoted(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

std::filesystem::path writeTinyMesh(const std::filesystem::path& dir) {
  const auto path = dir / "tet.off";
  std::ofstream(path) << "4 1\n0 0 0 0\n1 0 0 1\n0 1 0 0.5\n0 0 1 0.2\n0 1 2 3\n";
  return path;
}

// An 8^3 float volume with a raw sidecar (.json): a volume that is named by a .json file.
std::filesystem::path writeTinyVolume(const std::filesystem::path& dir) {
  std::ofstream raw(dir / "v.raw", std::ios::binary);
  for (int k = 0; k < 8; ++k) {
    for (int j = 0; j < 8; ++j) {
      for (int i = 0; i < 8; ++i) {
        const float v = static_cast<float>(i + j + k) / 21.0f;
        raw.write(reinterpret_cast<const char*>(&v), sizeof v);
      }
    }
  }
  const auto path = dir / "v.json";
  std::ofstream(path) << R"({"file": "v.raw", "dims": [8, 8, 8], "type": "f32"})";
  return path;
}

double maxAbsDifference(const Image& a, const Image& b) {
  return compareImages(a, b, 0.0).overall.maxAbs;
}

TEST(CliDataFile, MeshAndVolumeRenderWithTheirOwnMethod) {
  const auto dir = test::scratchDir("data_file");
  const auto mesh = writeTinyMesh(dir);
  const auto volume = writeTinyVolume(dir);
  auto r = runVolflow("render " + quoted(mesh) + " --size 24x24 -o " + quoted(dir / "m.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("zsweep"), std::string::npos) << r.output;
  r = runVolflow("render " + quoted(volume) + " --size 24x24 -o " + quoted(dir / "v.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("bricks"), std::string::npos) << r.output;
  float maxAlpha = 0;
  for (const auto& p : readImage(dir / "v.exr").pixels) maxAlpha = std::max(maxAlpha, p.a);
  EXPECT_GT(maxAlpha, 0.05f);
  // --method still decides.
  r = runVolflow("render " + quoted(volume) + " --method reference --size 8x8 -o " +
                 quoted(dir / "r.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("reference"), std::string::npos) << r.output;
  // A scene naming the volume and no method renders with bricks too.
  const auto scene = dir / "scene.json";
  std::ofstream(scene) << R"({"volume": "v.json", "image": {"width": 8, "height": 8}})";
  r = runVolflow("render " + quoted(scene) + " -o " + quoted(dir / "s.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("bricks"), std::string::npos) << r.output;
  // A missing file is an error naming it.
  r = runVolflow("render " + quoted(dir / "nope.vtu") + " -o " + quoted(dir / "n.png"));
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_NE(r.output.find("nope.vtu"), std::string::npos) << r.output;
}

TEST(CliDataFile, ColorMapsAndOpacityChangeTheImage) {
  const auto dir = test::scratchDir("data_file_tf");
  const auto mesh = writeTinyMesh(dir);
  const std::string base = "render " + quoted(mesh) + " --size 32x32 --threads 1 ";
  auto r = runVolflow(base + "-o " + quoted(dir / "default.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  r = runVolflow(base + "--colormap 'Black-Body Radiation' -o " + quoted(dir / "bb.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  // The same preset from a file as ParaView exports it gives the same image, bit for bit.
  const auto preset = dir / "bb.json";
  std::ofstream(preset) << R"([{"ColorSpace": "RGB", "Name": "Black-Body Radiation",
      "RGBPoints": [0, 0, 0, 0, 0.4, 0.901960784314, 0, 0, 0.8, 0.901960784314, 0.901960784314, 0,
                    1, 1, 1, 1]}])";
  r = runVolflow(base + "--colormap " + quoted(preset) + " -o " + quoted(dir / "bb_file.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  r = runVolflow(base + "--opacity 0:0,1:2 -o " + quoted(dir / "op.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const Image plain = readImage(dir / "default.exr");
  const Image blackBody = readImage(dir / "bb.exr");
  EXPECT_GT(maxAbsDifference(plain, blackBody), 0.01);
  EXPECT_EQ(maxAbsDifference(blackBody, readImage(dir / "bb_file.exr")), 0.0);
  EXPECT_GT(maxAbsDifference(plain, readImage(dir / "op.exr")), 0.01);
  // A scene's {"preset": NAME} is the flag's equivalent.
  const auto scene = dir / "scene.json";
  std::ofstream(scene) << R"({"mesh": "tet.off", "image": {"width": 32, "height": 32},
      "transfer_function": {"preset": "Black-Body Radiation"}})";
  r = runVolflow("render " + quoted(scene) + " --threads 1 -o " + quoted(dir / "scene.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_EQ(maxAbsDifference(blackBody, readImage(dir / "scene.exr")), 0.0);
}

TEST(CliDataFile, CameraFlagsTurnAndZoomTheView) {
  const auto dir = test::scratchDir("data_file_camera");
  const auto mesh = writeTinyMesh(dir);
  const std::string base = "render " + quoted(mesh) + " --size 32x32 --threads 1 ";
  auto render = [&](const std::string& flags, const std::string& name) {
    const auto r = runVolflow(base + flags + " -o " + quoted(dir / name));
    EXPECT_EQ(r.exitCode, 0) << flags << ": " << r.output;
    return readImage(dir / name);
  };
  const Image plain = render("", "plain.exr");
  // The default camera frames the data from +z with y up, which is looking along -z.
  EXPECT_LT(maxAbsDifference(plain, render("--view -z", "minus_z.exr")), 1e-5);
  EXPECT_GT(maxAbsDifference(plain, render("--view +x", "plus_x.exr")), 0.01);
  // A full turn comes back (up to rounding of the rotation).
  EXPECT_LT(maxAbsDifference(plain, render("--azimuth 360", "turn.exr")), 1e-4);
  EXPECT_GT(maxAbsDifference(plain, render("--azimuth 40", "az.exr")), 0.01);
  EXPECT_GT(maxAbsDifference(plain, render("--elevation 40", "el.exr")), 0.01);
  // Zooming in covers more pixels.
  auto covered = [](const Image& image) {
    int n = 0;
    for (const auto& p : image.pixels) n += p.a > 0.01f ? 1 : 0;
    return n;
  };
  EXPECT_GT(covered(render("--zoom 2", "zoom.exr")), covered(plain));
}

TEST(CliDataFile, BackgroundFlattensThePngOnly) {
  const auto dir = test::scratchDir("data_file_background");
  const auto mesh = writeTinyMesh(dir);
  const std::string base = "render " + quoted(mesh) + " --size 16x16 --background '#ff8000' ";
  auto r = runVolflow(base + "-o " + quoted(dir / "b.png"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const Image png = readImage(dir / "b.png");
  for (const auto& p : png.pixels) ASSERT_EQ(p.a, 1.0f);
  // The corner shows the background itself.
  EXPECT_NEAR(png.at(0, 0).r, 1.0, 1e-6);
  EXPECT_NEAR(png.at(0, 0).g, 128 / 255.0, 1e-6);
  EXPECT_NEAR(png.at(0, 0).b, 0.0, 1e-6);
  r = runVolflow(base + "-o " + quoted(dir / "b.exr"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_EQ(readImage(dir / "b.exr").at(0, 0).a, 0.0f);
}

TEST(CliDataFile, BadFlagsExitTwoNamingTheFlag) {
  const auto dir = test::scratchDir("data_file_bad");
  const auto mesh = writeTinyMesh(dir);
  const auto out = dir / "o.png";
  struct Case {
    std::string flags;
    int exitCode;
    const char* text;
  };
  const Case cases[] = {
      {"--colormap Jet", 2, "--colormap"},
      {"--colormap " + quoted(dir / "missing.json"), 1, "missing.json"},
      {"--opacity 1:0.5,0:1", 2, "--opacity"},
      {"--opacity ramp:2", 2, "--opacity"},
      {"--view x", 2, "--view"},
      {"--zoom 0", 2, "--zoom"},
      {"--background purple", 2, "--background"},
      {"--background 1,0", 2, "--background"},
      {"--azimuth nan", 2, "--azimuth"},
      {"--field nope", 1, "nope"},
  };
  for (const Case& c : cases) {
    const auto r = runVolflow("render " + quoted(mesh) + " " + c.flags + " -o " + quoted(out));
    EXPECT_EQ(r.exitCode, c.exitCode) << c.flags << ": " << r.output;
    EXPECT_NE(r.output.find(c.text), std::string::npos) << c.flags << ": " << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.flags;
  }
}

}  // namespace
}  // namespace vf
