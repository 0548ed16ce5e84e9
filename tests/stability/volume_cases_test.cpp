// The volume methods (bricks with one and several bricks, the volume reference) on hostile cases
//: extreme cameras and scales, flat and tiny volumes, extreme transfer functions and
// NaN/Inf voxels. A constant volume of slab opacity a per unit distance d gives
// alpha = 1 - (1 - a)^(L / d) for a ray of length L inside its bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "datasets/generators.h"
#include "tests/stability/stability_support.h"

namespace vf::stability {
namespace {

// Closed-form pixels are a product of up to a few hundred float factors (one per sample) and a
// few float operations: 128 ulps of 1 is 1.5e-5, the bound used here.
constexpr double kClosedFormTolerance = 2e-5;
// Data 1e4 from the origin: sample positions carry float rounding there (~1e-3 voxel), which
// moves the last partial sample's length, times dalpha/dL <= 0.2 here.
constexpr double kFarTolerance = 1e-3;

struct VolumeMethod {
  std::string name;
  RenderOptions options;
};

void PrintTo(const VolumeMethod& method, std::ostream* out) {
  *out << method.name;
}

std::vector<VolumeMethod> volumeMethods() {
  std::vector<VolumeMethod> out;
  RenderOptions one;
  one.method = MethodKind::Bricks;
  one.bricks.bricksX = one.bricks.bricksY = one.bricks.bricksZ = 1;
  out.push_back({"bricks_1x1x1", one});
  RenderOptions many = one;
  many.bricks.bricksX = 3;
  many.bricks.bricksY = 2;
  many.bricks.bricksZ = 2;
  out.push_back({"bricks_3x2x2", many});
  RenderOptions reference;
  reference.method = MethodKind::Reference;
  out.push_back({"reference", reference});
  return out;
}

SceneData volumeScene(Volume volume, const TransferFunction& tf) {
  SceneData data;
  data.bounds = {volume.origin, volume.origin + glm::dvec3(volume.dims - 1) * volume.spacing};
  data.volume = std::make_shared<const Volume>(std::move(volume));
  data.transferFunction = tf;
  return data;
}

Image renderVolume(const SceneData& data, const RenderOptions& options, const Camera& camera, int w,
                   int h) {
  RunStats stats;
  return makeRenderer(data, options, stats)->renderFrame(View(camera, w, h), stats);
}

class VolumeCases : public ::testing::TestWithParam<VolumeMethod> {
 protected:
  // Constant volume: every pixel off the silhouettes against the closed form.
  void expectClosedForm(const Volume& volume, double opacity, double unitDistance,
                        const Camera& camera, int w, int h, double tolerance,
                        const std::string& what) {
    const glm::dvec3 color(0.9, 0.5, 0.2);
    const SceneData data =
        volumeScene(volume, TransferFunction({{0.0, color}}, {{0.0, opacity}}, unitDistance, "t"));
    const Image image = renderVolume(data, GetParam().options, camera, w, h);
    EXPECT_EQ(nonFiniteCount(image), 0) << what;
    const View view(camera, w, h);
    const Comparison c = compareToChords(
        image, view, {{data.bounds.lo, data.bounds.hi}}, camera.nearDepth, [&](double l) {
          const double a =
              opacity >= 1.0 && l > 0.0 ? 1.0 : 1.0 - std::pow(1.0 - opacity, l / unitDistance);
          return glm::dvec4(color * a, a);
        });
    EXPECT_LE(c.maxError, tolerance)
        << what << ": worst " << c.worst << " (" << c.checked << " checked)";
  }
};

TEST_P(VolumeCases, CameraInsideOnAFaceAndCrossingTheNearPlane) {
  const Volume v = makeConstantVolume({9, 9, 9}, 0.5f);  // bounds [0, 8]^3
  Camera inside = lookAt({4.1, 3.9, 4.3}, {4.1, 3.9, 0});
  inside.viewAngleDeg = 90;
  expectClosedForm(v, 0.2, 2.0, inside, 12, 12, kClosedFormTolerance, "inside");
  Camera onFace = lookAt({4.1, 3.9, 8.0}, {4.1, 3.9, 0});
  onFace.viewAngleDeg = 60;
  expectClosedForm(v, 0.2, 2.0, onFace, 12, 12, kClosedFormTolerance, "on the face");
  Camera clipped = lookAt({4.1, 3.9, 20}, {4.1, 3.9, 0});
  clipped.nearDepth = 15.3;
  expectClosedForm(v, 0.2, 2.0, clipped, 12, 12, kClosedFormTolerance, "near plane");
}

TEST_P(VolumeCases, NarrowWideHugeTinyAndFar) {
  const Volume v = makeConstantVolume({5, 6, 7}, 0.5f);
  Camera narrow = lookAt({2.01, 2.52, 1000}, {2.01, 2.52, 0});
  narrow.viewAngleDeg = 0.05;
  expectClosedForm(v, 0.2, 2.0, narrow, 8, 8, kClosedFormTolerance, "narrow");
  Camera wide = lookAt({2.01, 2.52, 8}, {2.01, 2.52, 0});
  wide.viewAngleDeg = 175;
  expectClosedForm(v, 0.2, 2.0, wide, 16, 16, kClosedFormTolerance, "wide");
  for (double scale : {1e-4, 1e5}) {
    Volume s = v;
    s.spacing = glm::dvec3(scale);
    expectClosedForm(s, 0.2, 2.0 * scale,
                     parallelAt({2.01 * scale, 2.52 * scale, 50 * scale},
                                {2.01 * scale, 2.52 * scale, 0}, 4 * scale),
                     12, 12, kClosedFormTolerance, "scale " + std::to_string(scale));
  }
  Volume far = v;
  far.origin = {1e4, -1e4, 1e4};
  expectClosedForm(
      far, 0.2, 2.0,
      lookAt(far.origin + glm::dvec3(2.01, 2.52, 12), far.origin + glm::dvec3(2.01, 2.52, 0)), 8, 8,
      kFarTolerance, "far");
}

TEST_P(VolumeCases, TinyFlatAndAnisotropicVolumes) {
  expectClosedForm(makeConstantVolume({2, 2, 2}, 0.5f), 0.3, 0.5,
                   lookAt({0.4, 0.6, 3}, {0.4, 0.6, 0}), 8, 8, kClosedFormTolerance, "2x2x2");
  Volume aniso = makeConstantVolume({6, 5, 4}, 0.5f);
  aniso.spacing = {1e-3, 1.0, 100.0};
  expectClosedForm(aniso, 0.3, 50.0, lookAt({2.1e-3, 2.3, 2000}, {2.1e-3, 2.3, 0}, {1, 0, 0}), 8, 8,
                   kClosedFormTolerance, "anisotropic spacing");
  // One voxel thick along the view: zero length, nothing visible, nothing NaN.
  const SceneData flat = volumeScene(makeConstantVolume({6, 6, 1}, 0.5f),
                                     TransferFunction({{0.0, {1, 1, 1}}}, {{0.0, 0.5}}, 1.0, "t"));
  const Image image =
      renderVolume(flat, GetParam().options, lookAt({2.5, 2.5, 5}, {2.5, 2.5, 0}), 8, 8);
  EXPECT_EQ(nonFiniteCount(image), 0);
  for (const auto& p : image.pixels) EXPECT_LE(p.a, kClosedFormTolerance);
}

TEST_P(VolumeCases, ExtremeTransferFunctions) {
  const Volume v = makeConstantVolume({9, 9, 9}, 0.5f);
  const Camera camera = parallelAt({4.1, 3.9, 20}, {4.1, 3.9, 0}, 3.0);
  expectClosedForm(v, 0.0, 1.0, camera, 8, 8, 0.0, "transparent");
  expectClosedForm(v, 1.0, 1.0, camera, 8, 8, kClosedFormTolerance, "opaque");
  // Nodes over [10, 20]: the voxels (0.5) take the first node's values.
  const SceneData below =
      volumeScene(v, TransferFunction({{10.0, {0.2, 0.4, 0.9}}, {20.0, {1, 1, 1}}},
                                      {{10.0, 0.3}, {20.0, 0.9}}, 2.0, "range"));
  const Image image = renderVolume(below, GetParam().options, camera, 8, 8);
  const double a = 1.0 - std::pow(0.7, 8.0 / 2.0);
  for (const auto& p : image.pixels) {
    ASSERT_NEAR(p.a, a, kClosedFormTolerance);
    ASSERT_NEAR(p.b, 0.9 * a, kClosedFormTolerance);
  }
}

TEST_P(VolumeCases, NanAndInfiniteVoxelsNeverGiveNanPixels) {
  Volume v = makeRampVolume({9, 8, 7});
  v.voxels[10] = std::numeric_limits<float>::quiet_NaN();
  v.voxels[100] = std::numeric_limits<float>::infinity();
  v.voxels[200] = -std::numeric_limits<float>::infinity();
  const SceneData data = volumeScene(v, TransferFunction({{0.0, {1, 0, 0}}, {1.0, {0, 0, 1}}},
                                                         {{0.0, 0.1}, {1.0, 0.6}}, 1.0, "n"));
  for (const Camera& camera :
       {lookAt({4, 3.5, 20}, {4, 3.5, 3}), lookAt({20, 15, 12}, {4, 3.5, 3}, {0, 0, 1})}) {
    const Image image = renderVolume(data, GetParam().options, camera, 16, 16);
    EXPECT_EQ(nonFiniteCount(image), 0);
    for (const auto& p : image.pixels) {
      ASSERT_GE(p.a, 0.0f);
      ASSERT_LE(p.a, 1.0f + 1e-6f);
    }
  }
}

std::string volumeMethodName(const ::testing::TestParamInfo<VolumeMethod>& method) {
  return method.param.name;
}

INSTANTIATE_TEST_SUITE_P(Methods, VolumeCases, ::testing::ValuesIn(volumeMethods()),
                         volumeMethodName);

}  // namespace
}  // namespace vf::stability
