// The premultiplied over operator of the bricks method (Sepia-2 section 3.2): associativity, the
// transparent identity, and the paper's claim that blending the composites of consecutive pieces
// of a ray equals the serial composite of the whole ray, checked numerically; then the two
// blending schedules against a serial per-pixel composite.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "passes/bricks/bricks_types.h"

namespace vf {
namespace {

using detail::over;

// One over costs two roundings per channel on values <= 1 (ulp 2^-23 ~ 1.2e-7); three operators
// regrouped differ by a few ulps: 1e-6 leaves a factor ~2 of margin.
constexpr float kRegroupTolerance = 1e-6f;
// Rays of up to 400 samples regrouped into up to 64 pieces: the rounding differences grow with
// the number of operations; measured at most 1.1e-6 over many seeds, so 4e-6 leaves a factor 4,
// while a wrong order gives errors of order 0.1.
constexpr float kLongChainTolerance = 4e-6f;

// A fixed seed per test, so that every run tests the same values; VF_TEST_SEED=<seed> explores
// others (the seed is printed).
std::mt19937 seededEngine(const char* test) {
  const char* chosen = std::getenv("VF_TEST_SEED");
  std::uint32_t seed = 2166136261u;  // FNV-1a of the test's name
  for (const char* c = test; *c != '\0'; ++c)
    seed = (seed ^ static_cast<unsigned char>(*c)) * 16777619u;
  if (chosen != nullptr) seed = static_cast<std::uint32_t>(std::strtoul(chosen, nullptr, 10));
  std::cout << test << ": seed " << seed << " (replay with VF_TEST_SEED=" << seed << ")\n";
  return std::mt19937(seed);
}

glm::vec4 randomPremultiplied(std::mt19937& rng) {
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const float a = unit(rng);
  // Premultiplied: every color channel is at most alpha.
  return {a * unit(rng), a * unit(rng), a * unit(rng), a};
}

float maxAbs(const glm::vec4& a, const glm::vec4& b) {
  float m = 0.0f;
  for (int c = 0; c < 4; ++c) m = std::max(m, std::fabs(a[c] - b[c]));
  return m;
}

TEST(BlendOperator, IsAssociative) {
  std::mt19937 rng = seededEngine("IsAssociative");
  for (int i = 0; i < 100000; ++i) {
    const glm::vec4 a = randomPremultiplied(rng), b = randomPremultiplied(rng),
                    c = randomPremultiplied(rng);
    ASSERT_LE(maxAbs(over(over(a, b), c), over(a, over(b, c))), kRegroupTolerance) << "i=" << i;
  }
}

TEST(BlendOperator, TransparentBlackIsTheIdentityExactly) {
  std::mt19937 rng = seededEngine("TransparentBlackIsTheIdentityExactly");
  const glm::vec4 zero(0.0f);
  for (int i = 0; i < 10000; ++i) {
    const glm::vec4 a = randomPremultiplied(rng);
    // 0 + 1 * a and a + (1 - a.a) * 0 are exact in floating point.
    ASSERT_EQ(over(zero, a), a);
    ASSERT_EQ(over(a, zero), a);
  }
}

TEST(BlendOperator, OpaqueFrontHidesTheBack) {
  std::mt19937 rng = seededEngine("OpaqueFrontHidesTheBack");
  for (int i = 0; i < 1000; ++i) {
    glm::vec4 front = randomPremultiplied(rng);
    front /= std::max(front.a, 1e-3f);
    front.a = 1.0f;
    ASSERT_EQ(over(front, randomPremultiplied(rng)), front);
  }
}

// Section 3.2's proof: the ray's front-to-back sum split into consecutive pieces, each piece
// composited on its own from transparent, and the pieces blended with over in order, equals the
// serial composite of the whole ray.
TEST(BlendOperator, BlendedPiecesEqualTheSerialComposite) {
  std::mt19937 rng = seededEngine("BlendedPiecesEqualTheSerialComposite");
  std::uniform_int_distribution<int> lengthDist(1, 400);
  for (int trial = 0; trial < 2000; ++trial) {
    const int n = lengthDist(rng);
    std::vector<glm::vec4> samples(static_cast<std::size_t>(n));
    for (auto& s : samples) {
      s = randomPremultiplied(rng);
      s *= 0.05f;  // thin samples, as in volume rendering, so that a long ray stays translucent
    }
    glm::vec4 serial(0.0f);
    for (const auto& s : samples) serial = over(serial, s);

    std::uniform_int_distribution<int> piecesDist(1, std::min(n, 64));
    const int pieces = piecesDist(rng);
    std::vector<int> cuts = {0, n};
    std::uniform_int_distribution<int> cutDist(1, std::max(1, n - 1));
    for (int p = 1; p < pieces; ++p) cuts.push_back(cutDist(rng));
    std::sort(cuts.begin(), cuts.end());
    glm::vec4 blended(0.0f);
    for (std::size_t p = 0; p + 1 < cuts.size(); ++p) {
      glm::vec4 piece(0.0f);
      for (int k = cuts[p]; k < cuts[p + 1]; ++k) piece = over(piece, samples[k]);
      blended = over(blended, piece);
    }
    ASSERT_LE(maxAbs(serial, blended), kLongChainTolerance)
        << "trial " << trial << ", " << n << " samples in " << pieces << " pieces";
  }
}

TEST(BlendOperator, OrderMatters) {
  // Over is not commutative: an opaque red in front of an opaque blue shows red, not blue.
  const glm::vec4 red(1, 0, 0, 1), blue(0, 0, 1, 1);
  EXPECT_EQ(over(red, blue), red);
  EXPECT_EQ(over(blue, red), blue);
}

// The pow-free opacity correction of the marching kernels against -expm1(e log1p(-a)) in double
// (which, unlike 1 - pow(1 - a, e), does not cancel for thin samples).
TEST(OpacityCorrection, MatchesTheClosedFormToFloatPrecision) {
  // Measured at most 4.5e-7 relative; 1e-6 is a few float roundings of the two polynomials.
  constexpr double kRelative = 1e-6;
  for (float e : {0.001f, 0.125f, 0.625f, 1.0f, 2.0f, 50.0f}) {
    for (int i = 0; i <= 20000; ++i) {
      const float a = i < 100 ? std::pow(10.0f, -8.0f + 0.08f * i) : i / 20000.0f;
      const double exact = -std::expm1(double(e) * std::log1p(-double(a)));
      ASSERT_NEAR(detail::correctedAlpha(a, e), exact, kRelative * exact)
          << "a=" << a << " e=" << e;
    }
    EXPECT_EQ(detail::correctedAlpha(1.0f, e), 1.0f);
  }
}

// Random sub-images at random rectangles of a small frame, blended by both schedules, against the
// per-pixel serial composite in the same order.
TEST(BlendSchedules, PipelineAndTreeEqualTheSerialComposite) {
  std::mt19937 rng = seededEngine("PipelineAndTreeEqualTheSerialComposite");
  constexpr int kWidth = 37, kHeight = 29;  // not multiples of the strip height
  for (int count : {1, 2, 3, 8, 17, 64}) {
    std::vector<detail::SubImage> subs(static_cast<std::size_t>(count));
    std::uniform_int_distribution<int> xDist(0, kWidth - 1), yDist(0, kHeight - 1);
    for (int i = 0; i < count; ++i) {
      detail::SubImage& s = subs[static_cast<std::size_t>(i)];
      s.brick = i;
      int xa = xDist(rng), xb = xDist(rng), ya = yDist(rng), yb = yDist(rng);
      s.rect = {std::min(xa, xb), std::min(ya, yb), std::max(xa, xb) + 1, std::max(ya, yb) + 1};
      const std::size_t n = static_cast<std::size_t>(s.rect.width()) * s.rect.height();
      s.pixels.reset(new glm::vec4[n]);
      for (std::size_t p = 0; p < n; ++p) s.pixels[p] = randomPremultiplied(rng) * 0.3f;
    }
    std::vector<const detail::SubImage*> ordered;
    for (const auto& s : subs) ordered.push_back(&s);
    Image serial(kWidth, kHeight);
    for (const auto& s : subs) {
      for (int y = s.rect.y0; y < s.rect.y1; ++y) {
        for (int x = s.rect.x0; x < s.rect.x1; ++x) {
          serial.at(x, y) = over(serial.at(x, y), s.row(y)[x - s.rect.x0]);
        }
      }
    }
    RunStats stats;
    const Image pipeline = detail::blendPipeline(ordered, kWidth, kHeight, &stats);
    const Image tree = detail::blendTree(ordered, kWidth, kHeight, &stats);
    float pipelineError = 0.0f, treeError = 0.0f;
    for (std::size_t p = 0; p < serial.pixels.size(); ++p) {
      pipelineError = std::max(pipelineError, maxAbs(pipeline.pixels[p], serial.pixels[p]));
      treeError = std::max(treeError, maxAbs(tree.pixels[p], serial.pixels[p]));
    }
    // The pipeline performs exactly the serial operations in the same order.
    EXPECT_EQ(pipelineError, 0.0f) << count << " sub-images";
    EXPECT_LE(treeError, kLongChainTolerance) << count << " sub-images";
    EXPECT_TRUE(stats.seconds.count("blending"));
  }
}

TEST(BlendSchedules, NoSubImagesGiveATransparentFrame) {
  RunStats stats;
  for (const Image& image :
       {detail::blendPipeline({}, 5, 3, &stats), detail::blendTree({}, 5, 3, &stats)}) {
    ASSERT_EQ(image.pixels.size(), 15u);
    for (const auto& p : image.pixels) EXPECT_EQ(p, glm::vec4(0.0f));
  }
}

}  // namespace
}  // namespace vf
