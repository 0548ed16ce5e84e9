// View::pixelRay against rays worked out by hand from the conventions of engine/camera.h
// (vtkCamera: right = forward x view_up, the view angle the full vertical angle, the parallel scale
// half the viewport height; pixel (i, j) through (i + 0.5, j + 0.5), row 0 at the top; the
// direction has unit component along the view direction). Odd and even sizes, non-square images,
// focal points off the origin and views along no axis. Every expected number below is written out,
// not computed by the code under test.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/camera.h"

namespace vf {
namespace {

constexpr double kTolerance = 1e-14;

void expectVec(const glm::dvec3& got, const glm::dvec3& want, const char* what) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], want[k], kTolerance) << what << " [" << k << "]";
}

TEST(CameraRays, PerspectiveAlongMinusZ3x3At90Degrees) {
  // Eye (0, 0, 5) looking at the origin, up +y, 90 degrees: tan 45 = 1, right = +x.
  Camera c;
  c.position = {0, 0, 5};
  c.focalPoint = {0, 0, 0};
  c.viewAngleDeg = 90;
  const View v(c, 3, 3);
  // Pixel (0, 0): ndc (-2/3, 2/3).
  Ray r = v.pixelRay(0, 0);
  expectVec(r.origin, {0, 0, 5}, "origin");
  expectVec(r.direction, {-2.0 / 3, 2.0 / 3, -1}, "top left");
  // The centre pixel looks at the focal point; (2, 1) is right of it at ndc (2/3, 0).
  expectVec(v.pixelRay(1, 1).direction, {0, 0, -1}, "centre");
  expectVec(v.pixelRay(2, 1).direction, {2.0 / 3, 0, -1}, "right");
  expectVec(v.pixelRay(1, 2).direction, {0, -2.0 / 3, -1}, "bottom");
  EXPECT_NEAR(v.lengthPerDepth(0.5, 0.5), std::sqrt(1 + 8.0 / 9), kTolerance);
}

TEST(CameraRays, PerspectiveAlongMinusXWithZUpOnAWideOddImage) {
  // Eye (3, 0, 0) looking at the origin, up +z: forward -x, right = (-x) x (+z) = +y.
  // 60 degrees: tan 30 = 1 / sqrt(3); 5 x 3 pixels: aspect 5/3.
  Camera c;
  c.position = {3, 0, 0};
  c.focalPoint = {0, 0, 0};
  c.viewUp = {0, 0, 1};
  c.viewAngleDeg = 60;
  const View v(c, 5, 3);
  const double t = 1.0 / std::sqrt(3.0);
  // Pixel (4, 0): ndc (0.8, 2/3).
  expectVec(v.pixelRay(4, 0).direction, {-1, 0.8 * t * 5.0 / 3.0, 2.0 / 3.0 * t}, "(4, 0)");
  // Pixel (0, 2): ndc (-0.8, -2/3).
  expectVec(v.pixelRay(0, 2).direction, {-1, -0.8 * t * 5.0 / 3.0, -2.0 / 3.0 * t}, "(0, 2)");
  // Pixel (2, 1) is the centre of the odd image: straight at the focal point.
  expectVec(v.pixelRay(2, 1).direction, {-1, 0, 0}, "centre");
}

TEST(CameraRays, PerspectiveWithAnOffCentreFocalPointAlongADiagonal) {
  // Eye (3, 2, 1) looking at (2, 1, 0): forward -(1, 1, 1)/sqrt 3; up +y gives
  // right = (1, 0, -1)/sqrt 2 and true up (-1, 2, -1)/sqrt 6. 90 degrees, 4 x 2 pixels: aspect 2.
  Camera c;
  c.position = {3, 2, 1};
  c.focalPoint = {2, 1, 0};
  c.viewAngleDeg = 90;
  const View v(c, 4, 2);
  const glm::dvec3 forward = -glm::dvec3(1, 1, 1) / std::sqrt(3.0);
  const glm::dvec3 right = glm::dvec3(1, 0, -1) / std::sqrt(2.0);
  const glm::dvec3 up = glm::dvec3(-1, 2, -1) / std::sqrt(6.0);
  // Pixel (3, 0): ndc (0.75, 0.5); offsets 0.75 * 1 * 2 along right, 0.5 along up.
  const Ray r = v.pixelRay(3, 0);
  expectVec(r.origin, {3, 2, 1}, "origin");
  expectVec(r.direction, forward + 1.5 * right + 0.5 * up, "(3, 0)");
  // Pixel (0, 1): ndc (-0.75, -0.5).
  expectVec(v.pixelRay(0, 1).direction, forward - 1.5 * right - 0.5 * up, "(0, 1)");
  // The even image has no centre pixel: the focal point projects between pixel centres.
  const glm::dvec2 p = v.project({2, 1, 0});
  EXPECT_NEAR(p.x, 2.0, kTolerance);
  EXPECT_NEAR(p.y, 1.0, kTolerance);
  EXPECT_NEAR(v.depth({2, 1, 0}), std::sqrt(3.0), kTolerance);
}

TEST(CameraRays, ParallelWithAnOffCentreFocalPoint) {
  // Eye (2, -1, 4) looking at (2, -1, 0), up +y: right +x. Scale 1.5 (half height), 4 x 3
  // pixels: half width 2.
  Camera c;
  c.position = {2, -1, 4};
  c.focalPoint = {2, -1, 0};
  c.parallelProjection = true;
  c.parallelScale = 1.5;
  const View v(c, 4, 3);
  // Pixel (3, 2): ndc (0.75, -2/3): origin offset (1.5, -1, 0).
  Ray r = v.pixelRay(3, 2);
  expectVec(r.origin, {3.5, -2, 4}, "(3, 2) origin");
  expectVec(r.direction, {0, 0, -1}, "(3, 2) direction");
  // Pixel (0, 0): ndc (-0.75, 2/3).
  r = v.pixelRay(0, 0);
  expectVec(r.origin, {0.5, 0, 4}, "(0, 0) origin");
  EXPECT_NEAR(v.lengthPerDepth(0.5, 0.5), 1.0, kTolerance);
}

TEST(CameraRays, ParallelAlongADiagonalOnAnOddImage) {
  // Eye (1, 1, 1) looking at the origin, up +z: forward -(1, 1, 1)/sqrt 3,
  // right = forward x up = (-1, 1, 0)/sqrt 2, true up (-1, -1, 2)/sqrt 6. Scale 2, 5 x 5.
  Camera c;
  c.position = {1, 1, 1};
  c.focalPoint = {0, 0, 0};
  c.viewUp = {0, 0, 1};
  c.parallelProjection = true;
  c.parallelScale = 2;
  const View v(c, 5, 5);
  const glm::dvec3 right = glm::dvec3(-1, 1, 0) / std::sqrt(2.0);
  const glm::dvec3 up = glm::dvec3(-1, -1, 2) / std::sqrt(6.0);
  // Pixel (4, 1): ndc (0.8, 0.4): offsets 1.6 along right, 0.8 along up.
  const Ray r = v.pixelRay(4, 1);
  expectVec(r.origin, glm::dvec3(1, 1, 1) + 1.6 * right + 0.8 * up, "(4, 1) origin");
  expectVec(r.direction, -glm::dvec3(1, 1, 1) / std::sqrt(3.0), "(4, 1) direction");
  // The centre pixel's ray starts at the eye.
  expectVec(v.pixelRay(2, 2).origin, {1, 1, 1}, "centre");
}

}  // namespace
}  // namespace vf
