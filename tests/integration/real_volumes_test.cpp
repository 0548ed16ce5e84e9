#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "datasets/volume_io.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

struct Range {
  float lo;
  float hi;
};

Range valueRange(const Volume& v) {
  const auto [lo, hi] = std::minmax_element(v.voxels.begin(), v.voxels.end());
  return {*lo, *hi};
}

double mean(const Volume& v) {
  double sum = 0.0;
  for (float x : v.voxels) sum += x;
  return sum / static_cast<double>(v.voxelCount());
}

// SOURCE.md rounds means and fractions to the digits it prints: half a unit of the last one.
constexpr double kRoundedTo2Decimals = 0.005;
constexpr double kRoundedTo5Decimals = 0.000005;
constexpr double kRoundedToTenthOfAPercent = 0.0005;

bool allFinite(const Volume& v) {
  return std::all_of(v.voxels.begin(), v.voxels.end(), [](float x) { return std::isfinite(x); });
}

// Dims and ranges are the "Verified" lines of each folder's SOURCE.md; the stored values are the
// files' own (integers or float32), so the ranges compare exactly.

TEST(RealVolumes, IronProtVtkStructuredPoints) {
  VF_REAL_DATA_OR_SKIP(path, "ironprot/ironProt.vtk");
  ASSERT_TRUE(isVolumeFile(path));
  const Volume v = readVolume(path);
  EXPECT_EQ(v.dims, glm::ivec3(68, 68, 68));
  EXPECT_EQ(v.sourceType, ScalarType::U8);
  const Range r = valueRange(v);
  EXPECT_EQ(r.lo, 0.0f);
  EXPECT_EQ(r.hi, 255.0f);
  EXPECT_NEAR(mean(v), 13.14, kRoundedTo2Decimals);
}

TEST(RealVolumes, NeghipSlc) {
  VF_REAL_DATA_OR_SKIP(path, "neghip_slc/neghip.slc");
  ASSERT_TRUE(isVolumeFile(path));
  const Volume v = readVolume(path);
  EXPECT_EQ(v.dims, glm::ivec3(66, 66, 66));
  EXPECT_EQ(v.spacing, glm::dvec3(1.0));
  const Range r = valueRange(v);
  EXPECT_EQ(r.lo, 0.0f);
  EXPECT_EQ(r.hi, 255.0f);
  EXPECT_NEAR(mean(v), 16.78, kRoundedTo2Decimals);
  // SOURCE.md: 42.3 % of the voxels are non-zero.
  const auto nonZero =
      std::count_if(v.voxels.begin(), v.voxels.end(), [](float x) { return x != 0; });
  EXPECT_NEAR(static_cast<double>(nonZero) / static_cast<double>(v.voxelCount()), 0.423,
              kRoundedToTenthOfAPercent);
}

TEST(RealVolumes, HeadsqNrrdSliceSeries) {
  VF_REAL_DATA_OR_SKIP(path, "headsq/quarter.nhdr");
  ASSERT_TRUE(isVolumeFile(path));
  const Volume v = readVolume(path);
  EXPECT_EQ(v.dims, glm::ivec3(64, 64, 93));
  EXPECT_EQ(v.sourceType, ScalarType::I16);
  EXPECT_DOUBLE_EQ(v.spacing.x, 3.2);
  EXPECT_DOUBLE_EQ(v.spacing.y, 3.2);
  EXPECT_DOUBLE_EQ(v.spacing.z, 1.5);
  const Range r = valueRange(v);
  EXPECT_EQ(r.lo, 0.0f);
  EXPECT_EQ(r.hi, 3926.0f);
}

TEST(RealVolumes, HeadMrMetaImage) {
  VF_REAL_DATA_OR_SKIP(path, "headmr/HeadMRVolume.mhd");
  ASSERT_TRUE(isVolumeFile(path));
  const Volume v = readVolume(path);
  EXPECT_EQ(v.dims, glm::ivec3(48, 62, 42));
  EXPECT_EQ(v.sourceType, ScalarType::U8);
  EXPECT_EQ(v.spacing, glm::dvec3(4.0));
  const Range r = valueRange(v);
  EXPECT_EQ(r.lo, 0.0f);
  EXPECT_EQ(r.hi, 255.0f);
}

TEST(RealVolumes, HydrogenVti) {
  VF_REAL_DATA_OR_SKIP(path, "hydrogen_vti/hydrogen.vti");
  ASSERT_TRUE(isVolumeFile(path));
  const Volume v = readVolume(path);
  EXPECT_EQ(v.dims, glm::ivec3(64, 64, 64));
  EXPECT_EQ(v.sourceType, ScalarType::F32);
  EXPECT_TRUE(allFinite(v));
  const Range r = valueRange(v);
  EXPECT_EQ(r.lo, 0.0f);
  EXPECT_EQ(r.hi, 1.0f);
  EXPECT_NEAR(mean(v), 0.01852, kRoundedTo5Decimals);
}

TEST(RealVolumes, CarotidVtkStructuredPoints) {
  VF_REAL_DATA_OR_SKIP(path, "carotid/carotid.vtk");
  ASSERT_TRUE(isVolumeFile(path));
  const Volume v = readVolume(path);
  EXPECT_EQ(v.dims, glm::ivec3(76, 49, 45));
  EXPECT_EQ(v.sourceType, ScalarType::F32);
  EXPECT_EQ(v.origin, glm::dvec3(100, 80, 1));
  EXPECT_TRUE(allFinite(v));
  const Range r = valueRange(v);
  EXPECT_EQ(r.lo, 0.0f);
  EXPECT_EQ(r.hi, 580.0f);
}

}  // namespace
}  // namespace vf
