// The reference renderer against closed forms on tetrahedralized boxes("Analytic" and
// "Ties"): every expected pixel is computed from the ray itself, not from a stored image.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "engine/renderer.h"
#include "passes/render_methods.h"
#include "tests/support/geometry.h"

namespace vf {
namespace {

// Pixels are stored as float: 6e-8 relative, so 1e-6 absolute covers values in [0, 1] with a
// wide margin while any lost or doubled segment (>= 1e-2 here) stands out.
constexpr double kPixelTolerance = 1e-6;

Image renderReference(const TetMesh& mesh, const TransferFunction& tf, const Camera& camera,
                      int widthPx, int heightPx) {
  SceneData data;
  auto shared = std::make_shared<const TetMesh>(mesh);
  data.topology = std::make_shared<const MeshTopology>(buildTopology(*shared));
  data.scalars = &shared->fields[0];
  data.mesh = shared;
  data.transferFunction = tf;
  RenderOptions options;
  options.method = MethodKind::Reference;
  RunStats stats;
  const auto renderer = makeRenderer(data, options, stats);
  return renderer->renderFrame(View(camera, widthPx, heightPx), stats);
}

TetMesh merge(const TetMesh& a, const TetMesh& b) {
  TetMesh out = a;
  const auto offset = static_cast<int32_t>(a.positions.size());
  out.positions.insert(out.positions.end(), b.positions.begin(), b.positions.end());
  out.fields[0].values.insert(out.fields[0].values.end(), b.fields[0].values.begin(),
                              b.fields[0].values.end());
  for (Tet t : b.tets)
    out.tets.push_back({t[0] + offset, t[1] + offset, t[2] + offset, t[3] + offset});
  return out;
}

Camera alongMinusZ(glm::dvec3 centre, double parallelScale) {
  Camera c;
  c.position = centre + glm::dvec3(0, 0, 5);
  c.focalPoint = centre;
  c.viewUp = {0, 1, 0};
  c.parallelProjection = true;
  c.parallelScale = parallelScale;
  return c;
}

// Constant color C and extinction tau: alpha = 1 - exp(-tau L), rgb = C alpha.
glm::dvec4 constantSegment(glm::dvec3 color, double tau, double length) {
  const double alpha = -std::expm1(-tau * length);
  return {color * alpha, alpha};
}

void expectPixel(const Image& image, int x, int y, glm::dvec4 want, const std::string& what) {
  const glm::vec4 got = image.at(x, y);
  for (int c = 0; c < 4; ++c) {
    ASSERT_NEAR(got[c], want[c], kPixelTolerance)
        << what << ": pixel (" << x << ", " << y << ") channel " << c;
  }
}

const glm::dvec3 kColor(0.8, 0.6, 0.3);

TransferFunction constantTf(double opacity, double unitDistance) {
  return TransferFunction({{0.0, kColor}}, {{0.0, opacity}}, unitDistance);
}

class ConstantBox : public ::testing::TestWithParam<int> {};

TEST_P(ConstantBox, EveryCoveredPixelSeesOneMinusExpOfDepth) {
  // Box [-0.7, 0.6] x [-0.45, 0.5] x [-0.5, 0.5] in 3 x 2 x 4 cubes, viewed along -z: every ray
  // through the box crosses L = 1, so alpha = 1 - exp(-a L / d). Pixel centres are odd multiples
  // of 1/64, never on the box's silhouette.
  const glm::dvec3 lo(-0.7, -0.45, -0.5), hi(0.6, 0.5, 0.5);
  const TetMesh mesh = makeBoxMesh(lo, hi, {3, 2, 4}, GetParam(), 0.5, glm::dvec3(0.0));
  const double opacity = 0.7, unitDistance = 0.4;
  const Camera camera = alongMinusZ({0, 0, 0}, 1.0);
  const Image image = renderReference(mesh, constantTf(opacity, unitDistance), camera, 64, 64);
  const View view(camera, 64, 64);
  int covered = 0;
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      const Ray ray = view.pixelRay(x, y);
      const bool inside =
          ray.origin.x > lo.x && ray.origin.x < hi.x && ray.origin.y > lo.y && ray.origin.y < hi.y;
      covered += inside ? 1 : 0;
      expectPixel(image, x, y,
                  inside ? constantSegment(kColor, opacity / unitDistance, 1.0) : glm::dvec4(0.0),
                  "constant box");
    }
  }
  EXPECT_GT(covered, 1000);
}

TEST_P(ConstantBox, LinearRampAlongViewAxisMatchesErfClosedForm) {
  // scalar = 0.5 - z runs 0 -> 1 from the front face (z = 0.5) to the back; opacity 0 -> A and
  // color Cf -> Cb are linear in it, so along every ray tau goes 0 -> A / d over L = 1 and
  // Psi = sqrt(pi / (2b)) erf(sqrt(b / 2)), b = A L / d; I = Cf (1 - Psi) + Cb (Psi - zeta).
  const glm::dvec3 lo(-0.5, -0.5, -0.5), hi(0.5, 0.5, 0.5);
  const TetMesh mesh = makeBoxMesh(lo, hi, {2, 2, 4}, GetParam(), 0.5, {0.0, 0.0, -1.0});
  const glm::dvec3 cf(0.9, 0.2, 0.1), cb(0.1, 0.3, 0.9);
  const double opacityBack = 2.5, unitDistance = 0.5;
  const TransferFunction tf({{0.0, cf}, {1.0, cb}}, {{0.0, 0.0}, {1.0, opacityBack}}, unitDistance);
  const Camera camera = alongMinusZ({0, 0, 0}, 0.75);
  const Image image = renderReference(mesh, tf, camera, 32, 32);
  const View view(camera, 32, 32);
  const double b = opacityBack / unitDistance;
  const double psi = std::sqrt(M_PI / (2 * b)) * std::erf(std::sqrt(b / 2));
  const double zeta = std::exp(-b / 2);
  const glm::dvec4 want(cf * (1 - psi) + cb * (psi - zeta), 1 - zeta);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 32; ++x) {
      const Ray ray = view.pixelRay(x, y);
      const bool inside = std::abs(ray.origin.x) < 0.5 && std::abs(ray.origin.y) < 0.5;
      expectPixel(image, x, y, inside ? want : glm::dvec4(0.0), "ramp");
    }
  }
}

TEST_P(ConstantBox, GapBetweenTwoBoxesContributesNothing) {
  // Two boxes, z in [0.25, 0.75] and [-0.75, -0.25], along the same rays: L = 0.5 + 0.5; the
  // gap of 0.5 between the front box's exit and the back box's entry is empty space.
  const TetMesh front = makeBoxMesh({-0.5, -0.5, 0.25}, {0.5, 0.5, 0.75}, {2, 2, 1}, GetParam(),
                                    0.5, glm::dvec3(0.0));
  const TetMesh back = makeBoxMesh({-0.5, -0.5, -0.75}, {0.5, 0.5, -0.25}, {2, 2, 2}, GetParam(),
                                   0.5, glm::dvec3(0.0));
  const double opacity = 1.2, unitDistance = 1.0;
  const Camera camera = alongMinusZ({0, 0, 0}, 0.75);
  const Image image =
      renderReference(merge(front, back), constantTf(opacity, unitDistance), camera, 32, 32);
  const View view(camera, 32, 32);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 32; ++x) {
      const Ray ray = view.pixelRay(x, y);
      const bool inside = std::abs(ray.origin.x) < 0.5 && std::abs(ray.origin.y) < 0.5;
      expectPixel(image, x, y, inside ? constantSegment(kColor, opacity, 1.0) : glm::dvec4(0.0),
                  "two boxes");
    }
  }
}

TEST_P(ConstantBox, NonConvexNotchIsEmptySpace) {
  // 3 x 1 x 2 cubes of size 0.5 along x and z with the top middle cube removed (a U seen from
  // the side), viewed along -x: rays through the top layer cross the two outer cubes only
  // (L = 1, the notch between them is empty), rays through the bottom layer cross all three.
  const int tetsPerCube = GetParam();
  TetMesh mesh = makeBoxMesh({-0.75, -0.25, -0.5}, {0.75, 0.25, 0.5}, {3, 1, 2}, tetsPerCube, 0.5,
                             glm::dvec3(0.0));
  const int notch = 1 + 3 * (0 + 1 * 1);  // cube (1, 0, 1): i + nx (j + ny k)
  mesh.tets.erase(mesh.tets.begin() + notch * tetsPerCube,
                  mesh.tets.begin() + (notch + 1) * tetsPerCube);
  Camera camera;
  camera.position = {5, 0, 0};
  camera.focalPoint = {0, 0, 0};
  camera.viewUp = {0, 0, 1};
  camera.parallelProjection = true;
  camera.parallelScale = 0.75;
  const double opacity = 0.9;
  const Image image = renderReference(mesh, constantTf(opacity, 1.0), camera, 32, 32);
  const View view(camera, 32, 32);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 32; ++x) {
      const Ray ray = view.pixelRay(x, y);
      const bool inside = std::abs(ray.origin.y) < 0.25 && std::abs(ray.origin.z) < 0.5;
      const double length = ray.origin.z > 0.0 ? 1.0 : 1.5;
      expectPixel(image, x, y, inside ? constantSegment(kColor, opacity, length) : glm::dvec4(0.0),
                  "notch");
    }
  }
}

TEST_P(ConstantBox, NearDepthClipsAndNothingBehindTheCameraCounts) {
  // Parallel camera on the plane z = 0.1 inside the box [-0.5, 0.5]^3, looking along -z: only
  // z in [-0.5, 0.1] is in front of it (L = 0.6). With the camera at z = 5 and nearDepth = 4.9
  // the same part remains.
  const TetMesh mesh =
      makeBoxMesh({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}, {2, 2, 2}, GetParam(), 0.5, glm::dvec3(0.0));
  const double opacity = 2.0;
  Camera inside = alongMinusZ({0, 0, 0}, 0.75);
  inside.position = {0, 0, 0.1};
  Camera near = alongMinusZ({0, 0, 0}, 0.75);
  near.nearDepth = 4.9;
  for (const Camera& camera : {inside, near}) {
    const Image image = renderReference(mesh, constantTf(opacity, 1.0), camera, 32, 32);
    const View view(camera, 32, 32);
    for (int y = 0; y < 32; ++y) {
      for (int x = 0; x < 32; ++x) {
        const Ray ray = view.pixelRay(x, y);
        const bool covered = std::abs(ray.origin.x) < 0.5 && std::abs(ray.origin.y) < 0.5;
        expectPixel(image, x, y, covered ? constantSegment(kColor, opacity, 0.6) : glm::dvec4(0.0),
                    "clipped");
      }
    }
  }
}

TEST_P(ConstantBox, PerspectiveCameraInsideSeesThePartialLength) {
  // Perspective eye inside the box [-1, 1]^3, once at a grid vertex (the centre: the eye lies
  // on many cells at once) and once at a generic point, with and without a near depth: each
  // ray's length is its chord from max(near, 0) to where it leaves the box.
  const glm::dvec3 lo(-1.0), hi(1.0);
  const TetMesh mesh = makeBoxMesh(lo, hi, {2, 2, 2}, GetParam(), 0.5, glm::dvec3(0.0));
  const double opacity = 0.8;
  for (glm::dvec3 eye : {glm::dvec3(0.0), glm::dvec3(0.11, -0.23, 0.37)}) {
    for (double nearDepth : {0.0, 0.3}) {
      Camera camera;
      camera.position = eye;
      camera.focalPoint = eye + glm::dvec3(0.2, 0.1, -1.0);
      camera.viewUp = {0, 1, 0};
      camera.viewAngleDeg = 100.0;
      camera.nearDepth = nearDepth;
      const Image image = renderReference(mesh, constantTf(opacity, 1.0), camera, 24, 24);
      const View view(camera, 24, 24);
      for (int y = 0; y < 24; ++y) {
        for (int x = 0; x < 24; ++x) {
          const Ray ray = view.pixelRay(x, y);
          const auto [t0, t1] = test::boxInterval(ray, lo, hi);
          const double length = (t1 - std::max(nearDepth, 0.0)) * glm::length(ray.direction);
          expectPixel(image, x, y, constantSegment(kColor, opacity, std::max(length, 0.0)),
                      "inside, near " + std::to_string(nearDepth));
        }
      }
    }
  }
}

// Ties. A grid of 0.5-cubes over [-1.25, 1.25]^2 x [-0.5, 0.5] viewed along -z by a parallel
// camera shifted by half a pixel, so that the pixel centres are exactly the multiples of 1/8 in
// x and y (all exact in binary): rays pass exactly through grid edges, vertices and the cubes'
// face diagonals, and run along the vertical edges. The field s = 0.5 + 0.2 x - 0.1 y + 0.2 z is
// linear, the extinction constant and the color linear in s, so every ray has the closed form
// alpha = 1 - exp(-tau L), Psi = (1 - zeta) / (tau L), I = C(s_f) (1 - Psi) + C(s_b) (Psi - zeta).
const glm::dvec3 kGradient(0.2, -0.1, 0.2);
constexpr double kOffset = 0.5;
const glm::dvec3 kCf(0.9, 0.1, 0.2), kCb(0.1, 0.8, 0.7);

TransferFunction tieTf(double opacity) {
  // Color nodes at 0 and 1 bracket every scalar of the grid (s in [0.025, 0.975]).
  return TransferFunction({{0.0, kCf}, {1.0, kCb}}, {{0.0, opacity}, {1.0, opacity}}, 1.0);
}

glm::dvec4 linearFieldSegment(double sf, double sb, double tau, double length) {
  if (!(length > 0.0)) return glm::dvec4(0.0);
  const double zeta = std::exp(-tau * length);
  const double psi = (1 - zeta) / (tau * length);
  const glm::dvec3 cf = kCf + sf * (kCb - kCf);
  const glm::dvec3 cb = kCf + sb * (kCb - kCf);
  return {cf * (1 - psi) + cb * (psi - zeta), 1 - zeta};
}

class Ties : public ::testing::TestWithParam<int> {};

TEST_P(Ties, RaysThroughEdgesAndVerticesAlongAnAxis) {
  const glm::dvec3 lo(-1.25, -1.25, -0.5), hi(1.25, 1.25, 0.5);
  const TetMesh mesh = makeBoxMesh(lo, hi, {5, 5, 2}, GetParam(), kOffset, kGradient);
  const double opacity = 1.5;
  Camera camera = alongMinusZ({1.0 / 16, 1.0 / 16, 0}, 1.0);
  const Image image = renderReference(mesh, tieTf(opacity), camera, 16, 16);
  const View view(camera, 16, 16);
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) {
      const Ray ray = view.pixelRay(x, y);
      ASSERT_EQ(ray.origin.x * 8, std::round(ray.origin.x * 8));  // on the 1/8 lattice
      const double s = kOffset + kGradient.x * ray.origin.x + kGradient.y * ray.origin.y;
      expectPixel(image, x, y,
                  linearFieldSegment(s + kGradient.z * hi.z, s + kGradient.z * lo.z, opacity, 1.0),
                  "axis ties");
    }
  }
}

TEST_P(Ties, RaysAtFortyFiveDegrees) {
  // The same grid seen along (-1, 0, -1): rays lie in the planes of the cubes' xz face diagonals
  // and cross edges and vertices to within rounding. Each ray's chord is computed by the slab
  // method and the scalar at its ends from the linear field.
  const glm::dvec3 lo(-1.25, -1.25, -0.5), hi(1.25, 1.25, 0.5);
  const TetMesh mesh = makeBoxMesh(lo, hi, {5, 5, 2}, GetParam(), kOffset, kGradient);
  const double opacity = 1.5;
  Camera camera;
  camera.position = {5, 0, 5};
  camera.focalPoint = {0, 0, 0};
  camera.viewUp = {0, 1, 0};
  camera.parallelProjection = true;
  camera.parallelScale = 1.0;
  const Image image = renderReference(mesh, tieTf(opacity), camera, 24, 24);
  const View view(camera, 24, 24);
  int covered = 0;
  for (int y = 0; y < 24; ++y) {
    for (int x = 0; x < 24; ++x) {
      const Ray ray = view.pixelRay(x, y);
      const auto [t0, t1] = test::boxInterval(ray, lo, hi);
      glm::dvec4 want(0.0);
      if (t1 > t0) {
        ++covered;
        auto scalarAt = [&](double t) {
          return kOffset + glm::dot(kGradient, ray.origin + t * ray.direction);
        };
        want = linearFieldSegment(scalarAt(t0), scalarAt(t1), opacity,
                                  (t1 - t0) * glm::length(ray.direction));
      }
      expectPixel(image, x, y, want, "45 degree ties");
    }
  }
  EXPECT_GT(covered, 200);
}

TEST_P(Ties, RaysAtFortyFiveDegreesThroughVertices) {
  // The grid turned by 45 degrees about y instead of the camera, with the exact map
  // (x, y, z) -> (x - z, y, x + z) (a rotation scaled by sqrt 2): the axis-aligned rays still sit
  // on the 1/8 lattice, so they pass exactly through vertices and cross edges exactly, now
  // obliquely to the cubes. Expected values come from the ray mapped back into the grid frame,
  // where the chord and the linear field are as before.
  const glm::dvec3 lo(-1.25, -1.25, -0.5), hi(1.25, 1.25, 0.5);
  TetMesh mesh = makeBoxMesh(lo, hi, {5, 5, 2}, GetParam(), kOffset, kGradient);
  for (glm::vec3& p : mesh.positions) p = glm::vec3(p.x - p.z, p.y, p.x + p.z);
  const double opacity = 1.5;
  const Camera camera = alongMinusZ({1.0 / 16, 1.0 / 16, 0}, 1.0);
  const Image image = renderReference(mesh, tieTf(opacity), camera, 16, 16);
  const View view(camera, 16, 16);
  auto toGrid = [](glm::dvec3 p) { return glm::dvec3(0.5 * (p.x + p.z), p.y, 0.5 * (p.z - p.x)); };
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) {
      const Ray ray = view.pixelRay(x, y);
      const Ray gridRay{toGrid(ray.origin), toGrid(ray.direction)};
      const auto [t0, t1] = test::boxInterval(gridRay, lo, hi);
      ASSERT_LT(t0, t1);
      auto scalarAt = [&](double t) {
        return kOffset + glm::dot(kGradient, gridRay.origin + t * gridRay.direction);
      };
      expectPixel(image, x, y, linearFieldSegment(scalarAt(t0), scalarAt(t1), opacity, t1 - t0),
                  "45 degree vertex ties");
    }
  }
}

INSTANTIATE_TEST_SUITE_P(TetsPerCube, ConstantBox, ::testing::Values(5, 6));
INSTANTIATE_TEST_SUITE_P(TetsPerCube, Ties, ::testing::Values(5, 6));

}  // namespace
}  // namespace vf
