// Image files and `compare` metrics against numbers computed by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "engine/error.h"
#include "engine/image_io.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

// Metrics are accumulated in double from float pixels holding dyadic values, so they are exact
// up to double rounding.
constexpr double kMetricTolerance = 1e-12;

Image filled(int w, int h, glm::vec4 value) {
  Image image(w, h);
  for (glm::vec4& p : image.pixels) p = value;
  return image;
}

TEST(ImageCompare, IdenticalImagesHaveZeroErrorAndInfinitePsnr) {
  const Image a = filled(5, 3, {0.1f, 0.2f, 0.3f, 0.4f});
  const ImageComparison c = compareImages(a, a, 0.0);
  EXPECT_EQ(c.widthPx, 5);
  EXPECT_EQ(c.heightPx, 3);
  EXPECT_EQ(c.overall.rmse, 0.0);
  EXPECT_EQ(c.overall.maxAbs, 0.0);
  EXPECT_TRUE(std::isinf(c.overall.psnr) && c.overall.psnr > 0);
  for (const ChannelError& e : c.channel) {
    EXPECT_EQ(e.rmse, 0.0);
    EXPECT_TRUE(std::isinf(e.psnr));
  }
  EXPECT_EQ(c.pixelsOverTolerance, 0);
}

TEST(ImageCompare, KnownPerturbationGivesComputedNumbers) {
  // 4 x 4 pixels of 0.25; B differs at pixel (1, 2) by +0.125 in r and +0.25 in a, and at
  // pixel (3, 0) by -0.0625 in g.
  const Image a = filled(4, 4, glm::vec4(0.25f));
  Image b = a;
  b.at(1, 2).r += 0.125f;
  b.at(1, 2).a += 0.25f;
  b.at(3, 0).g -= 0.0625f;
  const ImageComparison c = compareImages(a, b, 0.1);
  // RMSE over all 16 * 4 values, and per channel over 16 values; PSNR = -20 log10(RMSE).
  const double sumSquares = 0.125 * 0.125 + 0.25 * 0.25 + 0.0625 * 0.0625;
  EXPECT_NEAR(c.overall.rmse, std::sqrt(sumSquares / 64), kMetricTolerance);
  EXPECT_NEAR(c.overall.psnr, -20 * std::log10(std::sqrt(sumSquares / 64)), 1e-9);
  EXPECT_NEAR(c.overall.maxAbs, 0.25, kMetricTolerance);
  EXPECT_EQ(c.maxErrorX, 1);
  EXPECT_EQ(c.maxErrorY, 2);
  EXPECT_NEAR(c.channel[0].rmse, std::sqrt(0.125 * 0.125 / 16), kMetricTolerance);  // 0.03125
  EXPECT_NEAR(c.channel[0].psnr, -20 * std::log10(0.03125), 1e-9);                  // 30.103 dB
  EXPECT_NEAR(c.channel[0].maxAbs, 0.125, kMetricTolerance);
  EXPECT_NEAR(c.channel[1].rmse, std::sqrt(0.0625 * 0.0625 / 16), kMetricTolerance);
  EXPECT_EQ(c.channel[2].rmse, 0.0);
  EXPECT_TRUE(std::isinf(c.channel[2].psnr));
  EXPECT_NEAR(c.channel[3].rmse, std::sqrt(0.25 * 0.25 / 16), kMetricTolerance);
  // Tolerance 0.1: only pixel (1, 2) has a channel over it (counted once although two are).
  EXPECT_EQ(c.pixelsOverTolerance, 1);
  // Tolerance 0.05: pixel (3, 0) joins.
  EXPECT_EQ(compareImages(a, b, 0.05).pixelsOverTolerance, 2);
}

TEST(ImageCompare, DifferentSizesAreADataError) {
  try {
    compareImages(Image(4, 4), Image(4, 5), 0.0, "left.exr", "right.exr");
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("left.exr is 4x4, right.exr is 4x5"), std::string::npos)
        << e.what();
  }
}

Image gradient(int w, int h) {
  // Premultiplied values with rgb <= alpha, as the emission-absorption model produces.
  Image image(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float alpha = (x + 1.0f) / w;
      image.at(x, y) = {alpha * 0.9f, alpha * (y + 0.5f) / h, alpha * 0.1f, alpha};
    }
  }
  image.at(0, 0) = glm::vec4(0.0f);  // fully transparent
  return image;
}

TEST(ImageIo, ExrRoundTripIsBitExact) {
  const auto dir = test::scratchDir("exr");
  const Image image = gradient(7, 5);
  writeImage(image, dir / "a.exr");
  const Image back = readImage(dir / "a.exr");
  ASSERT_EQ(back.width, 7);
  ASSERT_EQ(back.height, 5);
  EXPECT_EQ(back.pixels, image.pixels);
}

TEST(ImageIo, PngStoresStraightAlphaAndRoundTripsWithinQuantization) {
  // Straight color c / a and alpha each carry 0.5 / 255 of rounding; premultiplying again gives
  // |error| <= (0.5 + 0.5 * (c / a)) / 255 <= 1 / 255 for c <= a.
  const auto dir = test::scratchDir("png");
  Image image = gradient(8, 4);
  image.at(3, 1) = {0.25f, 0.0f, 0.5f, 0.5f};  // straight (0.5, 0, 1, 0.5)
  writeImage(image, dir / "a.png");
  const Image back = readImage(dir / "a.png");
  const ImageComparison c = compareImages(image, back, 0.0);
  EXPECT_LE(c.overall.maxAbs, 1.0 / 255 + 1e-6);
  // A premultiplied image written as is would read back 0.25 * 0.5 in r, not 0.25.
  EXPECT_NEAR(back.at(3, 1).r, 0.25, 1.0 / 255);
  EXPECT_NEAR(back.at(3, 1).b, 0.5, 1.0 / 255);
  EXPECT_EQ(back.at(0, 0), glm::vec4(0.0f));
}

TEST(ImageIo, FailedWriteLeavesExistingFileAndNoTemporary) {
  const auto dir = test::scratchDir("atomic");
  { std::ofstream(dir / "keep.png") << "old"; }
  EXPECT_THROW(writeImage(Image(), dir / "keep.png"), DataError);  // empty image: refused
  std::ifstream in(dir / "keep.png");
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(content, "old");
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) entries += e.exists() ? 1 : 0;
  EXPECT_EQ(entries, 1);
  EXPECT_THROW(writeImage(gradient(2, 2), dir / "missing-folder" / "a.exr"), DataError);
  EXPECT_THROW(writeImage(gradient(2, 2), dir / "a.jpg"), UsageError);
}

TEST(ImageIo, UnreadableFileNamesTheFile) {
  const auto dir = test::scratchDir("bad");
  { std::ofstream(dir / "junk.exr") << "not an image"; }
  for (const auto& path : {dir / "junk.exr", dir / "absent.png"}) {
    try {
      readImage(path);
      FAIL() << "expected DataError";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
  }
}

TEST(ImageIo, DiffHeatMapIsBrightestWhereTheErrorIsLargest) {
  const auto dir = test::scratchDir("diff");
  const Image a = filled(6, 4, glm::vec4(0.5f));
  Image b = a;
  b.at(2, 1).g = 0.9f;
  b.at(4, 3).b = 0.6f;
  writeDiffImage(a, b, dir / "diff.png");
  const Image heat = readImage(dir / "diff.png");
  ASSERT_EQ(heat.width, 6);
  ASSERT_EQ(heat.height, 4);
  auto brightness = [&](int x, int y) {
    const glm::vec4 p = heat.at(x, y);
    return p.r + p.g + p.b;
  };
  EXPECT_GT(brightness(2, 1), brightness(4, 3));
  EXPECT_GT(brightness(4, 3), brightness(0, 0));
  EXPECT_EQ(heat.at(0, 0).a, 1.0f);
}

}  // namespace
}  // namespace vf
