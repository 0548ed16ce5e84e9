#include <algorithm>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "datasets/generators.h"
#include "engine/error.h"

namespace vf {
namespace {

// Values are computed in double and stored as float: half a float ulp at 1 is about 6e-8.
constexpr float kFloatStorage = 1e-7f;

TEST(MarschnerLobbVolume, GridCoversTheCubeAndValuesStayInTheUnitInterval) {
  const Volume v = makeMarschnerLobbVolume(41);
  EXPECT_EQ(v.dims, glm::ivec3(41));
  EXPECT_DOUBLE_EQ(v.spacing.x, 2.0 / 40.0);
  EXPECT_EQ(v.origin, glm::dvec3(-1.0));
  EXPECT_EQ(v.sourceType, ScalarType::F32);
  ASSERT_EQ(v.voxels.size(), 41u * 41u * 41u);
  const auto [lo, hi] = std::minmax_element(v.voxels.begin(), v.voxels.end());
  EXPECT_GE(*lo, 0.0f);
  EXPECT_LE(*hi, 1.0f);
}

TEST(MarschnerLobbVolume, ClosedFormValuesOnTheAxis) {
  // On the z axis r = 0, so rho_r = cos(2 pi fM cos 0) = cos(12 pi) = 1 and
  // rho = (1 - sin(pi z / 2) + 2 alpha) / (2 (1 + alpha)) with alpha = 1/4:
  // z = -1 -> 2.5 / 2.5 = 1, z = 0 -> 1.5 / 2.5 = 0.6, z = 1 -> 0.5 / 2.5 = 0.2.
  const Volume v = makeMarschnerLobbVolume(5);
  EXPECT_NEAR(v.at(2, 2, 0), 1.0f, kFloatStorage);
  EXPECT_NEAR(v.at(2, 2, 2), 0.6f, kFloatStorage);
  EXPECT_NEAR(v.at(2, 2, 4), 0.2f, kFloatStorage);
  // At the corner (x, y, z) = (1, 1, 0): r = sqrt 2, rho_r = cos(12 pi cos(pi sqrt(2) / 2)).
  const double rhoR =
      std::cos(12.0 * std::numbers::pi * std::cos(std::numbers::pi * std::sqrt(2.0) / 2.0));
  EXPECT_NEAR(v.at(4, 4, 2), static_cast<float>((1.0 + 0.25 * (1.0 + rhoR)) / 2.5), kFloatStorage);
}

TEST(MarschnerLobbVolume, TooFewSamplesIsAUsageError) {
  EXPECT_THROW(makeMarschnerLobbVolume(1), UsageError);
  EXPECT_THROW(makeMarschnerLobbVolume(0), UsageError);
}

TEST(RampVolume, LinearAlongXFromZeroToOne) {
  const Volume v = makeRampVolume(glm::ivec3(5, 3, 2));
  EXPECT_EQ(v.dims, glm::ivec3(5, 3, 2));
  EXPECT_EQ(v.spacing, glm::dvec3(1.0));
  EXPECT_EQ(v.origin, glm::dvec3(0.0));
  for (int k = 0; k < 2; ++k) {
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 5; ++i) EXPECT_EQ(v.at(i, j, k), static_cast<float>(i / 4.0));
    }
  }
  // One sample along x has nothing to ramp over: it is defined as 0.
  EXPECT_EQ(makeRampVolume(glm::ivec3(1, 2, 2)).voxels, std::vector<float>(4, 0.0f));
}

TEST(ConstantVolume, EveryVoxelHoldsTheValue) {
  const Volume v = makeConstantVolume(glm::ivec3(3, 1, 4), 0.375f);
  EXPECT_EQ(v.voxels, std::vector<float>(12, 0.375f));
  EXPECT_EQ(makeConstantVolume(glm::ivec3(1), 2.0f).voxels, std::vector<float>{2.0f});
}

TEST(VolumeGenerators, NonPositiveDimensionsAreUsageErrors) {
  EXPECT_THROW(makeRampVolume(glm::ivec3(0, 2, 2)), UsageError);
  EXPECT_THROW(makeConstantVolume(glm::ivec3(2, -1, 2), 1.0f), UsageError);
}

}  // namespace
}  // namespace vf
