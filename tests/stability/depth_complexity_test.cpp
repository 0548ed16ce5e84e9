// A million tiny tets in one pixel: a column of tiny cubes, thinner than a twentieth of
// a pixel and split into 5 tets each, along the ray of one pixel. Every method must give the
// closed form there, nothing elsewhere, and ZSWEEP's pixel lists must not grow with the count.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "datasets/generators.h"
#include "tests/stability/stability_support.h"

namespace vf::stability {
namespace {

const glm::dvec3 kColor(0.8, 0.6, 0.3);
// Optical depth 2 over the column's chord of 1.
constexpr double kTau = 2.0;
constexpr double kChord = 1.0;
constexpr int kImagePx = 4;
constexpr int kPixelX = 1, kPixelY = 2;
// The column's side, against a pixel of 0.25.
constexpr double kSide = 0.01;
// The layer planes are floats (rounded to 3e-8 at |z| <= 0.5) but neighbouring segments share
// them, so the chord telescopes; what is left is compositing ~2.5 segments per layer. In float
// (ZSWEEP keeps depths and the running pixel in float) 5e5 roundings of 6e-8 are at most 3e-2
// and 4e-5 as a random walk; measured at 1M tets: ZSWEEP 5.1e-5 off in alpha and 2.2e-4 in
// color, raycast and the reference 2e-8. 1e-3 passes that and still fails a lost or doubled band
// of 0.2% of the chord.
constexpr double kPixelTolerance = 1e-3;

struct Column {
  SceneData data;
  Camera camera;
};

// `cubes` cubes of side kSide x kSide x (kChord / cubes) stacked along z in [-0.5, 0.5], around
// the ray of pixel (kPixelX, kPixelY) but off the cubes' diagonals (the ray is at (0.3, 0.6) of
// the square), so no ray runs along an edge.
Column makeColumn(int cubes) {
  Column c;
  c.camera = parallelAt({0, 0, 3}, {0, 0, 0}, 0.5);
  const Ray ray = View(c.camera, kImagePx, kImagePx).pixelRay(kPixelX, kPixelY);
  const glm::dvec3 lo(ray.origin.x - 0.3 * kSide, ray.origin.y - 0.6 * kSide, -0.5 * kChord);
  const glm::dvec3 hi(lo.x + kSide, lo.y + kSide, 0.5 * kChord);
  c.data = meshScene(makeBoxMesh(lo, hi, {1, 1, cubes}, 5, 0.5, glm::dvec3(0.0)),
                     TransferFunction({{0.0, kColor}}, {{0.0, kTau}}, 1.0, "constant"));
  return c;
}

// Renders with every listed method; checks the pixel, the empty rest and finiteness; returns the
// peak pixel-list entries per method (0 where the method does not report them).
std::vector<int64_t> renderColumn(const Column& column, const std::vector<MeshMethod>& methods) {
  const glm::dvec4 want = constantSegment(kColor, kTau, kChord);
  std::vector<int64_t> peaks;
  for (const MeshMethod& method : methods) {
    SCOPED_TRACE(method.name + ", " + std::to_string(column.data.mesh->tetCount()) + " tets");
    const auto r = tryRender(column.data, method.options, column.camera, kImagePx, kImagePx);
    peaks.push_back(0);
    if (!r) continue;  // method not built
    EXPECT_EQ(nonFiniteCount(r->image), 0);
    for (int y = 0; y < kImagePx; ++y) {
      for (int x = 0; x < kImagePx; ++x) {
        const glm::vec4 got = r->image.at(x, y);
        const bool hit = x == kPixelX && y == kPixelY;
        for (int ch = 0; ch < 4; ++ch) {
          EXPECT_NEAR(got[ch], hit ? want[ch] : 0.0, hit ? kPixelTolerance : 0.0)
              << "pixel (" << x << ", " << y << ") channel " << ch;
        }
      }
    }
    const auto it = r->stats.counts.find("peak_pixel_entries");
    if (it != r->stats.counts.end()) peaks.back() = it->second;
  }
  return peaks;
}

std::vector<MeshMethod> methodsExcept(const std::string& name) {
  std::vector<MeshMethod> out;
  for (const MeshMethod& m : meshMethods()) {
    if (m.name != name) out.push_back(m);
  }
  return out;
}

// ZSWEEP flushes each layer once the sweep has passed it, so the live entries of the one pixel
// stay those of a few layers whatever the count.
void expectBoundedPeaks(const std::vector<MeshMethod>& methods, const std::vector<int64_t>& small,
                        const std::vector<int64_t>& large, const std::string& what) {
  for (std::size_t i = 0; i < methods.size(); ++i) {
    if (methods[i].options.method != MethodKind::ZSweep || small[i] == 0) continue;
    EXPECT_LE(large[i], 2 * small[i]) << methods[i].name << ": pixel lists grow with " << what;
    ::testing::Test::RecordProperty(methods[i].name + "_peak_pixel_entries_" + what,
                                    std::to_string(large[i]));
  }
}

TEST(DepthComplexity, HundredThousandTinyTetsInOnePixel) {
  const std::vector<MeshMethod> methods = meshMethods();
  const auto small = renderColumn(makeColumn(200), methods);  // 1000 tets
  const auto large = renderColumn(makeColumn(20000), methods);
  expectBoundedPeaks(methods, small, large, "100K tets");
}

TEST(DepthComplexity, MillionTinyTetsInOnePixelSlow) {
  // zsweep with no index tests every face's screen box against each of the 4 tiles: the same
  // answer as the others, only slower; left out to keep this under a few seconds.
  const std::vector<MeshMethod> methods = methodsExcept("zsweep_none");
  const auto small = renderColumn(makeColumn(200), methods);
  const auto large = renderColumn(makeColumn(200000), methods);
  expectBoundedPeaks(methods, small, large, "1M tets");
}

}  // namespace
}  // namespace vf::stability
