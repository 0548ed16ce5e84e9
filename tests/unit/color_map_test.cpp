// ParaView colour maps: colour-space conversions, the interpolation in each space against
// published values, opacity midpoint and sharpness as vtkPiecewiseFunction shapes them, preset
// JSON, and the nodes a TransferFunction gets from a map.
#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "engine/color_map.h"
#include "engine/error.h"
#include "engine/transfer_function.h"

namespace vf {
namespace {

double maxDifference(const glm::dvec3& a, const glm::dvec3& b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)});
}

std::string errorOf(const std::string& json, const std::string& name = "") {
  try {
    parseColorMapText(json, "preset.json", name);
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

TEST(ColorMap, LabConversionMatchesTheCieValues) {
  // sRGB primaries and white in CIELAB (D65): the standard published values.
  const glm::dvec3 red = rgbToLab({1, 0, 0});
  EXPECT_NEAR(red.x, 53.24, 0.05);
  EXPECT_NEAR(red.y, 80.09, 0.1);
  EXPECT_NEAR(red.z, 67.20, 0.1);
  const glm::dvec3 white = rgbToLab({1, 1, 1});
  EXPECT_NEAR(white.x, 100.0, 0.01);
  EXPECT_NEAR(white.y, 0.0, 0.05);
  EXPECT_NEAR(white.z, 0.0, 0.05);
  for (const glm::dvec3 c :
       {glm::dvec3(0.2, 0.5, 0.9), glm::dvec3(0.9, 0.8, 0.1), glm::dvec3(0.01, 0.02, 0.03)}) {
    EXPECT_LT(maxDifference(labToRgb(rgbToLab(c)), c), 1e-3);
  }
}

TEST(ColorMap, LabInterpolationIsPerceptual) {
  // Halfway from black to white in Lab is L* = 50, which is sRGB 0.4663 (118 of 255), not 0.5.
  ColorMap map;
  map.space = ColorSpace::Lab;
  map.color = {{0.0, {0, 0, 0}}, {1.0, {1, 1, 1}}};
  const glm::dvec3 mid = map.colorAt(0.5);
  EXPECT_NEAR(mid.r, 0.4663, 5e-4);
  EXPECT_NEAR(mid.g, 0.4663, 5e-4);
  EXPECT_NEAR(mid.b, 0.4663, 5e-4);
  map.space = ColorSpace::Rgb;
  EXPECT_NEAR(map.colorAt(0.5).g, 0.5, 1e-12);
}

TEST(ColorMap, CoolToWarmMatchesMorelandsTable) {
  // Moreland, "Diverging Color Maps for Scientific Visualization" (2009), the cool-warm map in
  // 8-bit RGB at 33 evenly spaced values. ParaView's preset has the same ends and mid grey.
  const int table[33][3] = {
      {59, 76, 192},   {68, 90, 204},   {77, 104, 215},  {87, 117, 225},  {98, 130, 234},
      {108, 142, 241}, {119, 154, 247}, {130, 165, 251}, {141, 176, 254}, {152, 185, 255},
      {163, 194, 255}, {174, 201, 253}, {184, 208, 249}, {194, 213, 244}, {204, 217, 238},
      {213, 219, 230}, {221, 221, 221}, {229, 216, 209}, {236, 211, 197}, {241, 204, 185},
      {245, 196, 173}, {247, 187, 160}, {247, 177, 148}, {247, 166, 135}, {244, 154, 123},
      {241, 141, 111}, {236, 127, 99},  {229, 112, 88},  {222, 96, 77},   {213, 80, 66},
      {203, 62, 56},   {192, 40, 47},   {180, 4, 38}};
  const ColorMap map = builtInColorMap("Cool to Warm");
  EXPECT_EQ(map.space, ColorSpace::Diverging);
  for (int i = 0; i < 33; ++i) {
    const glm::dvec3 c = 255.0 * map.colorAt(i / 32.0);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(c[k], table[i][k], 1.5) << "entry " << i << " channel " << k;
    }
  }
}

TEST(ColorMap, DivergingBetweenCloseColoursIsNearlyLinear) {
  // Viridis is a Diverging preset of 256 close points: between two of them the diverging
  // interpolation stays within a hair of the straight line (no white inserted).
  const ColorMap map = builtInColorMap("Viridis (matplotlib)");
  ASSERT_EQ(map.color.size(), 256u);
  for (std::size_t i = 1; i < map.color.size(); i += 17) {
    const auto& a = map.color[i - 1];
    const auto& b = map.color[i];
    EXPECT_LT(maxDifference(map.colorAt(0.5 * (a.x + b.x)), 0.5 * (a.rgb + b.rgb)), 2e-3) << i;
  }
  // Where hue crosses +-pi (teal to green, near 0.55) it takes the short way: no jump at a point.
  for (std::size_t i = 1; i + 1 < map.color.size(); ++i) {
    const double x = map.color[i].x;
    EXPECT_LT(maxDifference(map.colorAt(x - 1e-9), map.colorAt(x)), 1e-4) << x;
  }
  // The control points themselves come back exactly: matplotlib's viridis at 0 and 1.
  EXPECT_LT(maxDifference(map.colorAt(0.0), {0.267004, 0.004874, 0.329415}), 1e-9);
  EXPECT_LT(maxDifference(map.colorAt(1.0), {0.993248, 0.906157, 0.143936}), 1e-9);
}

TEST(ColorMap, RgbPresetsInterpolateLinearly) {
  const ColorMap blackBody = builtInColorMap("Black-Body Radiation");
  EXPECT_LT(maxDifference(blackBody.colorAt(0.6), {0.901960784314, 0.450980392157, 0.0}), 1e-9);
  EXPECT_LT(maxDifference(builtInColorMap("Grayscale").colorAt(0.25), glm::dvec3(0.25)), 1e-12);
  EXPECT_EQ(builtInColorMap("Rainbow Uniform").color.size(), 43u);
  EXPECT_EQ(builtInColorMap("Inferno (matplotlib)").color.size(), 256u);
  // Outside the points the ends hold.
  EXPECT_EQ(blackBody.colorAt(-5.0), blackBody.color.front().rgb);
  EXPECT_EQ(blackBody.colorAt(5.0), blackBody.color.back().rgb);
}

TEST(ColorMap, UnknownPresetNameListsTheKnownOnes) {
  try {
    builtInColorMap("Jet");
    FAIL() << "no error";
  } catch (const DataError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("'Jet'"), std::string::npos) << message;
    EXPECT_NE(message.find("Inferno (matplotlib)"), std::string::npos) << message;
  }
  EXPECT_EQ(builtInColorMapNames().size(), 6u);
}

TEST(ColorMap, OpacityMidpointAndSharpnessShapeTheSegment) {
  ColorMap map;
  map.color = {{0, {1, 1, 1}}};
  // Midpoint 0.25, sharpness 0: half the way up at a quarter, then linear to the end.
  map.opacity = {{0.0, 0.2, 0.25, 0.0}, {1.0, 0.8}};
  EXPECT_NEAR(map.opacityAt(0.25), 0.5, 1e-12);
  EXPECT_NEAR(map.opacityAt(0.625), 0.65, 1e-12);
  // Sharpness 0.5 at the middle: the Hermite curve (values from vtkPiecewiseFunction's formula
  // worked by hand).
  map.opacity = {{0.0, 0.0, 0.5, 0.5}, {1.0, 1.0}};
  EXPECT_NEAR(map.opacityAt(0.25), 0.0039973259, 1e-9);
  EXPECT_NEAR(map.opacityAt(0.5), 0.5, 1e-12);
  EXPECT_NEAR(map.opacityAt(0.75), 0.9960026741, 1e-9);
  // Sharpness 1: a step at the midpoint.
  map.opacity = {{0.0, 0.0, 0.3, 1.0}, {1.0, 1.0}};
  EXPECT_EQ(map.opacityAt(0.29), 0.0);
  EXPECT_EQ(map.opacityAt(0.31), 1.0);
}

TEST(ColorMap, NodesFollowTheMapOverTheDataRange) {
  const double lo = -3.0;
  const double hi = 7.0;
  for (const std::string& name : builtInColorMapNames()) {
    const ColorMap map = builtInColorMap(name);
    const std::vector<ColorNode> nodes = map.colorNodes(lo, hi);
    ASSERT_GE(nodes.size(), 2u) << name;
    EXPECT_EQ(nodes.front().scalar, lo);
    EXPECT_EQ(nodes.back().scalar, hi);
    const TransferFunction tf(nodes, {{lo, 1.0}}, 1.0);
    const double x0 = map.color.front().x;
    const double x1 = map.color.back().x;
    double worst = 0.0;
    for (int i = 0; i <= 2000; ++i) {
      const double t = i / 2000.0;
      worst = std::max(
          worst, maxDifference(tf.color(lo + t * (hi - lo)), map.colorAt(x0 + t * (x1 - x0))));
    }
    EXPECT_LT(worst, 2.0 / 1024) << name;
  }
  // An RGB map needs no more nodes than its points.
  EXPECT_EQ(builtInColorMap("Rainbow Uniform").colorNodes(lo, hi).size(), 43u);
  // A diverging map with three points is sampled finer.
  EXPECT_GT(builtInColorMap("Cool to Warm").colorNodes(lo, hi).size(), 8u);
}

TEST(ColorMap, OpacityNodesFollowSharpSegmentsAndSteps) {
  ColorMap map;
  map.color = {{0, {1, 1, 1}}};
  map.opacity = {{0.0, 0.0, 0.5, 0.7}, {0.5, 1.0, 0.3, 1.0}, {1.0, 0.2}};
  const std::vector<OpacityNode> nodes = map.opacityNodes(10.0, 20.0);
  std::vector<ColorNode> color = {{10.0, {1, 1, 1}}};
  const TransferFunction tf(color, nodes, 1.0);
  for (int i = 0; i <= 1000; ++i) {
    const double t = i / 1000.0;
    if (std::abs(t - 0.65) < 1e-3) continue;  // the step itself
    EXPECT_NEAR(tf.opacity(10.0 + 10.0 * t), map.opacityAt(t), 2.0 / 1024) << t;
  }
}

TEST(ColorMap, PresetJsonAsParaViewExportsIt) {
  const std::string text = R"([
    {"ColorSpace": "Lab", "Name": "mine", "Creator": "someone", "NanColor": [1, 0, 0],
     "RGBPoints": [-1, 0, 0, 1,  0, 1, 1, 1,  0, 1, 0.5, 0,  2, 1, 0, 0],
     "Points": [-1, 0, 0.5, 0,  2, 0.8, 0.5, 0]}
  ])";
  const ColorMap map = parseColorMapText(text, "preset.json");
  EXPECT_EQ(map.name, "mine");
  EXPECT_EQ(map.space, ColorSpace::Lab);
  ASSERT_EQ(map.color.size(), 4u);
  ASSERT_EQ(map.opacity.size(), 2u);
  // The repeated 0 is a jump: left of it white, right of it orange.
  EXPECT_LT(maxDifference(map.colorAt(0.0), {1, 0.5, 0}), 1e-4);  // through Lab and back
  EXPECT_LT(maxDifference(map.colorAt(-1e-9), {1, 1, 1}), 1e-4);
  const auto nodes = map.colorNodes(0.0, 3.0);
  for (std::size_t i = 1; i < nodes.size(); ++i) EXPECT_LT(nodes[i - 1].scalar, nodes[i].scalar);
  const auto opacity = map.opacityNodes(0.0, 3.0);
  ASSERT_EQ(opacity.size(), 2u);
  EXPECT_EQ(opacity.back().opacity, 0.8);
}

TEST(ColorMap, BadPresetsNameTheKey) {
  const auto has = [](const std::string& message, const std::string& text) {
    return message.find(text) != std::string::npos && message.rfind("preset.json", 0) == 0;
  };
  EXPECT_TRUE(
      has(errorOf(R"({"ColorSpace": "HSV", "RGBPoints": [0, 1, 1, 1]})"), "key 'ColorSpace'"));
  EXPECT_TRUE(has(errorOf(R"({"RGBPoints": [0, 1, 1]})"), "key 'RGBPoints'"));
  EXPECT_TRUE(has(errorOf(R"({"RGBPoints": [0, 1, 1, 1.5]})"), "key 'RGBPoints[0]'"));
  EXPECT_TRUE(has(errorOf(R"({"RGBPoints": [1, 1, 1, 1, 0, 0, 0, 0]})"), "RGBPoints[4]"));
  EXPECT_TRUE(has(errorOf(R"({"IndexedColors": [1, 0, 0]})"), "IndexedColors"));
  EXPECT_TRUE(has(errorOf(R"({"RGBPoints": [0, 1, 1, 1], "Points": [0, 1, 2, 0]})"),
                  "key 'Points[0]': midpoint"));
  EXPECT_TRUE(has(errorOf(R"([{"Name": "a", "RGBPoints": [0, 1, 1, 1]},
                              {"Name": "b", "RGBPoints": [0, 0, 0, 0]}])"),
                  "'a', 'b'"));
  EXPECT_TRUE(
      has(errorOf(R"([{"Name": "a", "RGBPoints": [0, 1, 1, 1]}])", "c"), "no preset named 'c'"));
  EXPECT_TRUE(has(errorOf("[1, 2"), "invalid JSON"));
  // Several presets, one picked by name.
  const ColorMap b = parseColorMapText(R"([{"Name": "a", "RGBPoints": [0, 1, 1, 1]},
                                           {"Name": "b", "RGBPoints": [0, 0, 0, 0]}])",
                                       "preset.json", "b");
  EXPECT_EQ(b.name, "b");
}

}  // namespace
}  // namespace vf
