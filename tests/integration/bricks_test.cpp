// The bricks method (passes/bricks) and the volume reference (passes/reference/volume_reference):
// bricking changes no sample, the visibility order is what makes blending right, halos remove the
// seams, closed forms on analytic volumes, convergence to the reference, real volumes, bad input.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "datasets/volume_io.h"
#include "engine/error.h"
#include "engine/render_options.h"
#include "engine/threads.h"
#include "passes/bricks/bricks_types.h"
#include "passes/methods.h"
#include "tests/support/geometry.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

// Bricking only regroups the over operations of each ray (the samples are bit-identical, the
// kernels accumulate in double), so the images differ by the float rounding of each sub-image and
// of the blends (measured at most 2.4e-7 here, 2.4e-7 on 256^3 too); 1e-6 is the bound.
constexpr double kRegroupTolerance = 1e-6;
// Vector vs portable kernel: ~50 samples per ray, each differing by a few float roundings (fused
// multiply-adds); the measured maximum is 4.2e-7, and 2e-6 keeps a factor 4 of margin.
constexpr double kKernelTolerance = 2e-6;
// A wrong blending order composites opaque-ish layers in the wrong order; anything above 1e-2 is
// far outside rounding and shows the order is what makes the result right.
constexpr double kWrongOrderMinError = 1e-2;
// Closed-form pixels: a product of N <= 64 float factors and a few float operations on top;
// 64 ulps of 1 is 7.6e-6.
constexpr double kClosedFormTolerance = 8e-6;

Bounds3 boundsOf(const Volume& v) {
  return {v.origin, v.origin + glm::dvec3(v.dims - 1) * v.spacing};
}

SceneData sceneOf(Volume volume, TransferFunction tf) {
  SceneData data;
  data.bounds = boundsOf(volume);
  data.volume = std::make_shared<const Volume>(std::move(volume));
  data.transferFunction = std::move(tf);
  return data;
}

RenderOptions bricksOptions(int bx, int by, int bz, double step = 1.0) {
  RenderOptions o;
  o.method = MethodKind::Bricks;
  o.bricks.bricksX = bx;
  o.bricks.bricksY = by;
  o.bricks.bricksZ = bz;
  o.bricks.stepVoxels = step;
  return o;
}

// The bricks method through its renderer (vector: the default kernel choice), or through its
// passes with the portable kernel forced; and the volume reference.
Image renderWith(const SceneData& data, const RenderOptions& options, const Camera& camera, int w,
                 int h, RunStats* frameStats = nullptr, bool vector = true) {
  RunStats stats;
  const View view(camera, w, h);
  Image image;
  if (options.method == MethodKind::Bricks && !vector) {
    detail::BricksSetup setup =
        detail::makeBricksSetup(*data.volume, data.transferFunction, options.bricks);
    setup.vectorKernel = false;
    const auto subs =
        detail::castBricks(setup, view, detail::visibilityOrder(setup.grid, view), true, stats);
    std::vector<const detail::SubImage*> ordered;
    for (const auto& sub : subs) ordered.push_back(&sub);
    image = options.bricks.blend == BlendSchedule::Tree
                ? detail::blendTree(ordered, w, h, &stats)
                : detail::blendPipeline(ordered, w, h, &stats);
  } else {
    RunStats setup;
    auto renderer = options.method == MethodKind::Reference
                        ? makeVolumeReferenceRenderer(data, options, setup)
                        : makeBricksRenderer(data, options, setup);
    image = renderer->renderFrame(view, stats);
  }
  if (frameStats) *frameStats = stats;
  return image;
}

// Tests run on both marching kernels: the AVX2 one (where the CPU has it) and the portable one.
class BricksKernels : public ::testing::TestWithParam<bool> {
 protected:
  bool vector() const { return GetParam(); }
  Image render(const SceneData& data, const RenderOptions& options, const Camera& camera, int w,
               int h, RunStats* stats = nullptr) const {
    return renderWith(data, options, camera, w, h, stats, vector());
  }
};

INSTANTIATE_TEST_SUITE_P(Kernels, BricksKernels, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& kernel) {
                           return std::string(kernel.param ? "Vector" : "Portable");
                         });

Image renderReference(const SceneData& data, double step, const Camera& camera, int w, int h) {
  RenderOptions o;
  o.method = MethodKind::Reference;
  o.bricks.stepVoxels = step;
  return renderWith(data, o, camera, w, h);
}

double maxAbsDiff(const Image& a, const Image& b) {
  EXPECT_EQ(a.pixels.size(), b.pixels.size());
  double m = 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    for (int c = 0; c < 4; ++c) m = std::max(m, double(std::fabs(a.pixels[i][c] - b.pixels[i][c])));
  }
  return m;
}

double rmse(const Image& a, const Image& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    for (int c = 0; c < 4; ++c) {
      const double d = a.pixels[i][c] - b.pixels[i][c];
      sum += d * d;
    }
  }
  return std::sqrt(sum / (4.0 * double(a.pixels.size())));
}

bool allFinite(const Image& image) {
  for (const auto& p : image.pixels) {
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(p[c])) return false;
    }
  }
  return true;
}

double maxAlpha(const Image& image) {
  double m = 0.0;
  for (const auto& p : image.pixels) m = std::max(m, double(p.a));
  return m;
}

Camera lookAt(glm::dvec3 position, glm::dvec3 focal, double angleDeg = 40.0,
              glm::dvec3 up = {0.0, 1.0, 0.0}) {
  Camera c;
  c.position = position;
  c.focalPoint = focal;
  c.viewUp = up;
  c.viewAngleDeg = angleDeg;
  return c;
}

// A translucent blue-white-red map with an invisible low range (so that some bricks are empty).
TransferFunction testTransfer(double lo, double hi, double unitDistance) {
  auto at = [&](double f) { return lo + f * (hi - lo); };
  return TransferFunction(
      {{at(0.0), {0.2, 0.3, 0.9}}, {at(0.5), {0.9, 0.9, 0.9}}, {at(1.0), {0.9, 0.1, 0.1}}},
      {{at(0.0), 0.0}, {at(0.35), 0.0}, {at(0.6), 0.3}, {at(1.0), 0.6}}, unitDistance, "test");
}

SceneData marschnerLobb(int n) {
  Volume v = makeMarschnerLobbVolume(n);
  // Unit distance 1.6 voxels: the exponent dt / d is not 1, so the pow path is exercised.
  const double d = 1.6 * v.spacing.x;
  return sceneOf(std::move(v), testTransfer(0.0, 1.0, d));
}

// Views around and inside the volume: the 8 octants (perspective), axis-aligned and oblique
// parallel views, an eye inside the box, and a near plane that cuts the box.
std::vector<std::pair<std::string, Camera>> testViews(const Bounds3& b) {
  const glm::dvec3 c = 0.5 * (b.lo + b.hi);
  const double r = glm::length(b.hi - b.lo);
  std::vector<std::pair<std::string, Camera>> views;
  for (int o = 0; o < 8; ++o) {
    const glm::dvec3 dir((o & 1) ? 1.0 : -1.0, (o & 2) ? 1.0 : -0.7, (o & 4) ? 1.0 : -1.3);
    views.push_back({"octant " + std::to_string(o), lookAt(c + r * glm::normalize(dir), c)});
  }
  Camera para = lookAt(c + glm::dvec3(0, 0, r), c);
  para.parallelProjection = true;
  para.parallelScale = 0.6 * r;
  views.push_back({"parallel -z", para});
  Camera paraOblique = lookAt(c + r * glm::normalize(glm::dvec3(-0.3, 0.5, -1.0)), c);
  paraOblique.parallelProjection = true;
  paraOblique.parallelScale = 0.6 * r;
  views.push_back({"parallel oblique", paraOblique});
  views.push_back({"inside", lookAt(b.lo + 0.37 * (b.hi - b.lo),
                                    b.lo + glm::dvec3(0.9, 0.8, 0.6) * (b.hi - b.lo), 100.0)});
  Camera nearCut = lookAt(c + glm::dvec3(0.1, 0.2, 0.9) * r, c);
  nearCut.nearDepth = 0.9 * r;
  views.push_back({"near plane cuts", nearCut});
  return views;
}

TEST_P(BricksKernels, BrickedEqualsOneBrickForEveryGridAndView) {
  const SceneData data = marschnerLobb(33);
  for (const auto& [name, camera] : testViews(data.bounds)) {
    const Image one = render(data, bricksOptions(1, 1, 1), camera, 40, 32);
    ASSERT_GT(maxAlpha(one), 0.05) << name << ": the view must see something";
    for (const glm::ivec3 g : {glm::ivec3(2, 2, 2), glm::ivec3(3, 2, 5), glm::ivec3(8, 8, 8)}) {
      const Image bricked = render(data, bricksOptions(g.x, g.y, g.z), camera, 40, 32);
      EXPECT_LE(maxAbsDiff(one, bricked), kRegroupTolerance)
          << name << ", bricks " << g.x << "x" << g.y << "x" << g.z;
    }
  }
}

// The kernels evaluate the same formulas; the vector one fuses multiply-adds, so samples differ
// by float rounding (~1e-7 relative) and composites by the sum of such differences along a ray.
TEST(Bricks, VectorAndPortableKernelsAgree) {
  if (!detail::cpuHasAvx2Fma()) GTEST_SKIP() << "this CPU has no AVX2 + FMA";
  const SceneData data = marschnerLobb(33);
  for (const auto& [name, camera] : testViews(data.bounds)) {
    const RenderOptions options = bricksOptions(3, 2, 5, 0.6);
    const double d = maxAbsDiff(renderWith(data, options, camera, 40, 32, nullptr, true),
                                renderWith(data, options, camera, 40, 32, nullptr, false));
    EXPECT_LE(d, kKernelTolerance) << name;
  }
}

TEST_P(BricksKernels, EverySampleIsTakenExactlyOnce) {
  // A transfer function visible everywhere and too faint to reach alpha 1, so no brick is skipped
  // and no ray terminates early: the sample counts must be identical.
  Volume v = makeMarschnerLobbVolume(25);
  const double d = 50.0 * v.spacing.x;
  SceneData data = sceneOf(std::move(v), TransferFunction({{0.0, {1, 1, 1}}}, {{0.0, 0.01}}, d));
  for (const auto& [name, camera] : testViews(data.bounds)) {
    RunStats oneStats, brickedStats;
    render(data, bricksOptions(1, 1, 1, 0.7), camera, 24, 20, &oneStats);
    render(data, bricksOptions(3, 2, 5, 0.7), camera, 24, 20, &brickedStats);
    // Every pixel's whole lattice, counted from its definition (docs/design.md "Volume frame"): the
    // samples t0 + k dt < t1 over the ray's interval [t0, t1) in the volume's box (from the first
    // to the last voxel centre) clipped to the near depth, dt the step over the ray's length per
    // unit of depth; that is ceil((t1 - t0) / dt) samples.
    const View view(camera, 24, 20);
    const Volume& vol = *data.volume;
    const glm::dvec3 boxHi = vol.origin + glm::dvec3(vol.dims - 1) * vol.spacing;
    std::int64_t lattice = 0;
    for (int y = 0; y < 20; ++y) {
      for (int x = 0; x < 24; ++x) {
        const Ray ray = view.pixelRay(x, y);
        const auto [t0, t1] = test::boxInterval(ray, vol.origin, boxHi, view.nearDepth());
        if (!(t1 > t0)) continue;
        const double dt = 0.7 * vol.spacing.x / glm::length(ray.direction);
        lattice += static_cast<std::int64_t>(std::ceil((t1 - t0) / dt));
      }
    }
    EXPECT_GT(lattice, 0) << name;
    EXPECT_EQ(oneStats.counts["samples"], lattice) << name;
    EXPECT_EQ(brickedStats.counts["samples"], lattice) << name;
    EXPECT_EQ(brickedStats.counts["bricks_skipped"], 0) << name;
  }
}

TEST_P(BricksKernels, PipelineAndTreeBlendingAgree) {
  const SceneData data = marschnerLobb(33);
  for (const auto& [name, camera] : testViews(data.bounds)) {
    RenderOptions pipeline = bricksOptions(3, 2, 5);
    RenderOptions tree = pipeline;
    tree.bricks.blend = BlendSchedule::Tree;
    EXPECT_LE(
        maxAbsDiff(render(data, pipeline, camera, 40, 32), render(data, tree, camera, 40, 32)),
        kRegroupTolerance)
        << name;
  }
}

// The frame graph blends a strip's pieces as they are cast; the arithmetic per pixel is the same
// sequence of overs as casting every brick first and blending afterwards.
TEST_P(BricksKernels, FrameGraphEqualsCastingThenBlendingBitForBit) {
  const SceneData data = marschnerLobb(33);
  for (const int threads : {1, 2}) {
    const ThreadLimit limit(threads);
    for (const auto& [name, camera] : testViews(data.bounds)) {
      for (const glm::ivec3 g : {glm::ivec3(1, 1, 1), glm::ivec3(3, 2, 5), glm::ivec3(8, 8, 8)}) {
        for (const BlendSchedule schedule : {BlendSchedule::Pipeline, BlendSchedule::Tree}) {
          detail::BricksSetup setup = detail::makeBricksSetup(*data.volume, data.transferFunction,
                                                              bricksOptions(g.x, g.y, g.z).bricks);
          setup.vectorKernel = vector();
          const View view(camera, 40, 32);
          RunStats graphStats, passStats;
          const Image overlapped = detail::renderBricksFrame(setup, view, schedule, graphStats);
          const auto subs = detail::castBricks(
              setup, view, detail::visibilityOrder(setup.grid, view), true, passStats);
          std::vector<const detail::SubImage*> ordered;
          for (const auto& sub : subs) ordered.push_back(&sub);
          const Image barrier = schedule == BlendSchedule::Tree
                                    ? detail::blendTree(ordered, 40, 32, nullptr)
                                    : detail::blendPipeline(ordered, 40, 32, nullptr);
          const std::string where = name + ", bricks " + std::to_string(g.x) + "x" +
                                    std::to_string(g.y) + "x" + std::to_string(g.z) + ", " +
                                    toString(schedule) + ", threads " + std::to_string(threads);
          EXPECT_EQ(maxAbsDiff(overlapped, barrier), 0.0) << where;
          EXPECT_EQ(graphStats.counts["samples"], passStats.counts["samples"]) << where;
          EXPECT_EQ(graphStats.counts["bricks_cast"], passStats.counts["bricks_cast"]) << where;
        }
      }
    }
  }
}

TEST_P(BricksKernels, EmptyBricksAreSkippedWithoutChangingTheImage) {
  const SceneData data = marschnerLobb(33);
  const Camera camera = testViews(data.bounds).front().second;
  RunStats stats;
  const Image bricked = render(data, bricksOptions(8, 8, 8), camera, 40, 32, &stats);
  EXPECT_GT(stats.counts["bricks_skipped"], 0);
  EXPECT_GT(stats.counts["bricks_cast"], 0);

  detail::BricksSetup setup =
      detail::makeBricksSetup(*data.volume, data.transferFunction, bricksOptions(8, 8, 8).bricks);
  setup.vectorKernel = vector();
  const View view(camera, 40, 32);
  const auto order = detail::visibilityOrder(setup.grid, view);
  RunStats noSkipStats;
  const auto all = detail::castBricks(setup, view, order, false, noSkipStats);
  std::vector<const detail::SubImage*> ordered;
  for (const auto& s : all) ordered.push_back(&s);
  EXPECT_EQ(noSkipStats.counts["bricks_skipped"], 0);
  EXPECT_EQ(maxAbsDiff(bricked, detail::blendPipeline(ordered, 40, 32, nullptr)), 0.0);
}

// For random rays, the bricks that take samples, in the order of their samples along the ray,
// must appear in the same order in the visibility order.
TEST(Bricks, VisibilityOrderIsFrontToBackAlongEveryRay) {
  const SceneData data = marschnerLobb(33);
  for (const glm::ivec3 g : {glm::ivec3(3, 2, 5), glm::ivec3(8, 8, 8)}) {
    const detail::BrickGrid grid = detail::buildBricks(*data.volume, g, true);
    for (const auto& [name, camera] : testViews(data.bounds)) {
      const View view(camera, 64, 48);
      const std::vector<int> order = detail::visibilityOrder(grid, view);
      ASSERT_EQ(order.size(), grid.bricks.size());
      std::vector<int> position(order.size());
      for (std::size_t i = 0; i < order.size(); ++i)
        position[static_cast<std::size_t>(order[i])] = int(i);
      int raysChecked = 0;
      for (int y = 0; y < 48; y += 3) {
        for (int x = 0; x < 64; x += 3) {
          detail::RayLattice lattice;
          if (!detail::rayLattice(grid, view, 0.25 * data.volume->spacing.x, x, y, lattice)) {
            continue;
          }
          std::vector<std::pair<std::int64_t, int>> met;  // (first sample, brick)
          for (std::size_t b = 0; b < grid.bricks.size(); ++b) {
            std::int64_t k0 = 0, k1 = 0;
            detail::brickSampleRange(grid, grid.bricks[b], view, lattice, k0, k1);
            if (k0 < k1) met.push_back({k0, int(b)});
          }
          std::sort(met.begin(), met.end());
          for (std::size_t i = 1; i < met.size(); ++i) {
            ASSERT_LT(position[static_cast<std::size_t>(met[i - 1].second)],
                      position[static_cast<std::size_t>(met[i].second)])
                << name << ", pixel " << x << "," << y;
          }
          ++raysChecked;
        }
      }
      EXPECT_GT(raysChecked, 10) << name;
    }
  }
}

// Footprints bound the work only, so they must hold every pixel whose ray takes a sample in the
// brick; near-plane clipping must keep them tight for an eye inside the grid.
TEST(Bricks, FootprintsHoldEveryPixelThatSamplesTheBrick) {
  const SceneData data = marschnerLobb(33);
  const detail::BrickGrid grid = detail::buildBricks(*data.volume, {6, 6, 6}, true);
  constexpr int kW = 40, kH = 30;
  for (const auto& [name, camera] : testViews(data.bounds)) {
    const View view(camera, kW, kH);
    std::vector<detail::PixelRect> rects;
    double area = 0.0;
    for (const auto& brick : grid.bricks) {
      rects.push_back(detail::brickFootprint(grid, brick, view));
      area += double(rects.back().width()) * std::max(0, rects.back().height());
    }
    // Every pixel whose centre ray crosses a brick's box (its region between its lattice planes,
    // beyond the near depth) lies in the brick's footprint.
    std::int64_t crossings = 0;
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        const Ray ray = view.pixelRay(x, y);
        for (std::size_t b = 0; b < grid.bricks.size(); ++b) {
          const detail::Brick& brick = grid.bricks[b];
          const glm::dvec3 lo = data.volume->origin + glm::dvec3(brick.lo) * data.volume->spacing;
          const glm::dvec3 hi = data.volume->origin + glm::dvec3(brick.hi) * data.volume->spacing;
          const auto [t0, t1] = test::boxInterval(ray, lo, hi, view.nearDepth());
          if (!(t1 > t0)) continue;
          ++crossings;
          const detail::PixelRect& r = rects[b];
          ASSERT_TRUE(x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1)
              << name << ", brick " << b << ", pixel " << x << "," << y;
        }
      }
    }
    EXPECT_GT(crossings, kW * kH / 2) << name;
    // 216 bricks: whole-image footprints would sum to 216 images. Measured 7-19 images (the
    // bricks along each ray, plus the 3-pixel margins, large at this size), inside the grid 16.
    EXPECT_LT(area / (kW * kH), 30.0) << name;
  }
}

// Blending the same sub-images in the order computed for the opposite viewpoint gives a measurable
// error from every octant and from inside; the right order gives none.
TEST_P(BricksKernels, WrongOrderGivesAMeasurableError) {
  const SceneData data = marschnerLobb(33);
  const RenderOptions options = bricksOptions(3, 3, 3);
  detail::BricksSetup setup =
      detail::makeBricksSetup(*data.volume, data.transferFunction, options.bricks);
  setup.vectorKernel = vector();
  const glm::dvec3 centre = 0.5 * (data.bounds.lo + data.bounds.hi);
  for (const auto& [name, camera] : testViews(data.bounds)) {
    if (camera.parallelProjection || camera.nearDepth > 0.0) continue;
    const View view(camera, 40, 32);
    Camera opposite = camera;
    opposite.position = 2.0 * centre - camera.position;
    opposite.focalPoint = 2.0 * centre - camera.focalPoint;
    auto wrongOrder = detail::visibilityOrder(setup.grid, View(opposite, 40, 32));
    const auto rightOrder = detail::visibilityOrder(setup.grid, view);
    // An eye in the central brick has the same order as its mirror image: reverse it instead.
    if (wrongOrder == rightOrder) std::reverse(wrongOrder.begin(), wrongOrder.end());

    RunStats stats;
    const auto subs = detail::castBricks(setup, view, rightOrder, true, stats);
    std::vector<const detail::SubImage*> right, wrong;
    for (const auto& s : subs) right.push_back(&s);
    for (int b : wrongOrder) {
      for (const auto& s : subs) {
        if (s.brick == b) wrong.push_back(&s);
      }
    }
    const Image one = render(data, bricksOptions(1, 1, 1), camera, 40, 32);
    EXPECT_LE(maxAbsDiff(one, detail::blendPipeline(right, 40, 32, nullptr)), kRegroupTolerance)
        << name;
    EXPECT_GT(maxAbsDiff(one, detail::blendPipeline(wrong, 40, 32, nullptr)), kWrongOrderMinError)
        << name;
  }
}

// Without halos, samples in the cell between two bricks clamp to the brick's own voxels. With a
// parallel view along z and bricks split in x and y only, the error is confined to rays through
// those seam cells; every other pixel is bit-for-bit the same as with halos.
TEST_P(BricksKernels, WithoutHalosTheErrorSitsOnBrickBoundaries) {
  Volume v = makeMarschnerLobbVolume(33);
  const glm::dvec3 spacing = v.spacing, origin = v.origin;
  SceneData data = sceneOf(std::move(v), testTransfer(0.0, 1.0, 1.6 * spacing.x));
  const glm::dvec3 c = 0.5 * (data.bounds.lo + data.bounds.hi);
  Camera camera = lookAt(c + glm::dvec3(0, 0, 5), c);
  camera.parallelProjection = true;
  camera.parallelScale = 1.1;
  constexpr int kSize = 96;
  RenderOptions halo = bricksOptions(3, 3, 1);
  RenderOptions noHalo = halo;
  noHalo.bricks.halo = false;
  const Image one = render(data, bricksOptions(1, 1, 1), camera, kSize, kSize);
  const Image withHalo = render(data, halo, camera, kSize, kSize);
  const Image without = render(data, noHalo, camera, kSize, kSize);
  EXPECT_LE(maxAbsDiff(one, withHalo), kRegroupTolerance);

  const detail::BrickGrid grid = detail::buildBricks(*data.volume, {3, 3, 1}, true);
  const View view(camera, kSize, kSize);
  double seamError = 0.0, elsewhereError = 0.0;
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      const glm::dvec3 o = view.pixelRay(x, y).origin;
      bool seam = false;
      for (int a = 0; a < 2; ++a) {
        const double u = (o[a] - origin[a]) / spacing[a];
        for (std::size_t i = 1; i + 1 < grid.cuts[static_cast<std::size_t>(a)].size(); ++i) {
          const int cut = grid.cuts[static_cast<std::size_t>(a)][i];
          seam |= u > cut - 1.0 && u < cut + 1e-9;  // the cell below the plane clamps
        }
      }
      double e = 0.0;
      for (int ch = 0; ch < 4; ++ch) {
        e = std::max(e, double(std::fabs(without.at(x, y)[ch] - one.at(x, y)[ch])));
      }
      (seam ? seamError : elsewhereError) = std::max(seam ? seamError : elsewhereError, e);
    }
  }
  EXPECT_GT(seamError, 1e-3);
  EXPECT_LE(elsewhereError, kRegroupTolerance);
}

// Constant volume, parallel view along z, lattice aligned with the box: a ray through the box
// takes L / dt samples of alpha 1 - (1 - a)^(dt / d) each, whose composite is exactly
// 1 - (1 - a)^(L / d), color C * alpha (premultiplied).
TEST_P(BricksKernels, ConstantBoxMatchesTheClosedForm) {
  constexpr double kOpacity = 0.3, kUnit = 2.0;
  const glm::dvec3 color(1.0, 0.5, 0.25);
  const glm::ivec3 dims(17, 13, 17);
  SceneData data = sceneOf(makeConstantVolume(dims, 0.5f),
                           TransferFunction({{0.0, color}}, {{0.0, kOpacity}}, kUnit, "test"));
  Camera camera = lookAt({8.0, 6.0, 100.0}, {8.0, 6.0, 0.0});
  camera.parallelProjection = true;
  camera.parallelScale = 10.0;
  constexpr int kSize = 32;
  const View view(camera, kSize, kSize);
  const double length = dims.z - 1;
  const double expected = 1.0 - std::pow(1.0 - kOpacity, length / kUnit);
  for (double step : {1.0, 0.5, 0.25}) {
    for (const RenderOptions& options :
         {bricksOptions(1, 1, 1, step), bricksOptions(3, 2, 5, step)}) {
      const Image image = render(data, options, camera, kSize, kSize);
      int inside = 0;
      for (int y = 0; y < kSize; ++y) {
        for (int x = 0; x < kSize; ++x) {
          const glm::dvec3 o = view.pixelRay(x, y).origin;
          const bool through = o.x >= 0 && o.x <= dims.x - 1 && o.y >= 0 && o.y <= dims.y - 1;
          const glm::vec4 p = image.at(x, y);
          if (!through) {
            ASSERT_EQ(p, glm::vec4(0.0f)) << x << "," << y;
            continue;
          }
          ++inside;
          ASSERT_NEAR(p.a, expected, kClosedFormTolerance) << "step " << step;
          for (int ch = 0; ch < 3; ++ch) {
            ASSERT_NEAR(p[ch], expected * color[ch], kClosedFormTolerance) << "step " << step;
          }
        }
      }
      EXPECT_GT(inside, 100);
    }
    // The reference integrates the continuous field: the closed form holds for it too.
    const Image reference = renderReference(data, step, camera, kSize, kSize);
    const glm::vec4 centre = reference.at(kSize / 2, kSize / 2);
    EXPECT_NEAR(centre.a, expected, 1e-7);
    EXPECT_NEAR(centre.g, expected * color.g, 1e-7);
  }
}

// The last sample of a ray stands for the rest of its interval only, so the closed form holds
// for every ray, perspective views and partial crossings (edges, an eye inside, a near plane)
// included: alpha = 1 - (1 - a)^(L / d) with L the length of the ray inside the box.
TEST_P(BricksKernels, ConstantBoxIsExactForEveryRay) {
  constexpr double kOpacity = 0.3, kUnit = 2.0;
  const glm::ivec3 dims(17, 13, 17);
  SceneData data =
      sceneOf(makeConstantVolume(dims, 0.5f),
              TransferFunction({{0.0, {1.0, 1.0, 1.0}}}, {{0.0, kOpacity}}, kUnit, "t"));
  constexpr int kW = 32, kH = 24;
  for (const auto& [name, camera] : testViews(data.bounds)) {
    const View view(camera, kW, kH);
    const Image image = render(data, bricksOptions(3, 2, 5, 0.7), camera, kW, kH);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        const Ray ray = view.pixelRay(x, y);
        double t0 = camera.nearDepth, t1 = std::numeric_limits<double>::infinity();
        for (int a = 0; a < 3; ++a) {
          const double ta = (data.bounds.lo[a] - ray.origin[a]) / ray.direction[a];
          const double tb = (data.bounds.hi[a] - ray.origin[a]) / ray.direction[a];
          t0 = std::max(t0, std::min(ta, tb));
          t1 = std::min(t1, std::max(ta, tb));
        }
        const double length = std::max(0.0, t1 - t0) * glm::length(ray.direction);
        const double expected = 1.0 - std::pow(1.0 - kOpacity, length / kUnit);
        ASSERT_NEAR(image.at(x, y).a, expected, kClosedFormTolerance)
            << name << ", pixel " << x << "," << y << ", length " << length;
      }
    }
  }
}

// Ramp along x, viewed along z: every ray sees one scalar s = x / (nx - 1); with opacity and
// color linear in s the pixel is 1 - (1 - a(s))^(L / d) times c(s).
TEST_P(BricksKernels, RampViewedAcrossTheGradientMatchesTheClosedForm) {
  const glm::ivec3 dims(21, 9, 11);
  constexpr double kUnit = 3.0;
  TransferFunction tf({{0.0, {0.0, 0.2, 1.0}}, {1.0, {1.0, 0.6, 0.0}}}, {{0.0, 0.05}, {1.0, 0.5}},
                      kUnit, "test");
  SceneData data = sceneOf(makeRampVolume(dims), tf);
  Camera camera = lookAt({10.0, 4.0, 50.0}, {10.0, 4.0, 0.0});
  camera.parallelProjection = true;
  camera.parallelScale = 6.0;
  constexpr int kW = 40, kH = 24;
  const View view(camera, kW, kH);
  const Image image = render(data, bricksOptions(4, 2, 3, 0.5), camera, kW, kH);
  const double length = dims.z - 1;
  int checked = 0;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const glm::dvec3 o = view.pixelRay(x, y).origin;
      if (!(o.x >= 0 && o.x <= dims.x - 1 && o.y >= 0 && o.y <= dims.y - 1)) continue;
      const double s = o.x / (dims.x - 1);
      const double alpha = 1.0 - std::pow(1.0 - tf.opacity(s), length / kUnit);
      const glm::dvec3 c = tf.color(s);
      const glm::vec4 p = image.at(x, y);
      // The scalar itself is a float trilinear value (error ~1e-7 times the slope of the maps).
      ASSERT_NEAR(p.a, alpha, kClosedFormTolerance) << x << "," << y;
      for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(p[ch], alpha * c[ch], kClosedFormTolerance);
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

// The reference integrates the continuous field, so its image does not depend on the sample
// step; the method's error against it falls at first order as its step shrinks (the ratio of the
// errors at steps h and h/2 tends to 2).
TEST(VolumeReference, IsStepFreeAndTheMethodConvergesToItAtFirstOrder) {
  const SceneData data = marschnerLobb(25);
  const Camera camera = testViews(data.bounds)[3].second;
  constexpr int kW = 32, kH = 24;
  const Image reference = renderReference(data, 1.0, camera, kW, kH);
  EXPECT_EQ(renderReference(data, 0.25, camera, kW, kH).pixels, reference.pixels);
  EXPECT_GT(maxAlpha(reference), 0.05);
  std::vector<double> errors;
  for (double step : {1.0, 0.5, 0.25, 0.125}) {
    errors.push_back(
        rmse(renderWith(data, bricksOptions(2, 2, 2, step), camera, kW, kH), reference));
    std::cout << "bricks step " << step << ": rmse vs reference " << errors.back() << "\n";
  }
  for (std::size_t k = 1; k < errors.size(); ++k) {
    EXPECT_GT(errors[k - 1] / errors[k], 1.7) << "halving to step " << 1.0 / (1 << k);
    EXPECT_LT(errors[k - 1] / errors[k], 2.3) << "halving to step " << 1.0 / (1 << k);
  }
}

// Real volumes render without NaN, agree between bricked and one-brick, and stay within a stated
// distance of the reference (the continuous integral). That distance is the method's discretisation
// error at step 1 voxel, which first-order convergence ties to the change from halving the step:
// with error C h it is 1.75 times that change (measured 1.15-1.38 on these volumes, not yet
// asymptotic at a sharp transfer function); 2 is the bound. The absolute bounds are the measured
// errors (max 0.026-0.038, rmse 0.0017-0.0022; hydrogen 0.0047, 0.00025) with ~30% margin.
// The transfer function spans the data range with unit distance 4 voxels.
void checkRealVolume(const std::filesystem::path& path, double maxErrorTolerance,
                     double rmseTolerance, bool vector) {
  Volume v = readVolume(path);
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (float x : v.voxels) {
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  const double spacing = std::min({v.spacing.x, v.spacing.y, v.spacing.z});
  SceneData data = sceneOf(std::move(v), testTransfer(lo, hi, 4.0 * spacing));
  const Camera camera = frameBounds(data.bounds);
  constexpr int kSize = 48;
  const Image one = renderWith(data, bricksOptions(1, 1, 1), camera, kSize, kSize, nullptr, vector);
  const Image bricked =
      renderWith(data, bricksOptions(3, 2, 5), camera, kSize, kSize, nullptr, vector);
  const Image reference = renderReference(data, 1.0, camera, kSize, kSize);
  EXPECT_TRUE(allFinite(bricked));
  EXPECT_TRUE(allFinite(reference));
  EXPECT_GT(maxAlpha(bricked), 0.05);
  EXPECT_LE(maxAbsDiff(one, bricked), kRegroupTolerance);
  const double maxError = maxAbsDiff(bricked, reference), rms = rmse(bricked, reference);
  const Image half =
      renderWith(data, bricksOptions(3, 2, 5, 0.5), camera, kSize, kSize, nullptr, vector);
  const double halvingChange = rmse(bricked, half);
  std::cout << path.filename().string() << ": vs reference max abs " << maxError << ", rmse " << rms
            << "; change from halving the step (rmse) " << halvingChange << "\n";
  EXPECT_LE(maxError, maxErrorTolerance);
  EXPECT_LE(rms, rmseTolerance);
  EXPECT_LE(rms, 2.0 * halvingChange);
}

TEST_P(BricksKernels, RealVolumeIronProt) {
  VF_REAL_DATA_OR_SKIP(path, "ironprot/ironProt.vtk");
  checkRealVolume(path, 0.05, 0.003, vector());
}

TEST_P(BricksKernels, RealVolumeNeghip) {
  VF_REAL_DATA_OR_SKIP(path, "neghip_slc/neghip.slc");
  checkRealVolume(path, 0.05, 0.003, vector());
}

TEST_P(BricksKernels, RealVolumeHeadSq) {
  VF_REAL_DATA_OR_SKIP(path, "headsq/quarter.nhdr");
  checkRealVolume(path, 0.05, 0.003, vector());
}

TEST_P(BricksKernels, RealVolumeHydrogen) {
  VF_REAL_DATA_OR_SKIP(path, "hydrogen_vti/hydrogen.vti");
  checkRealVolume(path, 0.007, 0.0004, vector());
}

TEST_P(BricksKernels, RealVolumeCarotid) {
  VF_REAL_DATA_OR_SKIP(path, "carotid/carotid.vtk");
  checkRealVolume(path, 0.05, 0.003, vector());
}

TEST(BricksBadInput, BrickCountsAboveTheCellCountAreClamped) {
  SceneData data = sceneOf(makeRampVolume({5, 4, 3}), testTransfer(0.0, 1.0, 2.0));
  const detail::BrickGrid grid = detail::buildBricks(*data.volume, {100, 3, 7}, true);
  EXPECT_EQ(grid.counts, glm::ivec3(4, 3, 2));  // cells: dims - 1
  const Camera camera = lookAt({9.0, 7.0, 8.0}, {2.0, 1.5, 1.0});
  EXPECT_LE(maxAbsDiff(renderWith(data, bricksOptions(100, 3, 7), camera, 24, 24),
                       renderWith(data, bricksOptions(1, 1, 1), camera, 24, 24)),
            kRegroupTolerance);
}

TEST(BricksBadInput, ZeroBricksAreRefused) {
  RenderOptions o;
  EXPECT_THROW(setRenderOption(o, "bricks", "0x2x2", "test"), DataError);
  SceneData data = sceneOf(makeRampVolume({5, 4, 3}), testTransfer(0.0, 1.0, 2.0));
  EXPECT_THROW(detail::buildBricks(*data.volume, {0, 1, 1}, true), UsageError);
}

TEST(BricksBadInput, OneVoxelAndOneSliceVolumesHaveZeroThicknessAndRenderTransparent) {
  for (const glm::ivec3 dims : {glm::ivec3(1, 1, 1), glm::ivec3(8, 8, 1), glm::ivec3(1, 6, 6)}) {
    SceneData data = sceneOf(makeConstantVolume(dims, 1.0f), testTransfer(0.0, 1.0, 1.0));
    // Looking straight along the slice's plane and across it: nothing is seen either way.
    for (const Camera& camera :
         {lookAt({3.5, 3.5, 20.0}, {3.5, 3.5, 0.0}), lookAt({20.0, 3.5, 0.0}, {0.0, 3.5, 0.0})}) {
      const Image image = renderWith(data, bricksOptions(2, 2, 2), camera, 16, 16);
      EXPECT_EQ(maxAlpha(image), 0.0);
      EXPECT_EQ(maxAlpha(renderReference(data, 1.0, camera, 16, 16)), 0.0);
    }
  }
}

// Non-finite voxels: a sample whose trilinear stencil touches one is transparent. The image stays
// finite, pixels whose rays pass far from the bad voxel are unchanged, and bricking still
// changes nothing.
TEST_P(BricksKernels, NaNVoxelsAreTransparent) {
  const glm::ivec3 dims(9, 9, 9);
  Volume clean = makeConstantVolume(dims, 0.8f);
  Volume bad = clean;
  const std::size_t centre = 4 + 9 * (4 + 9 * 4);
  bad.voxels[centre] = std::numeric_limits<float>::quiet_NaN();
  bad.voxels[centre + 1] = std::numeric_limits<float>::infinity();
  const TransferFunction tf = testTransfer(0.0, 1.0, 2.0);
  SceneData cleanData = sceneOf(std::move(clean), tf);
  SceneData badData = sceneOf(std::move(bad), tf);
  Camera camera = lookAt({4.0, 4.0, 30.0}, {4.0, 4.0, 0.0});
  camera.parallelProjection = true;
  camera.parallelScale = 5.0;
  constexpr int kSize = 40;
  const Image reference = render(cleanData, bricksOptions(1, 1, 1), camera, kSize, kSize);
  const Image one = render(badData, bricksOptions(1, 1, 1), camera, kSize, kSize);
  const Image bricked = render(badData, bricksOptions(2, 3, 2), camera, kSize, kSize);
  const Image exact = renderReference(badData, 1.0, camera, kSize, kSize);
  EXPECT_TRUE(allFinite(one));
  EXPECT_TRUE(allFinite(bricked));
  EXPECT_TRUE(allFinite(exact));
  EXPECT_LE(maxAbsDiff(one, bricked), kRegroupTolerance);
  const View view(camera, kSize, kSize);
  int changed = 0;
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      const glm::dvec3 o = view.pixelRay(x, y).origin;
      const bool nearBad = std::fabs(o.x - 4.5) < 2.0 && std::fabs(o.y - 4.0) < 1.0 + 1e-9;
      if (nearBad) {
        changed += one.at(x, y).a < reference.at(x, y).a ? 1 : 0;
      } else {
        ASSERT_EQ(one.at(x, y), reference.at(x, y)) << x << "," << y;
      }
    }
  }
  EXPECT_GT(changed, 0);
}

TEST(BricksBadInput, InconsistentVolumesAreDataErrors) {
  Volume v = makeConstantVolume({4, 4, 4}, 1.0f);
  v.voxels.pop_back();
  SceneData data = sceneOf(v, testTransfer(0.0, 1.0, 1.0));
  RunStats setup;
  EXPECT_THROW(makeBricksRenderer(data, bricksOptions(2, 2, 2), setup), DataError);
  EXPECT_THROW(makeVolumeReferenceRenderer(data, bricksOptions(2, 2, 2), setup), DataError);
  Volume flat = makeConstantVolume({4, 4, 4}, 1.0f);
  flat.spacing.y = 0.0;
  SceneData flatData = sceneOf(flat, testTransfer(0.0, 1.0, 1.0));
  EXPECT_THROW(makeBricksRenderer(flatData, bricksOptions(2, 2, 2), setup), DataError);
  SceneData none;
  EXPECT_THROW(makeBricksRenderer(none, bricksOptions(2, 2, 2), setup), UsageError);
}

}  // namespace
}  // namespace vf
