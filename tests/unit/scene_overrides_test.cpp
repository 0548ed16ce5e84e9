// Scene-level settings ParaView users name: camera turns (vtkCamera's azimuth, elevation, zoom and
// ParaView's view directions), transfer functions from presets, the method following the data.
#include <cmath>
#include <string>

#include <algorithm>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "datasets/scene_loader.h"
#include "datasets/scene_overrides.h"
#include "engine/error.h"
#include "engine/scene.h"

namespace vf {
namespace {

void expectNear(const glm::dvec3& a, const glm::dvec3& b, double tolerance = 1e-12) {
  EXPECT_NEAR(a.x, b.x, tolerance);
  EXPECT_NEAR(a.y, b.y, tolerance);
  EXPECT_NEAR(a.z, b.z, tolerance);
}

Camera cameraOnZ() {
  Camera c;
  c.position = {0, 0, 10};
  c.focalPoint = {0, 0, 0};
  c.viewUp = {0, 1, 0};
  return c;
}

TEST(SceneOverrides, AzimuthAndElevationTurnAboutTheFocalPoint) {
  SceneOverrides o;
  o.azimuthDeg = 90.0;
  // vtkCamera::Azimuth(90) from +z with y up goes to +x.
  Camera c = applyCameraOverrides(cameraOnZ(), o, {});
  expectNear(c.position, {10, 0, 0});
  expectNear(c.viewUp, {0, 1, 0});
  // Elevation(90) goes up to +y, and the view-up turns with it (to -z).
  o = {};
  o.elevationDeg = 90.0;
  c = applyCameraOverrides(cameraOnZ(), o, {});
  expectNear(c.position, {0, 10, 0});
  expectNear(c.viewUp, {0, 0, -1});
  // Both: azimuth first, then elevation about the new side axis.
  o.azimuthDeg = 90.0;
  o.elevationDeg = 45.0;
  c = applyCameraOverrides(cameraOnZ(), o, {});
  const double r = 10.0 / std::sqrt(2.0);
  expectNear(c.position, {r, r, 0});
  EXPECT_NEAR(glm::dot(c.viewUp, c.focalPoint - c.position), 0.0, 1e-9);
}

TEST(SceneOverrides, ViewDirectionsFrameTheBoundsAndZoomNarrowsTheAngle) {
  const Bounds3 bounds{{0, 0, 0}, {2, 2, 2}};
  const Camera framed = frameBounds(bounds, 30.0);
  const double distance = glm::length(framed.position - framed.focalPoint);
  SceneOverrides o;
  o.view = "+x";
  Camera c = applyCameraOverrides(cameraOnZ(), o, bounds);
  expectNear(c.focalPoint, {1, 1, 1});
  expectNear(c.position, {1 - distance, 1, 1});
  expectNear(c.viewUp, {0, 0, 1});
  o.view = "-z";
  c = applyCameraOverrides(cameraOnZ(), o, bounds);
  expectNear(c.position, {1, 1, 1 + distance});
  expectNear(c.viewUp, {0, 1, 0});
  o = {};
  o.zoom = 2.0;
  EXPECT_DOUBLE_EQ(applyCameraOverrides(cameraOnZ(), o, bounds).viewAngleDeg, 15.0);
  Camera parallel = cameraOnZ();
  parallel.parallelProjection = true;
  parallel.parallelScale = 3.0;
  EXPECT_DOUBLE_EQ(applyCameraOverrides(parallel, o, bounds).parallelScale, 1.5);
  o.zoom = -1.0;
  EXPECT_THROW(applyCameraOverrides(cameraOnZ(), o, bounds), UsageError);
  o = {};
  o.view = "up";
  EXPECT_THROW(applyCameraOverrides(cameraOnZ(), o, bounds), UsageError);
}

TEST(SceneOverrides, BackgroundColours) {
  expectNear(parseBackgroundColor("white"), {1, 1, 1});
  expectNear(parseBackgroundColor("#ff0080"), {1, 0, 128 / 255.0});
  expectNear(parseBackgroundColor("0.1,0.2,0.3"), {0.1, 0.2, 0.3});
  for (const char* bad : {"", "#ff00", "#gg0000", "1,2,3", "0.1,0.2", "red"}) {
    EXPECT_THROW(parseBackgroundColor(bad), UsageError) << bad;
  }
  Image image(1, 1);
  image.pixels[0] = {0.25f, 0.0f, 0.0f, 0.5f};
  const Image flat = overBackground(image, {0, 0, 1});
  EXPECT_FLOAT_EQ(flat.pixels[0].r, 0.25f);
  EXPECT_FLOAT_EQ(flat.pixels[0].b, 0.5f);
  EXPECT_FLOAT_EQ(flat.pixels[0].a, 1.0f);
}

TEST(SceneOverrides, PresetTransferFunctionsSpanTheFieldsRange) {
  const Scene scene = parseSceneText(
      R"({"mesh": "m.off", "transfer_function": {"preset": "Grayscale", "opacity": "ramp"}})",
      "scene.json", "/data");
  ASSERT_TRUE(scene.transferFunctionRecipe.colorMap);
  EXPECT_TRUE(scene.transferFunctionRecipe.opacityRamp);
  const SceneData data = meshSceneData(makeSpxStyleMesh(), scene, 0);
  const auto& values = data.scalars->values;
  const double lo = *std::min_element(values.begin(), values.end());
  const double hi = *std::max_element(values.begin(), values.end());
  const TransferFunction& tf = data.transferFunction;
  expectNear(tf.color(lo), {0, 0, 0});
  expectNear(tf.color(hi), {1, 1, 1});
  expectNear(tf.color(0.25 * lo + 0.75 * hi), glm::dvec3(0.75), 1e-9);
  EXPECT_DOUBLE_EQ(tf.opacity(lo), 0.0);
  EXPECT_DOUBLE_EQ(tf.opacity(hi), 1.0);
  // A range puts the preset's ends elsewhere; the flags' opacity nodes are in field units.
  Scene ranged = parseSceneText(
      R"({"mesh": "m.off", "transfer_function": {"preset": "Grayscale", "range": [0, 10],
          "unit_distance": 3}})",
      "scene.json", "/data");
  SceneOverrides o;
  o.opacity = "0:0.5,10:0.25";
  applyTransferFunctionOverrides(ranged, o);
  const TransferFunction tf2 = meshSceneData(makeSpxStyleMesh(), ranged, 0).transferFunction;
  expectNear(tf2.color(2.5), glm::dvec3(0.25), 1e-9);
  EXPECT_DOUBLE_EQ(tf2.opacity(5.0), 0.375);
  EXPECT_DOUBLE_EQ(tf2.unitDistance(), 3.0);
}

TEST(SceneOverrides, ScenePresetErrorsNameTheKey) {
  const auto errorOf = [](const std::string& json) -> std::string {
    try {
      parseSceneText(json, "scene.json", "/data");
    } catch (const DataError& e) {
      return e.what();
    }
    return "";
  };
  const auto has = [](const std::string& m, const std::string& t) {
    return m.find(t) != std::string::npos;
  };
  EXPECT_TRUE(has(errorOf(R"({"mesh": "m", "transfer_function": {"preset": "Jet"}})"),
                  "key 'transfer_function.preset'"));
  EXPECT_TRUE(has(errorOf(R"({"mesh": "m", "transfer_function": {"preset": "Grayscale",
                               "file": "x.json"}})"),
                  "key 'transfer_function.file'"));
  EXPECT_TRUE(has(errorOf(R"({"mesh": "m", "transfer_function": {"preset": "Grayscale",
                               "range": [1, 1]}})"),
                  "key 'transfer_function.range'"));
  EXPECT_TRUE(has(errorOf(R"({"mesh": "m", "transfer_function": {"preset": "Grayscale",
                               "opacity": "flat"}})"),
                  "key 'transfer_function.opacity'"));
  EXPECT_TRUE(has(errorOf(R"({"mesh": "m", "transfer_function": {"file": "/no/such.json"}})"),
                  "/no/such.json"));
  EXPECT_TRUE(has(errorOf(R"({"mesh": "m", "transfer_function": {"preset": "Grayscale",
                               "colour": 1}})"),
                  "key 'transfer_function.colour'"));
}

TEST(SceneOverrides, TheMethodFollowsTheData) {
  EXPECT_EQ(parseSceneText(R"({"volume": "v.nrrd"})", "s.json", "/d").render.method,
            MethodKind::Bricks);
  EXPECT_EQ(
      parseSceneText(R"({"volume": "v.nrrd", "render": {"method": "reference"}})", "s.json", "/d")
          .render.method,
      MethodKind::Reference);
  EXPECT_EQ(parseSceneText(R"({"mesh": "m.off"})", "s.json", "/d").render.method,
            MethodKind::ZSweep);
}

}  // namespace
}  // namespace vf
