// Color and opacity both varying along the ray, against an independent quadrature in the test: a
// linear field s = 0.5 + g . x through the box [-1, 1]^3, whose rays cross breakpoints of the
// color and of the opacity at different scalars. As a mesh (4^3 cubes of 5 tets: barycentric
// interpolation of a linear field is that field) for zsweep, raycast and the reference; as a
// volume (9^3 voxels: trilinear interpolation of a linear field is that field) for the volume
// reference and bricks. The expected pixel integrates dT = -tau T, dI = C tau T along the box's
// chord by the exponential midpoint rule on 40,000 steps (second order; 1e-8 here), with the
// transfer function evaluated by TransferFunction itself, nothing of the renderers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>

#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "engine/error.h"
#include "engine/renderer.h"
#include "engine/stats.h"
#include "engine/volume.h"
#include "passes/render_methods.h"
#include "tests/support/geometry.h"

namespace vf {
namespace {

const glm::dvec3 kLo(-1.0), kHi(1.0);
const glm::dvec3 kGradient(0.3, 0.2, -0.25);
constexpr double kOffset = 0.5;  // s spans [-0.25, 1.25] over the box
constexpr int kSteps = 40000;

// Breakpoints of color at 0, 0.4, 0.9 and of opacity at 0.2, 0.55, 0.7, 1.1: every pixel's ray
// crosses several of both.
TransferFunction meshTf() {
  return TransferFunction({{0.0, {0.9, 0.2, 0.1}}, {0.4, {0.1, 0.8, 0.3}}, {0.9, {0.2, 0.3, 0.95}}},
                          {{0.2, 0.1}, {0.55, 1.4}, {0.7, 0.3}, {1.1, 0.9}}, 1.0, "test");
}
// Volumes: opacities of a slab of unit_distance 0.5.
TransferFunction volumeTf() {
  return TransferFunction({{0.0, {0.9, 0.2, 0.1}}, {0.4, {0.1, 0.8, 0.3}}, {0.9, {0.2, 0.3, 0.95}}},
                          {{0.2, 0.05}, {0.55, 0.6}, {0.7, 0.2}, {1.1, 0.5}}, 0.5, "test");
}

// The expected premultiplied RGBA of one ray; extinction(s) per world unit.
template <class Extinction>
glm::dvec4 expectedPixel(const Ray& ray, const TransferFunction& tf, Extinction extinction) {
  const auto [t0, t1] = test::boxInterval(ray, kLo, kHi, 0.0);
  if (!(t1 > t0)) return glm::dvec4(0.0);
  const double h = (t1 - t0) / kSteps;
  const double world = h * glm::length(ray.direction);
  double transmittance = 1.0;
  glm::dvec3 rgb(0.0);
  for (int k = 0; k < kSteps; ++k) {
    const glm::dvec3 x = ray.origin + (t0 + (k + 0.5) * h) * ray.direction;
    const double s = kOffset + glm::dot(kGradient, x);
    const double alpha = 1.0 - std::exp(-extinction(s) * world);
    rgb += transmittance * alpha * tf.color(s);
    transmittance *= 1.0 - alpha;
  }
  return glm::dvec4(rgb, 1.0 - transmittance);
}

// Whether rays a fiftieth of a pixel around the centre enter and leave the box through the same
// faces as the centre's (off the silhouette, where the chord is continuous), or all miss it.
bool awayFromSilhouette(const View& view, int x, int y) {
  const auto faces = [&](double px, double py) {
    const Ray r = view.rayAt(px, py);
    const auto [t0, t1] = test::boxInterval(r, kLo, kHi, 0.0);
    if (!(t1 > t0)) return -1;
    int entry = -1, exit = -1;
    for (int a = 0; a < 3; ++a) {
      for (const double plane : {kLo[a], kHi[a]}) {
        if (std::abs(r.origin[a] + t0 * r.direction[a] - plane) < 1e-12)
          entry = 2 * a + (plane > 0);
        if (std::abs(r.origin[a] + t1 * r.direction[a] - plane) < 1e-12) exit = 2 * a + (plane > 0);
      }
    }
    return entry * 8 + exit;
  };
  const int centre = faces(x + 0.5, y + 0.5);
  for (const double dx : {-0.02, 0.02}) {
    for (const double dy : {-0.02, 0.02}) {
      if (faces(x + 0.5 + dx, y + 0.5 + dy) != centre) return false;
    }
  }
  return true;
}

struct Errors {
  double maxAbs = 0.0;
  int checked = 0;
};

template <class Extinction>
Errors compare(const Image& image, const View& view, const TransferFunction& tf,
               Extinction extinction) {
  Errors e;
  for (int y = 0; y < view.heightPx(); ++y) {
    for (int x = 0; x < view.widthPx(); ++x) {
      if (!awayFromSilhouette(view, x, y)) continue;
      const glm::dvec4 want = expectedPixel(view.pixelRay(x, y), tf, extinction);
      const glm::vec4 got = image.at(x, y);
      for (int c = 0; c < 4; ++c) e.maxAbs = std::max(e.maxAbs, std::abs(got[c] - want[c]));
      ++e.checked;
    }
  }
  return e;
}

std::vector<std::pair<std::string, Camera>> cameras() {
  Camera perspective;
  perspective.position = {2.3, 1.7, 3.1};
  perspective.focalPoint = {0.05, -0.03, 0.02};
  perspective.viewAngleDeg = 45;
  Camera parallel;
  parallel.position = {-1.9, 2.6, 2.2};
  parallel.focalPoint = {0.1, 0.0, -0.05};
  parallel.parallelProjection = true;
  parallel.parallelScale = 1.6;
  return {{"perspective", perspective}, {"parallel", parallel}};
}

SceneData meshData() {
  SceneData data;
  auto mesh =
      std::make_shared<const TetMesh>(makeBoxMesh(kLo, kHi, {4, 4, 4}, 5, kOffset, kGradient));
  data.topology = std::make_shared<const MeshTopology>(buildTopology(*mesh));
  data.scalars = &mesh->fields[0];
  data.bounds = meshBounds(*mesh);
  data.mesh = mesh;
  data.transferFunction = meshTf();
  return data;
}

SceneData volumeData() {
  Volume v;
  v.dims = {9, 9, 9};
  v.spacing = glm::dvec3(0.25);
  v.origin = kLo;
  v.voxels.resize(v.voxelCount());
  for (int k = 0; k < 9; ++k) {
    for (int j = 0; j < 9; ++j) {
      for (int i = 0; i < 9; ++i) {
        const glm::dvec3 x = v.origin + glm::dvec3(i, j, k) * v.spacing;
        v.voxels[static_cast<std::size_t>(i + 9 * (j + 9 * k))] =
            static_cast<float>(kOffset + glm::dot(kGradient, x));
      }
    }
  }
  SceneData data;
  data.bounds = {kLo, kHi};
  data.volume = std::make_shared<const Volume>(std::move(v));
  data.transferFunction = volumeTf();
  return data;
}

Image render(const SceneData& data, const RenderOptions& options, const Camera& camera, int w,
             int h) {
  RunStats stats;
  return makeRenderer(data, options, stats)->renderFrame(View(camera, w, h), stats);
}

// Float compositing over the ~20 segments per ray and float scalars (1e-7 relative) keep the
// mesh methods near 1e-6; the bound asserted is 1e-5.
constexpr double kMeshTolerance = 1e-5;

class VaryingColorMesh : public ::testing::TestWithParam<MethodKind> {};

TEST_P(VaryingColorMesh, MatchesTheIndependentQuadrature) {
  const SceneData data = meshData();
  RenderOptions options;
  options.method = GetParam();
  options.tiles.tilesX = options.tiles.tilesY = 2;
  const TransferFunction& tf = data.transferFunction;
  const auto extinction = [&](double s) { return tf.opacity(s) / tf.unitDistance(); };
  for (const auto& [name, camera] : cameras()) {
    for (const auto& [w, h] : {std::pair{17, 15}, std::pair{12, 13}}) {
      RunStats stats;
      std::unique_ptr<Renderer> renderer;
      try {
        renderer = makeRenderer(data, options, stats);
      } catch (const UsageError& e) {
        if (std::string(e.what()).find("not built") == std::string::npos) throw;
        GTEST_SKIP() << e.what();
      }
      const View view(camera, w, h);
      const Image image = renderer->renderFrame(view, stats);
      const Errors e = compare(image, view, tf, extinction);
      std::cout << toString(GetParam()) << ", " << name << " " << w << "x" << h << ": max abs "
                << e.maxAbs << " over " << e.checked << " pixels\n";
      EXPECT_GT(e.checked, w * h / 3) << name;
      EXPECT_LE(e.maxAbs, kMeshTolerance) << name << " " << w << "x" << h;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, VaryingColorMesh,
                         ::testing::Values(MethodKind::ZSweep, MethodKind::Raycast,
                                           MethodKind::Reference),
                         [](const ::testing::TestParamInfo<MethodKind>& p) {
                           return std::string(toString(p.param));
                         });

const auto volumeExtinction = [](const TransferFunction& tf) {
  return [&tf](double s) {
    return -std::log1p(-std::clamp(tf.opacity(s), 0.0, 1.0)) / tf.unitDistance();
  };
};

TEST(VaryingColorVolume, ReferenceMatchesTheIndependentQuadrature) {
  const SceneData data = volumeData();
  RenderOptions options;
  options.method = MethodKind::Reference;
  for (const auto& [name, camera] : cameras()) {
    const View view(camera, 17, 15);
    const Errors e = compare(render(data, options, camera, 17, 15), view, data.transferFunction,
                             volumeExtinction(data.transferFunction));
    std::cout << "volume reference, " << name << ": max abs " << e.maxAbs << " over " << e.checked
              << " pixels\n";
    EXPECT_GT(e.checked, 17 * 15 / 3);
    EXPECT_LE(e.maxAbs, 1e-5) << name;
  }
}

// Bricks sample at a step (first order): its error is bounded by a constant times the step, at two
// steps. Measured max abs per voxel of step: 0.043-0.044 perspective, 0.061-0.064 parallel (at
// steps 0.5 and 0.125); the bound is 0.1.
TEST(VaryingColorVolume, BricksErrorFallsWithTheStep) {
  const SceneData data = volumeData();
  constexpr double kErrorPerVoxelStep = 0.1;
  for (const auto& [name, camera] : cameras()) {
    const View view(camera, 17, 15);
    double previous = 1.0;
    for (const double step : {0.5, 0.125}) {
      RenderOptions options;
      options.method = MethodKind::Bricks;
      options.bricks.stepVoxels = step;
      const Errors e = compare(render(data, options, camera, 17, 15), view, data.transferFunction,
                               volumeExtinction(data.transferFunction));
      std::cout << "bricks step " << step << ", " << name << ": max abs " << e.maxAbs << "\n";
      EXPECT_LE(e.maxAbs, kErrorPerVoxelStep * step) << name << " step " << step;
      EXPECT_LT(e.maxAbs, previous) << name << " step " << step;
      previous = e.maxAbs;
    }
  }
}

}  // namespace
}  // namespace vf
