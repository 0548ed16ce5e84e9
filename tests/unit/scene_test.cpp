#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "datasets/scene_loader.h"
#include "engine/error.h"
#include "engine/scene.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

const std::filesystem::path kBase = "/data/scenes";

Scene parse(const std::string& json) {
  return parseSceneText(json, "scene.json", kBase);
}

// The DataError message of parsing json, or "" if it parsed.
std::string errorOf(const std::string& json) {
  try {
    parse(json);
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_ERROR_HAS(json, text)                              \
  do {                                                            \
    const std::string message = errorOf(json);                    \
    EXPECT_NE(message, "") << "parsed without error: " << (json); \
    EXPECT_NE(message.find(text), std::string::npos) << message;  \
    EXPECT_EQ(message.rfind("scene.json", 0), 0u) << message;     \
  } while (0)

TEST(Scene, FullSceneParses) {
  const Scene s = parse(R"({
    // comments are allowed, as in docs/design.md's example
    "mesh": "spx.off",
    "field": "scalar",
    "transfer_function": {"color": [[0.2, 0, 0, 1], [1.0, 1, 0, 0]],
                          "opacity": [[0.2, 0.0], [1.0, 0.5]], "unit_distance": 2.5},
    "camera": {"position": [1, 2, 30], "focal_point": [1, 2, 3], "view_up": [0, 1, 0],
               "view_angle": 40, "parallel_projection": true, "parallel_scale": 4.5,
               "near_depth": 0.5},
    "image": {"width": 640, "height": 480},
    "render": {"method": "reference", "tiles": "8x4", "threads": 2, "early_compositing": false,
               "early_termination": 0.99, "index": "bvh"}
  })");
  EXPECT_EQ(s.sourceName, "scene.json");
  EXPECT_EQ(s.meshPath, kBase / "spx.off");
  EXPECT_TRUE(s.volumePath.empty());
  EXPECT_EQ(s.field, "scalar");
  ASSERT_TRUE(s.transferFunction.has_value());
  EXPECT_EQ(s.transferFunction->colorNodes().size(), 2u);
  EXPECT_DOUBLE_EQ(s.transferFunction->unitDistance(), 2.5);
  EXPECT_DOUBLE_EQ(s.transferFunction->opacity(0.6), 0.25);  // halfway up the ramp
  ASSERT_TRUE(s.camera.has_value());
  EXPECT_EQ(s.camera->position, glm::dvec3(1, 2, 30));
  EXPECT_EQ(s.camera->focalPoint, glm::dvec3(1, 2, 3));
  EXPECT_DOUBLE_EQ(s.camera->viewAngleDeg, 40.0);
  EXPECT_TRUE(s.camera->parallelProjection);
  EXPECT_DOUBLE_EQ(s.camera->parallelScale, 4.5);
  EXPECT_DOUBLE_EQ(s.camera->nearDepth, 0.5);
  EXPECT_EQ(s.widthPx, 640);
  EXPECT_EQ(s.heightPx, 480);
  EXPECT_EQ(s.render.method, MethodKind::Reference);
  EXPECT_EQ(s.render.index.kind, IndexKind::Bvh);
  EXPECT_EQ(s.render.tiles.tilesX, 8);
  EXPECT_EQ(s.render.tiles.tilesY, 4);
  EXPECT_EQ(s.render.threads, 2);
  EXPECT_FALSE(s.render.zsweep.earlyCompositing);
  EXPECT_DOUBLE_EQ(s.render.raycast.earlyTerminationAlpha, 0.99);
}

TEST(Scene, MinimalSceneUsesDefaults) {
  const Scene s = parse(R"({"volume": "/abs/head.nrrd"})");
  EXPECT_EQ(s.volumePath, std::filesystem::path("/abs/head.nrrd"));
  EXPECT_TRUE(s.meshPath.empty());
  EXPECT_FALSE(s.transferFunction.has_value());
  EXPECT_FALSE(s.camera.has_value());
  EXPECT_EQ(s.widthPx, 512);
  EXPECT_EQ(s.heightPx, 512);
  // A volume without a method renders with bricks.
  EXPECT_EQ(s.render.method, MethodKind::Bricks);
  // A transfer function without unit_distance gets VTK's default of 1.
  const Scene t = parse(R"({"mesh": "m.vtu", "transfer_function":
                            {"color": [[0, 1, 1, 1]], "opacity": [[0, 1]]}})");
  EXPECT_DOUBLE_EQ(t.transferFunction->unitDistance(), 1.0);
}

TEST(Scene, UnknownKeysAreNamedWithTheirPath) {
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "colour": 1})", "key 'colour': unknown key");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "camera": {"position": [0,0,1], "focal_point": [0,0,0],
                       "fov": 30}})",
                   "scene.json: key 'camera.fov': unknown key");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "image": {"width": 5, "depth": 2}})", "key 'image.depth'");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "transfer_function": {"color": [[0,1,1,1]],
                       "opacity": [[0,1]], "scale": 2}})",
                   "key 'transfer_function.scale'");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "render": {"speed": "fast"}})",
                   "key 'render.speed': unknown render option");
}

TEST(Scene, WrongTypesAreNamed) {
  EXPECT_ERROR_HAS(R"([1, 2])", "must be a JSON object");
  EXPECT_ERROR_HAS(R"({"mesh": 3})", "key 'mesh': expected a string, got an integer");
  EXPECT_ERROR_HAS(R"({"mesh": ""})", "key 'mesh': must not be empty");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "field": ["x"]})", "key 'field': expected a string");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "camera": [1, 2]})", "key 'camera': expected an object");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "camera": {"position": [0, 0], "focal_point": [0,0,0]}})",
                   "key 'camera.position': expected an array of 3 numbers");
  EXPECT_ERROR_HAS(
      R"({"mesh": "a.off", "camera": {"position": [0, "0", 1], "focal_point": [0,0,0]}})",
      "key 'camera.position[1]': expected a number, got a string");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "camera": {"position": [0,0,1], "focal_point": [0,0,0],
                       "parallel_projection": 1}})",
                   "key 'camera.parallel_projection': expected true or false");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "image": {"width": 512.5}})",
                   "key 'image.width': expected an integer, got a number");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "transfer_function": {"color": {}, "opacity": [[0,1]]}})",
                   "key 'transfer_function.color': expected an array of nodes");
  EXPECT_ERROR_HAS(
      R"({"mesh": "a.off", "transfer_function": {"color": [[0, 1, 1]], "opacity": [[0,1]]}})",
      "key 'transfer_function.color[0]': expected an array of 4 numbers");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "render": {"tiles": [16, 16]}})",
                   "key 'render.tiles': expected a string, number or boolean");
}

TEST(Scene, BadValuesAreNamed) {
  EXPECT_ERROR_HAS(R"({})", "key 'mesh': missing");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "volume": "b.nrrd"})", "not both");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "image": {"width": 0}})", "key 'image.width'");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "image": {"height": 20000}})", "key 'image.height'");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "camera": {"focal_point": [0,0,0]}})",
                   "key 'camera.position': missing");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "camera": {"position": [0,0,0], "focal_point": [0,0,0]}})",
                   "key 'camera.focal_point'");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "camera": {"position": [0,1,0], "focal_point": [0,0,0]}})",
                   "key 'camera.view_up': is parallel");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "camera": {"position": [0,0,1], "focal_point": [0,0,0],
                       "view_angle": 180}})",
                   "key 'camera.view_angle'");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "transfer_function": {"opacity": [[0,1]]}})",
                   "key 'transfer_function.color': missing");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "transfer_function": {"color": [[1,1,1,1], [0,1,1,1]],
                       "opacity": [[0,1]]}})",
                   "key 'transfer_function.color[1]': scalars must be strictly increasing");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "transfer_function": {"color": [[0,1,1,1]],
                       "opacity": [[0,-1]]}})",
                   "key 'transfer_function.opacity[0]': negative opacity");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "transfer_function": {"color": [[0,1,1,1]],
                       "opacity": [[0,1]], "unit_distance": 0}})",
                   "key 'transfer_function.unit_distance'");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "render": {"method": "magic"}})",
                   "key 'render.method': 'magic' is not one of");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "render": {"threads": -3}})", "key 'render.threads'");
  EXPECT_ERROR_HAS(R"({"mesh": "a.off", "render": {"threads": 1.5}})", "key 'render.threads'");
}

TEST(Scene, RenderValuesOfEveryJsonType) {
  const Scene s = parse(R"({"mesh": "a.off", "render": {"tile_size": 32, "brick_halo": false,
                           "step": 0.5, "bricks": "2x3x4", "octree_leaf_capacity": "16"}})");
  EXPECT_EQ(s.render.tiles.tileSizePx, 32);
  EXPECT_FALSE(s.render.bricks.halo);
  EXPECT_DOUBLE_EQ(s.render.bricks.stepVoxels, 0.5);
  EXPECT_EQ(s.render.bricks.bricksZ, 4);
  EXPECT_EQ(s.render.index.octree.leafCapacity, 16);
}

TEST(Scene, SyntaxErrorsNameLineAndColumn) {
  // The second comma on line 3 is its 16th character.
  const std::string message = errorOf("{\n  \"mesh\": \"a.off\",\n  \"field\": \"x\",,\n}");
  EXPECT_NE(message.find("scene.json:3: column 16"), std::string::npos) << message;
  EXPECT_NE(errorOf("").find("scene.json:1: column 1"), std::string::npos) << errorOf("");
  EXPECT_NE(errorOf("{\"mesh\": \"a.off\"").find("scene.json:1:"), std::string::npos);
}

TEST(Scene, NumbersBeyondDoubleRangeAreAnErrorAtTheirPosition) {
  // nlohmann throws out_of_range (not parse_error) for 1e999; it once escaped the parser
  // (tests/fuzz/regressions/scene/number_overflow.json). The number starts at column 27 of line 2.
  const std::string message =
      errorOf("{\"mesh\": \"a.off\",\n \"camera\": {\"view_angle\": 1e999}}");
  EXPECT_NE(message.find("scene.json:2: column 27: invalid JSON: number overflow"),
            std::string::npos)
      << message;
}

TEST(Scene, FileIsReadRelativeToItsFolder) {
  const auto dir = test::scratchDir("scene");
  const auto path = dir / "s.json";
  std::ofstream(path) << R"({"mesh": "data/m.vtu", "image": {"width": 64, "height": 32}})";
  const Scene s = parseSceneFile(path);
  EXPECT_EQ(s.sourceName, path.string());
  EXPECT_EQ(s.meshPath, dir / "data/m.vtu");
  EXPECT_EQ(s.widthPx, 64);
  EXPECT_THROW(parseSceneFile(dir / "missing.json"), DataError);
  EXPECT_THROW(parseSceneFile(dir), DataError);
}

TEST(Scene, ValidateImageSize) {
  EXPECT_NO_THROW(validateImageSize(1, kMaxImageSidePx, "x"));
  EXPECT_THROW(validateImageSize(-1, 10, "x"), DataError);
  EXPECT_THROW(validateImageSize(10, kMaxImageSidePx + 1, "x"), DataError);
}

TEST(SceneLoader, BuiltInSceneIsComplete) {
  const Scene scene = builtInScene();
  EXPECT_EQ(scene.sourceName, "<built-in>");
  EXPECT_EQ(scene.widthPx, 512);
  EXPECT_EQ(scene.heightPx, 512);
  ASSERT_TRUE(scene.camera.has_value());
  EXPECT_NO_THROW(validateCamera(*scene.camera, "<built-in>"));
  ASSERT_TRUE(scene.transferFunction.has_value());
  const SceneData data = loadBuiltInData(scene, scene.render.maxMemoryBytes);
  ASSERT_TRUE(data.mesh && data.topology && data.scalars);
  EXPECT_EQ(data.topology->cellFaces.size(), data.mesh->tetCount());
  EXPECT_EQ(data.scalars, &data.mesh->fields.front());
  // The camera looks at the data: the focal point is inside the bounds.
  for (int a = 0; a < 3; ++a) {
    EXPECT_GE(scene.camera->focalPoint[a], data.bounds.lo[a]);
    EXPECT_LE(scene.camera->focalPoint[a], data.bounds.hi[a]);
  }
  EXPECT_EQ(sceneCamera(scene, data).position, scene.camera->position);
}

TEST(SceneLoader, MeshFileWithDefaultsAndBadField) {
  const auto dir = test::scratchDir("loader");
  const TetMesh box = makeBoxMesh({0, 0, 0}, {3, 4, 12}, {1, 1, 2}, 6, 2.0, {0, 0, 1});
  writeOffMesh(box, dir / "box.off");
  const Scene scene = parseSceneText(R"({"mesh": "box.off"})", "s.json", dir);
  const SceneData data = loadSceneData(scene, scene.render.maxMemoryBytes);
  ASSERT_TRUE(data.mesh);
  EXPECT_EQ(data.bounds.hi, glm::dvec3(3, 4, 12));
  // Default transfer function over the field's range [2, 14]; unit distance 1/25 of the
  // bounding-box diagonal (13).
  EXPECT_DOUBLE_EQ(data.transferFunction.colorNodes().front().scalar, 2.0);
  EXPECT_DOUBLE_EQ(data.transferFunction.colorNodes().back().scalar, 14.0);
  EXPECT_NEAR(data.transferFunction.unitDistance(), 13.0 / 25.0, 1e-12);
  // No camera in the scene: frame the bounds.
  const Camera camera = sceneCamera(scene, data);
  EXPECT_EQ(camera.focalPoint, glm::dvec3(1.5, 2, 6));

  const Scene wrongField = parseSceneText(R"({"mesh": "box.off", "field": "rho"})", "s.json", dir);
  try {
    loadSceneData(wrongField, wrongField.render.maxMemoryBytes);
    ADD_FAILURE() << "a missing field loaded";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("s.json: key 'field': no field named 'rho'"),
              std::string::npos)
        << e.what();
  }
  const Scene missing = parseSceneText(R"({"mesh": "nope.off"})", "s.json", dir);
  EXPECT_THROW(loadSceneData(missing, missing.render.maxMemoryBytes), DataError);
}

}  // namespace
}  // namespace vf
