// orbitCamera against turns worked out by hand, and volumeBounds on a small grid.
#include <cmath>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "engine/camera.h"
#include "engine/volume.h"

namespace vf {
namespace {

void expectNear(const glm::dvec3& actual, const glm::dvec3& expected) {
  EXPECT_NEAR(actual.x, expected.x, 1e-12);
  EXPECT_NEAR(actual.y, expected.y, 1e-12);
  EXPECT_NEAR(actual.z, expected.z, 1e-12);
}

Camera onPlusZ() {
  Camera c;
  c.focalPoint = {1.0, 2.0, 3.0};
  c.position = {1.0, 2.0, 5.0};  // 2 in front along +z, looking down -z
  c.viewUp = {0.0, 1.0, 0.0};
  return c;
}

TEST(OrbitCamera, AzimuthTurnsRightHandedAboutTheViewUp) {
  const Camera c = orbitCamera(onPlusZ(), 90.0, 0.0);
  // +z turned a quarter about +y is +x.
  expectNear(c.position, {3.0, 2.0, 3.0});
  expectNear(c.viewUp, {0.0, 1.0, 0.0});
  expectNear(c.focalPoint, {1.0, 2.0, 3.0});
}

TEST(OrbitCamera, ElevationRaisesTheCameraAndTurnsTheViewUp) {
  const Camera c = orbitCamera(onPlusZ(), 0.0, 90.0);
  expectNear(c.position, {1.0, 4.0, 3.0});  // above the focal point
  expectNear(c.viewUp, {0.0, 0.0, -1.0});   // still orthogonal to the view direction
  const Camera down = orbitCamera(onPlusZ(), 0.0, -30.0);
  EXPECT_LT(down.position.y, 2.0);
  EXPECT_NEAR(glm::dot(down.viewUp, down.position - down.focalPoint), 0.0, 1e-12);
}

TEST(OrbitCamera, AzimuthThenElevation) {
  const Camera c = orbitCamera(onPlusZ(), 90.0, 45.0);
  const double h = 2.0 / std::sqrt(2.0);
  expectNear(c.position, {1.0 + h, 2.0 + h, 3.0});
}

TEST(OrbitCamera, ZeroAnglesLeaveTheCameraUntouched) {
  const Camera c = orbitCamera(onPlusZ(), 0.0, 0.0);
  EXPECT_EQ(c.position, onPlusZ().position);
  EXPECT_EQ(c.viewUp, onPlusZ().viewUp);
}

TEST(VolumeBounds, SpanTheVoxelCentres) {
  Volume v;
  v.dims = {3, 2, 1};
  v.spacing = {0.5, 2.0, 1.0};
  v.origin = {-1.0, 0.0, 4.0};
  const Bounds3 b = volumeBounds(v);
  expectNear(b.lo, {-1.0, 0.0, 4.0});
  expectNear(b.hi, {0.0, 2.0, 4.0});
  v.dims = {0, 0, 0};  // empty: no negative extent
  expectNear(volumeBounds(v).hi, v.origin);
}

}  // namespace
}  // namespace vf
