// `--method raycast` against closed forms on box meshes and against `--method reference` on real
// meshes (SPX, and the non-convex Oxygen Post).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "engine/renderer.h"
#include "engine/threads.h"
#include "passes/render_methods.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

// Hit depths are float, measured from just outside the mesh box: ~1e-7 of the box size each, so
// the optical depth of a unit box is off by ~1e-7 times the extinction (at most 4 here). Colors
// and opacities are at most 1, so this bounds every channel with a wide margin.
constexpr double kAnalyticTolerance = 1e-5;
// The bound against the double-precision reference with the exact integrator.
constexpr double kReferenceTolerance = 1e-4;
// At most this fraction of pixels may exceed it: rays within float rounding of a silhouette edge
// (the float ray is the double ray rounded, ~1e-7 of the coordinates, so it can see the other
// side).
constexpr double kSilhouetteFraction = 1e-4;

struct MeshScene {
  SceneData data;
};

MeshScene makeScene(TetMesh mesh, TransferFunction tf) {
  MeshScene scene;
  auto shared = std::make_shared<TetMesh>(std::move(mesh));
  scene.data.topology = std::make_shared<MeshTopology>(buildTopology(*shared));
  scene.data.scalars = &shared->fields.front();
  Bounds3 bounds{glm::dvec3(shared->positions.front()), glm::dvec3(shared->positions.front())};
  for (const glm::vec3& p : shared->positions) {
    bounds.lo = glm::min(bounds.lo, glm::dvec3(p));
    bounds.hi = glm::max(bounds.hi, glm::dvec3(p));
  }
  scene.data.bounds = bounds;
  scene.data.mesh = std::move(shared);
  scene.data.transferFunction = std::move(tf);
  return scene;
}

Image render(const SceneData& data, MethodKind method, const Camera& camera, int width, int height,
             RenderOptions options = {}) {
  options.method = method;
  RunStats stats;
  const auto renderer = makeRenderer(data, options, stats);
  return renderer->renderFrame(View(camera, width, height), stats);
}

// Constant color c and constant extinction a / d: a segment of length L has
// alpha = 1 - exp(-a L / d) and premultiplied color c * alpha (emission-absorption).
TransferFunction constantTf(glm::dvec3 color, double opacity, double unitDistance) {
  return TransferFunction({{0.0, color}, {1.0, color}}, {{0.0, opacity}, {1.0, opacity}},
                          unitDistance);
}

// A parallel camera looking down -z at the unit square [0, 1]^2, with pixel centres on a lattice
// of pitch 1 / 8 that contains 0, 1/4, 1/2, 3/4 and 1: rays run along the box's grid lines and
// through its vertices (with 4x4 cells) - the ties case. Everything involved is dyadic, so the
// rays are exact in float and double alike.
Camera latticeCamera(double z) {
  Camera camera;
  camera.parallelProjection = true;
  camera.parallelScale = 1.0;                 // 16 px over a height of 2: pitch 1/8
  camera.focalPoint = {0.4375, 0.4375, 0.0};  // left pixel centre at -0.5
  camera.position = {0.4375, 0.4375, z};
  camera.viewUp = {0.0, 1.0, 0.0};
  return camera;
}
constexpr int kLatticePx = 16;
double latticeX(int column) {
  return -0.5 + 0.125 * column;
}
double latticeY(int row) {
  return 1.375 - 0.125 * row;
}  // row 0 at the top

bool strictlyInside(double x, double y) {
  return x > 0.0 && x < 1.0 && y > 0.0 && y < 1.0;
}
bool strictlyOutside(double x, double y) {
  return x < 0.0 || x > 1.0 || y < 0.0 || y > 1.0;
}

class RaycastBox : public ::testing::TestWithParam<int> {};

TEST_P(RaycastBox, ConstantBoxAlongAnAxisIncludingRaysOnGridEdgesAndVertices) {
  constexpr double kOpacity = 2.0, kUnit = 0.5;
  const glm::dvec3 color(0.2, 0.6, 0.9);
  const MeshScene scene =
      makeScene(makeBoxMesh({0, 0, 0}, {1, 1, 1}, {4, 4, 4}, GetParam(), 0.5, {0, 0, 0}),
                constantTf(color, kOpacity, kUnit));
  const Image image =
      render(scene.data, MethodKind::Raycast, latticeCamera(3.0), kLatticePx, kLatticePx);
  const double alpha = 1.0 - std::exp(-kOpacity * 1.0 / kUnit);
  int inside = 0;
  for (int row = 0; row < kLatticePx; ++row) {
    for (int column = 0; column < kLatticePx; ++column) {
      const double x = latticeX(column), y = latticeY(row);
      const glm::vec4 p = image.at(column, row);
      SCOPED_TRACE(testing::Message()
                   << "pixel (" << column << ", " << row << ") at x " << x << " y " << y);
      if (strictlyInside(x, y)) {
        ++inside;
        EXPECT_NEAR(p.a, alpha, kAnalyticTolerance);
        EXPECT_NEAR(p.r, color.r * alpha, kAnalyticTolerance);
        EXPECT_NEAR(p.g, color.g * alpha, kAnalyticTolerance);
        EXPECT_NEAR(p.b, color.b * alpha, kAnalyticTolerance);
      } else if (strictlyOutside(x, y)) {
        EXPECT_EQ(p.a, 0.0f);
      }
    }
  }
  EXPECT_EQ(inside, 7 * 7);  // x, y in {1/8, ..., 7/8}
}

TEST_P(RaycastBox, DiagonalViewThroughEdgesMatchesTheChordLength) {
  // At 45 degrees about y the rays cross the grid's vertical faces along their diagonals' planes
  // and pass through edges; each ray's chord through the unit box is computed exactly.
  constexpr double kOpacity = 1.0, kUnit = 1.0;
  const glm::dvec3 color(1.0, 0.5, 0.25);
  const MeshScene scene =
      makeScene(makeBoxMesh({0, 0, 0}, {1, 1, 1}, {4, 4, 4}, GetParam(), 0.5, {0, 0, 0}),
                constantTf(color, kOpacity, kUnit));
  Camera camera;
  camera.parallelProjection = true;
  camera.parallelScale = 1.0;
  camera.focalPoint = {0.5, 0.5, 0.5};
  camera.position = {3.5, 0.5, 3.5};
  camera.viewUp = {0.0, 1.0, 0.0};
  constexpr int kSize = 32;
  const View view(camera, kSize, kSize);
  const Image image = render(scene.data, MethodKind::Raycast, camera, kSize, kSize);
  int covered = 0;
  for (int row = 0; row < kSize; ++row) {
    for (int column = 0; column < kSize; ++column) {
      const Ray ray = view.pixelRay(column, row);
      // Slab clip of the ray against the unit box, in double.
      double t0 = 0.0, t1 = 1e30;
      bool hit = true;
      for (int a = 0; a < 3; ++a) {
        if (ray.direction[a] == 0.0) {
          hit = hit && ray.origin[a] > 0.0 && ray.origin[a] < 1.0;
          continue;
        }
        double lo = (0.0 - ray.origin[a]) / ray.direction[a];
        double hi = (1.0 - ray.origin[a]) / ray.direction[a];
        if (lo > hi) std::swap(lo, hi);
        t0 = std::max(t0, lo);
        t1 = std::min(t1, hi);
      }
      const double chord = hit && t1 > t0 ? (t1 - t0) * glm::length(ray.direction) : 0.0;
      // Pixels whose ray grazes the box's silhouette (a chord near zero or an edge) are ambiguous.
      if (chord > 0.0 && chord < 1e-3) continue;
      const double alpha = 1.0 - std::exp(-kOpacity * chord / kUnit);
      covered += chord > 0.0 ? 1 : 0;
      SCOPED_TRACE(testing::Message() << "pixel (" << column << ", " << row << ")");
      EXPECT_NEAR(image.at(column, row).a, alpha, kAnalyticTolerance);
      EXPECT_NEAR(image.at(column, row).r, color.r * alpha, kAnalyticTolerance);
    }
  }
  EXPECT_GT(covered, kSize * kSize / 4);
}

TEST_P(RaycastBox, LinearRampAlongTheViewAxis) {
  // scalar = z on [0, 1]; opacity a(s) = a0 + (a1 - a0) s, so the optical depth of the ray is
  // the integral of a(z) / d over z in [0, 1] = (a0 + a1) / (2 d); color constant.
  constexpr double kA0 = 0.5, kA1 = 3.0, kUnit = 2.0;
  const glm::dvec3 color(0.3, 0.3, 0.7);
  const MeshScene scene =
      makeScene(makeBoxMesh({0, 0, 0}, {1, 1, 1}, {3, 3, 5}, GetParam(), 0.0, {0, 0, 1}),
                TransferFunction({{0.0, color}, {1.0, color}}, {{0.0, kA0}, {1.0, kA1}}, kUnit));
  const Image image =
      render(scene.data, MethodKind::Raycast, latticeCamera(3.0), kLatticePx, kLatticePx);
  const double alpha = 1.0 - std::exp(-(kA0 + kA1) / (2.0 * kUnit));
  for (int row = 0; row < kLatticePx; ++row) {
    for (int column = 0; column < kLatticePx; ++column) {
      if (!strictlyInside(latticeX(column), latticeY(row))) continue;
      SCOPED_TRACE(testing::Message() << "pixel (" << column << ", " << row << ")");
      EXPECT_NEAR(image.at(column, row).a, alpha, kAnalyticTolerance);
      EXPECT_NEAR(image.at(column, row).b, color.b * alpha, kAnalyticTolerance);
    }
  }
}

TEST_P(RaycastBox, GapBetweenTwoBoxesContributesNothing) {
  // Boxes z in [0, 1] and [2, 3]: two unit lengths of medium, none in the gap.
  constexpr double kOpacity = 0.7, kUnit = 1.0;
  const glm::dvec3 color(0.9, 0.1, 0.4);
  TetMesh mesh = makeBoxMesh({0, 0, 0}, {1, 1, 1}, {2, 2, 2}, GetParam(), 0.5, {0, 0, 0});
  const TetMesh upper = makeBoxMesh({0, 0, 2}, {1, 1, 3}, {3, 3, 3}, GetParam(), 0.5, {0, 0, 0});
  const auto offset = static_cast<int32_t>(mesh.positions.size());
  mesh.positions.insert(mesh.positions.end(), upper.positions.begin(), upper.positions.end());
  mesh.fields[0].values.insert(mesh.fields[0].values.end(), upper.fields[0].values.begin(),
                               upper.fields[0].values.end());
  for (Tet t : upper.tets) {
    for (int32_t& v : t) v += offset;
    mesh.tets.push_back(t);
  }
  const MeshScene scene = makeScene(std::move(mesh), constantTf(color, kOpacity, kUnit));
  const Image image =
      render(scene.data, MethodKind::Raycast, latticeCamera(5.0), kLatticePx, kLatticePx);
  const double alpha = 1.0 - std::exp(-kOpacity * 2.0 / kUnit);
  for (int row = 0; row < kLatticePx; ++row) {
    for (int column = 0; column < kLatticePx; ++column) {
      if (!strictlyInside(latticeX(column), latticeY(row))) continue;
      SCOPED_TRACE(testing::Message() << "pixel (" << column << ", " << row << ")");
      EXPECT_NEAR(image.at(column, row).a, alpha, kAnalyticTolerance);
      EXPECT_NEAR(image.at(column, row).r, color.r * alpha, kAnalyticTolerance);
    }
  }
}

TEST_P(RaycastBox, CameraInsideTheBoxSeesThePartialLength) {
  // A perspective eye at the box centre looking down -z: each ray runs from depth 0 to the face
  // z = 0 at depth 0.5 (its other walls are farther for a narrow view), length 0.5 |direction|.
  constexpr double kOpacity = 1.5, kUnit = 1.0;
  const glm::dvec3 color(0.5, 0.5, 0.5);
  const MeshScene scene =
      makeScene(makeBoxMesh({0, 0, 0}, {1, 1, 1}, {3, 3, 3}, GetParam(), 0.5, {0, 0, 0}),
                constantTf(color, kOpacity, kUnit));
  Camera camera;
  camera.position = {0.5, 0.5, 0.5};
  camera.focalPoint = {0.5, 0.5, 0.0};
  camera.viewUp = {0.0, 1.0, 0.0};
  camera.viewAngleDeg = 60.0;  // tan(30) * 0.5 < 0.5: every ray leaves through z = 0
  constexpr int kSize = 24;
  const View view(camera, kSize, kSize);
  const Image image = render(scene.data, MethodKind::Raycast, camera, kSize, kSize);
  for (int row = 0; row < kSize; ++row) {
    for (int column = 0; column < kSize; ++column) {
      const double length = 0.5 * glm::length(view.pixelRay(column, row).direction);
      const double alpha = 1.0 - std::exp(-kOpacity * length / kUnit);
      SCOPED_TRACE(testing::Message() << "pixel (" << column << ", " << row << ")");
      EXPECT_NEAR(image.at(column, row).a, alpha, kAnalyticTolerance);
    }
  }
}

TEST_P(RaycastBox, NearPlaneClipsTheBox) {
  // Camera at z = 3, near depth 2.5: only z in [0, 0.5] remains of the unit box.
  constexpr double kOpacity = 1.0, kUnit = 0.25;
  const glm::dvec3 color(0.1, 0.8, 0.3);
  const MeshScene scene =
      makeScene(makeBoxMesh({0, 0, 0}, {1, 1, 1}, {4, 4, 4}, GetParam(), 0.5, {0, 0, 0}),
                constantTf(color, kOpacity, kUnit));
  Camera camera = latticeCamera(3.0);
  camera.nearDepth = 2.5;
  const Image image = render(scene.data, MethodKind::Raycast, camera, kLatticePx, kLatticePx);
  const double alpha = 1.0 - std::exp(-kOpacity * 0.5 / kUnit);
  for (int row = 0; row < kLatticePx; ++row) {
    for (int column = 0; column < kLatticePx; ++column) {
      if (!strictlyInside(latticeX(column), latticeY(row))) continue;
      SCOPED_TRACE(testing::Message() << "pixel (" << column << ", " << row << ")");
      EXPECT_NEAR(image.at(column, row).a, alpha, kAnalyticTolerance);
    }
  }
}

TEST_P(RaycastBox, EarlyTerminationStopsAtTheThreshold) {
  // A dense box: with termination at 0.5 every covered pixel stops right after crossing 0.5,
  // within one cell's contribution; without it the pixel is the full closed form.
  constexpr double kOpacity = 4.0, kUnit = 1.0;
  const MeshScene scene =
      makeScene(makeBoxMesh({0, 0, 0}, {1, 1, 1}, {4, 4, 8}, GetParam(), 0.5, {0, 0, 0}),
                constantTf({1, 1, 1}, kOpacity, kUnit));
  RenderOptions options;
  options.raycast.earlyTerminationAlpha = 0.5;
  const Image stopped =
      render(scene.data, MethodKind::Raycast, latticeCamera(3.0), kLatticePx, kLatticePx, options);
  const Image full =
      render(scene.data, MethodKind::Raycast, latticeCamera(3.0), kLatticePx, kLatticePx);
  // One layer of cells is 1/8 deep; the 6-tet split may cut it into pieces, so a stopped ray ends
  // within one layer beyond the threshold.
  const double layerAlpha = 1.0 - std::exp(-kOpacity * 0.125 / kUnit);
  for (int row = 0; row < kLatticePx; ++row) {
    for (int column = 0; column < kLatticePx; ++column) {
      if (!strictlyInside(latticeX(column), latticeY(row))) continue;
      SCOPED_TRACE(testing::Message() << "pixel (" << column << ", " << row << ")");
      EXPECT_GE(stopped.at(column, row).a, 0.5f);
      EXPECT_LE(stopped.at(column, row).a, 0.5 + layerAlpha);
      EXPECT_NEAR(full.at(column, row).a, 1.0 - std::exp(-kOpacity / kUnit), kAnalyticTolerance);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(TetsPerCube, RaycastBox, ::testing::Values(5, 6));

TEST(Raycast, ImageDoesNotDependOnThreadsOrTiles) {
  const MeshScene scene =
      makeScene(makeSpxStyleMesh(), TransferFunction::makeDefault(0.2, 1.0, 2.0));
  const Camera camera = frameBounds(scene.data.bounds);
  RenderOptions a;
  a.tiles.tilesX = a.tiles.tilesY = 1;
  RenderOptions b;
  b.tiles.tileSizePx = 7;
  Image one, many;
  {
    const ThreadLimit limit(1);
    one = render(scene.data, MethodKind::Raycast, camera, 48, 40, a);
  }
  many = render(scene.data, MethodKind::Raycast, camera, 48, 40, b);
  ASSERT_EQ(one.pixels.size(), many.pixels.size());
  for (std::size_t i = 0; i < one.pixels.size(); ++i) {
    ASSERT_EQ(one.pixels[i], many.pixels[i]) << "pixel " << i;
  }
}

// Compares raycast with the reference pixel by pixel; returns the number of pixels over the
// tolerance and records the largest difference.
int countOverTolerance(const Image& raycast, const Image& reference, double& maxError) {
  int over = 0;
  maxError = 0.0;
  for (std::size_t i = 0; i < raycast.pixels.size(); ++i) {
    double e = 0.0;
    for (int c = 0; c < 4; ++c) {
      e = std::max(e, static_cast<double>(std::abs(raycast.pixels[i][c] - reference.pixels[i][c])));
    }
    maxError = std::max(maxError, e);
    over += e > kReferenceTolerance ? 1 : 0;
  }
  return over;
}

void expectMatchesReference(const MeshScene& scene, const std::vector<Camera>& cameras, int size) {
  RunStats stats;
  RenderOptions options;
  options.method = MethodKind::Raycast;
  const auto raycaster = makeRenderer(scene.data, options, stats);
  options.method = MethodKind::Reference;
  const auto reference = makeRenderer(scene.data, options, stats);
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    SCOPED_TRACE(testing::Message() << "camera " << k);
    const View view(cameras[k], size, size);
    const Image fast = raycaster->renderFrame(view, stats);
    const Image truth = reference->renderFrame(view, stats);
    double maxError = 0.0;
    const int over = countOverTolerance(fast, truth, maxError);
    const auto allowed = static_cast<int>(kSilhouetteFraction * size * size);
    EXPECT_LE(over, allowed) << "max abs error " << maxError;
    double alphaSum = 0.0;
    int covered = 0;
    for (const glm::vec4& p : truth.pixels) {
      alphaSum += p.a;
      covered += p.a > 0.0f ? 1 : 0;
    }
    // A comparison of empty images would prove nothing.
    EXPECT_GT(covered, size * size / 8);
    std::cout << "camera " << k << ": " << covered << " pixels covered, mean alpha "
              << alphaSum / (size * size) << ", max abs error " << maxError << ", " << over
              << " pixels over " << kReferenceTolerance << "\n";
  }
}

// Views of a mesh: framed from +z, from an oblique side, and from inside its bounds.
std::vector<Camera> testCameras(const Bounds3& bounds) {
  std::vector<Camera> cameras;
  cameras.push_back(frameBounds(bounds));
  Camera oblique = frameBounds(bounds);
  const glm::dvec3 centre = 0.5 * (bounds.lo + bounds.hi);
  const double distance = glm::length(oblique.position - centre);
  oblique.position = centre + distance * glm::normalize(glm::dvec3(0.6, -0.5, 0.62));
  oblique.viewUp = {0.0, 0.0, 1.0};
  cameras.push_back(oblique);
  Camera inside = frameBounds(bounds);
  inside.position = centre + 0.1 * (bounds.hi - bounds.lo);
  inside.viewAngleDeg = 70.0;
  inside.viewUp = {0.0, 1.0, 0.0};
  cameras.push_back(inside);
  return cameras;
}

constexpr int kReferenceImagePx = 128;
// The reference takes seconds per frame on 513K tets; a smaller image keeps the test fast.
constexpr int kLargeMeshImagePx = 96;

TEST(RaycastVsReference, Spx) {
  VF_REAL_DATA_OR_SKIP(path, "spx/spx.off");
  const TetMesh mesh = readOffMesh(path);
  const auto& s = mesh.fields.front().values;
  const auto [lo, hi] = std::minmax_element(s.begin(), s.end());
  MeshScene scene = makeScene(mesh, TransferFunction::makeDefault(*lo, *hi, 1.0));
  expectMatchesReference(scene, testCameras(scene.data.bounds), kReferenceImagePx);
}

TEST(RaycastVsReference, OxygenPostNonConvex) {
  VF_REAL_DATA_OR_SKIP(path, "lox_post/postxyz.bin");
  MeshReadOptions read;
  read.plot3dField = "velocity_magnitude";
  const TetMesh mesh = readMesh(path, read);
  const auto& s = mesh.fields.front().values;
  const auto [lo, hi] = std::minmax_element(s.begin(), s.end());
  MeshScene scene = makeScene(mesh, TransferFunction::makeDefault(*lo, *hi, 4.0));
  // The oblique view sees rays leave the mesh into the post's hole and enter again; the framed
  // view adds little but time (the reference is slow on 513K tets).
  std::vector<Camera> cameras = testCameras(scene.data.bounds);
  cameras.erase(cameras.begin());
  expectMatchesReference(scene, cameras, kLargeMeshImagePx);
}

}  // namespace
}  // namespace vf
