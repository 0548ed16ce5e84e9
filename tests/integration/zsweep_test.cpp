// ZSWEEP with the exact integrator against closed forms (constant boxes: alpha = 1 - exp(-a L / d))
// and against the reference renderer (max abs error per channel <= 1e-4; the only allowed
// exceptions are pixels whose centre lies within float rounding of a silhouette edge).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "datasets/scene_loader.h"
#include "engine/error.h"
#include "engine/image_io.h"
#include "engine/renderer.h"
#include "passes/render_methods.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

// The accuracy target against the reference.
constexpr float kReferenceTolerance = 1e-4f;
// At most one pixel in 10^4 may miss it, and only next to a silhouette edge.
constexpr double kAllowedExceptionFraction = 1e-4;
// A pixel centre this close (in pixels) to a projected boundary edge is "on" the silhouette for
// float-stored vertices: float positions carry ~1e-7 relative error, a few 1e-5 px here.
constexpr double kSilhouetteDistancePx = 1e-3;
// Closed forms: a few float composites and float depths per ray (ulp 6e-8) stay far below this.
constexpr float kClosedFormTolerance = 2e-5f;

SceneData sceneOf(TetMesh mesh, TransferFunction tf) {
  SceneData data;
  auto shared = std::make_shared<const TetMesh>(std::move(mesh));
  data.topology = std::make_shared<const MeshTopology>(buildTopology(*shared));
  data.scalars = &shared->fields.at(0);
  data.bounds = meshBounds(*shared);
  data.mesh = std::move(shared);
  data.transferFunction = std::move(tf);
  return data;
}

Image render(const SceneData& data, const View& view, RenderOptions options = {},
             RunStats* statsOut = nullptr) {
  RunStats stats;
  const auto renderer = makeRenderer(data, options, stats);
  Image image = renderer->renderFrame(view, stats);
  if (statsOut != nullptr) *statsOut = stats;
  return image;
}

// A transfer function with interior breakpoints in both colour and opacity over [0.2, 1].
TransferFunction varyingTf(double unitDistance) {
  return TransferFunction({{0.2, {0.1, 0.2, 0.9}}, {0.55, {0.9, 0.8, 0.1}}, {1.0, {0.9, 0.1, 0.1}}},
                          {{0.2, 0.05}, {0.45, 0.9}, {0.7, 0.2}, {1.0, 0.6}}, unitDistance);
}

constexpr double kBoxOpacity = 0.8;
constexpr double kBoxUnitDistance = 1.5;
const glm::dvec3 kBoxColor{0.9, 0.5, 0.2};

TransferFunction constantTf() {
  return TransferFunction({{0.0, kBoxColor}, {1.0, kBoxColor}},
                          {{0.0, kBoxOpacity}, {1.0, kBoxOpacity}}, kBoxUnitDistance);
}

// Length of the ray inside the box [lo, hi] beyond depth tMin (slab method), or -1 on a miss.
double slabLength(const Ray& ray, glm::dvec3 lo, glm::dvec3 hi, double tMin) {
  double t0 = tMin, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (ray.direction[a] == 0.0) {
      if (ray.origin[a] < lo[a] || ray.origin[a] > hi[a]) return -1;
      continue;
    }
    double ta = (lo[a] - ray.origin[a]) / ray.direction[a];
    double tb = (hi[a] - ray.origin[a]) / ray.direction[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t1 > t0 ? (t1 - t0) * glm::length(ray.direction) : -1;
}

struct BoxCheck {
  int compared = 0;
  int skipped = 0;
  int failed = 0;
};

// Every pixel whose ray (and four rays 1e-3 px around it) hit or miss the box alike gets the
// closed form of a homogeneous slab: alpha = 1 - exp(-a L / d), rgb = colour * alpha.
BoxCheck expectConstantBox(const Image& image, const View& view, glm::dvec3 lo, glm::dvec3 hi) {
  BoxCheck check;
  const double tMin = view.nearDepth();
  for (int j = 0; j < image.height; ++j) {
    for (int i = 0; i < image.width; ++i) {
      const double L = slabLength(view.pixelRay(i, j), lo, hi, tMin);
      bool ambiguous = false;
      for (const auto& [dx, dy] : {std::pair{1e-3, 0.0}, {-1e-3, 0.0}, {0.0, 1e-3}, {0.0, -1e-3}}) {
        const double l = slabLength(view.rayAt(i + 0.5 + dx, j + 0.5 + dy), lo, hi, tMin);
        ambiguous = ambiguous || ((l > 0) != (L > 0));
      }
      if (ambiguous) {
        ++check.skipped;
        continue;
      }
      const double alpha = L > 0 ? 1.0 - std::exp(-kBoxOpacity * L / kBoxUnitDistance) : 0.0;
      const glm::vec4 expected(glm::dvec3(kBoxColor * alpha), alpha);
      const glm::vec4 got = image.at(i, j);
      bool ok = true;
      for (int c = 0; c < 4; ++c)
        ok = ok && std::fabs(got[c] - expected[c]) <= kClosedFormTolerance;
      EXPECT_TRUE(ok) << "pixel (" << i << ", " << j << "): got (" << got.r << ", " << got.g << ", "
                      << got.b << ", " << got.a << "), expected alpha " << alpha << ", L = " << L;
      if (!ok && ++check.failed > 10) return check;
      ++check.compared;
    }
  }
  return check;
}

TEST(ZSweepClosedForm, AxisAlignedBoxWithRaysThroughEdgesVerticesAndEdgeOnFaces) {
  // 65 px wide, parallel scale 65/64: pixel column and row 32 pass exactly through the grid
  // planes x = 0 and y = 0, whose faces are edge-on, and through grid edges and vertices.
  const glm::dvec3 lo(-1, -1, -1), hi(1, 1, 1);
  for (const int tetsPerCube : {5, 6}) {
    const SceneData data =
        sceneOf(makeBoxMesh(lo, hi, {4, 4, 3}, tetsPerCube, 0.5, {0, 0, 0}), constantTf());
    Camera camera;
    camera.position = {0, 0, 5};
    camera.focalPoint = {0, 0, 0};
    camera.parallelProjection = true;
    camera.parallelScale = 65.0 / 64.0 * 1.25;
    const View parallel(camera, 65, 65);
    const BoxCheck p = expectConstantBox(render(data, parallel), parallel, lo, hi);
    EXPECT_GT(p.compared, 2000);
    camera.parallelProjection = false;
    camera.viewAngleDeg = 40;
    const View perspective(camera, 65, 65);
    const BoxCheck q = expectConstantBox(render(data, perspective), perspective, lo, hi);
    EXPECT_GT(q.compared, 1000);
  }
}

TEST(ZSweepClosedForm, TiltedBoxPerspectiveAndParallel) {
  const glm::dvec3 lo(-1, -0.5, -0.75), hi(1, 0.5, 0.75);
  const SceneData data = sceneOf(makeBoxMesh(lo, hi, {5, 3, 4}, 5, 0.5, {0, 0, 0}), constantTf());
  Camera camera;
  camera.position = {2.2, 1.7, 3.1};
  camera.focalPoint = {0.1, -0.05, 0};
  camera.viewUp = {0.1, 1, 0.2};
  camera.viewAngleDeg = 35;
  for (const bool parallel : {false, true}) {
    camera.parallelProjection = parallel;
    camera.parallelScale = 1.3;
    const View view(camera, 72, 64);
    const BoxCheck c = expectConstantBox(render(data, view), view, lo, hi);
    EXPECT_GT(c.compared, 1000);
    EXPECT_LT(c.skipped, 40);
  }
}

TEST(ZSweepClosedForm, CameraInsideAndNearPlaneCuttingTheBox) {
  const glm::dvec3 lo(-1, -1, -1), hi(1, 1, 1);
  const SceneData data = sceneOf(makeBoxMesh(lo, hi, {3, 4, 5}, 5, 0.5, {0, 0, 0}), constantTf());
  struct Case {
    glm::dvec3 position, focal;
    double nearDepth;
    bool parallel;
  };
  const Case cases[] = {
      {{0.1, 0.2, 0.3}, {0.3, 0.1, -1}, 0.0, false},   // eye inside, rays start at the eye
      {{0.1, 0.2, 0.3}, {0.3, 0.1, -1}, 0.35, false},  // eye inside, near plane inside too
      {{0.2, -0.1, 2.5}, {0, 0, 0}, 2.0, false},       // eye outside, near plane cuts the box
      {{0.2, -0.1, 2.5}, {0, 0, 0}, 2.0, true},        // same, parallel
      {{0.05, 0.1, 0.2}, {0.1, 0.3, -1}, 0.0, true},   // parallel eye plane inside the box
  };
  for (const Case& k : cases) {
    Camera camera;
    camera.position = k.position;
    camera.focalPoint = k.focal;
    camera.viewAngleDeg = 75;
    camera.nearDepth = k.nearDepth;
    camera.parallelProjection = k.parallel;
    camera.parallelScale = 1.4;
    const View view(camera, 48, 48);
    SCOPED_TRACE("near " + std::to_string(k.nearDepth) + (k.parallel ? " parallel" : ""));
    const BoxCheck c = expectConstantBox(render(data, view), view, lo, hi);
    EXPECT_GT(c.compared, 800);
  }
}

TEST(ZSweepClosedForm, DisconnectedBoxesLeaveTheGapEmpty) {
  // Two boxes one behind the other along the view: the gap between them must add nothing.
  TetMesh a = makeBoxMesh({-1, -1, 0.5}, {1, 1, 1.0}, {3, 3, 2}, 5, 0.5, {0, 0, 0});
  const TetMesh b = makeBoxMesh({-1, -1, -1.0}, {1, 1, -0.25}, {2, 3, 2}, 6, 0.5, {0, 0, 0});
  const auto offset = static_cast<int32_t>(a.positions.size());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  a.fields[0].values.insert(a.fields[0].values.end(), b.fields[0].values.begin(),
                            b.fields[0].values.end());
  for (Tet t : b.tets) {
    for (int32_t& v : t) v += offset;
    a.tets.push_back(t);
  }
  const SceneData data = sceneOf(std::move(a), constantTf());
  Camera camera;
  camera.position = {0, 0, 4};
  camera.focalPoint = {0, 0, 0};
  camera.parallelProjection = true;
  camera.parallelScale = 0.9;  // inside the boxes' footprint: every ray crosses both
  const View view(camera, 40, 40);
  const Image image = render(data, view);
  // Depth inside matter: 0.5 + 0.75, without the 0.75 gap.
  const double alpha = 1.0 - std::exp(-kBoxOpacity * 1.25 / kBoxUnitDistance);
  for (const glm::vec4& p : image.pixels) {
    ASSERT_NEAR(p.a, alpha, kClosedFormTolerance);
    ASSERT_NEAR(p.r, kBoxColor.r * alpha, kClosedFormTolerance);
  }
}

TEST(ZSweepMemory, EarlyCompositingBoundsThePixelLists) {
  // 160 cubes deep: a few hundred intersections per ray.
  const SceneData data =
      sceneOf(makeBoxMesh({-1, -1, -6}, {1, 1, 6}, {2, 2, 160}, 5, 0.5, {0, 0, 0}),
              TransferFunction({{0.0, kBoxColor}, {1.0, kBoxColor}}, {{0.0, 0.01}, {1.0, 0.01}},
                               kBoxUnitDistance));
  Camera camera;
  camera.position = {0, 0, 20};
  camera.focalPoint = {0, 0, 0};
  camera.parallelProjection = true;
  camera.parallelScale = 1.2;
  const View view(camera, 32, 32);
  RenderOptions options;
  options.tiles.tilesX = options.tiles.tilesY = 1;
  RunStats early, late;
  const Image a = render(data, view, options, &early);
  options.zsweep.earlyCompositing = false;
  const Image b = render(data, view, options, &late);
  const int64_t intersections = early.counts.at("intersections");
  EXPECT_GT(intersections, 32 * 32 * 200);
  EXPECT_EQ(late.counts.at("peak_pixel_entries"), intersections);
  // With early compositing only a few entries per pixel are pending at any time.
  EXPECT_LT(early.counts.at("peak_pixel_entries"), 8 * 32 * 32);
  EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(glm::vec4)), 0);
}

// Distance from a point to the nearest projected edge of a boundary face.
double distanceToBoundaryEdge(const SceneData& data, const View& view, double x, double y) {
  double best = std::numeric_limits<double>::infinity();
  const MeshTopology& topo = *data.topology;
  for (std::size_t f = 0; f < topo.faces.size(); ++f) {
    if (!topo.isBoundary(static_cast<int32_t>(f))) continue;
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 a(data.mesh->positions[topo.faces[f][k]]);
      const glm::dvec3 b(data.mesh->positions[topo.faces[f][(k + 1) % 3]]);
      if (view.depth(a) <= 0 || view.depth(b) <= 0) continue;
      const glm::dvec2 pa = view.project(a), pb = view.project(b), p(x, y);
      const glm::dvec2 ab = pb - pa;
      const double len2 = glm::dot(ab, ab);
      const double t = len2 > 0 ? std::clamp(glm::dot(p - pa, ab) / len2, 0.0, 1.0) : 0.0;
      best = std::min(best, glm::length(p - (pa + t * ab)));
    }
  }
  return best;
}

// Renders with ZSWEEP and the reference; checks the tolerance and the silhouette exceptions.
void expectMatchesReference(const SceneData& data, const View& view, const std::string& what) {
  RenderOptions reference;
  reference.method = MethodKind::Reference;
  Image expected;
  try {
    expected = render(data, view, reference);
  } catch (const UsageError& e) {
    GTEST_SKIP() << "the reference renderer is not available: " << e.what();
  }
  const Image got = render(data, view);
  int exceptions = 0;
  float worst = 0;
  for (int j = 0; j < got.height; ++j) {
    for (int i = 0; i < got.width; ++i) {
      float err = 0;
      for (int c = 0; c < 4; ++c)
        err = std::max(err, std::fabs(got.at(i, j)[c] - expected.at(i, j)[c]));
      if (err <= kReferenceTolerance) {
        worst = std::max(worst, err);
        continue;
      }
      ++exceptions;
      const double d = distanceToBoundaryEdge(data, view, i + 0.5, j + 0.5);
      EXPECT_LE(d, kSilhouetteDistancePx) << what << ": pixel (" << i << ", " << j << ") off by "
                                          << err << " is " << d << " px from any silhouette edge";
    }
  }
  EXPECT_LE(exceptions, kAllowedExceptionFraction * got.width * got.height) << what;
  ::testing::Test::RecordProperty(what + "_max_error", std::to_string(worst));
}

std::vector<Camera> viewsAround(const Bounds3& bounds) {
  const glm::dvec3 centre = 0.5 * (bounds.lo + bounds.hi);
  const Camera framed = frameBounds(bounds);
  const double distance = glm::length(framed.position - centre);
  std::vector<Camera> cams;
  // Along the axes (views through the slot and holes), then two oblique ones.
  const glm::dvec3 dirs[] = {{0, 0, 1}, {1, 0, 0}, {0, -1, 0}, {0.6, 0.5, 0.62}, {-0.3, 0.8, -0.5}};
  for (const glm::dvec3& d : dirs) {
    Camera c = framed;
    c.position = centre + distance * glm::normalize(d);
    c.viewUp = std::fabs(glm::normalize(d).y) > 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
    cams.push_back(c);
  }
  return cams;
}

void expectViewsMatchReference(const SceneData& data, const std::string& name) {
  int k = 0;
  for (Camera camera : viewsAround(data.bounds)) {
    for (const bool parallel : {false, true}) {
      camera.parallelProjection = parallel;
      const View view(camera, 96, 96);
      const std::string what = name + "_view" + std::to_string(k) + (parallel ? "_parallel" : "");
      expectMatchesReference(data, view, what);
      if (::testing::Test::IsSkipped()) return;
    }
    ++k;
  }
}

TEST(ZSweepVsReference, BuiltInSpxStyleMesh) {
  const TetMesh mesh = makeSpxStyleMesh();
  const double diagonal = glm::length(meshBounds(mesh).hi - meshBounds(mesh).lo);
  expectViewsMatchReference(sceneOf(mesh, varyingTf(0.15 * diagonal)), "spx_style");
}

TEST(ZSweepVsReference, RealSpx) {
  VF_REAL_DATA_OR_SKIP(path, "spx/spx.off");
  const TetMesh mesh = readOffMesh(path);
  const double diagonal = glm::length(meshBounds(mesh).hi - meshBounds(mesh).lo);
  expectViewsMatchReference(sceneOf(mesh, varyingTf(0.15 * diagonal)), "spx");
}

TEST(ZSweepVsReference, LinearRampBoxWithTies) {
  // Rays through grid edges and vertices and along edge-on faces, with a varying scalar.
  const SceneData data = sceneOf(
      makeBoxMesh({-1, -1, -1}, {1, 1, 1}, {4, 4, 4}, 5, 0.6, {0.15, 0.1, -0.12}), varyingTf(1.0));
  Camera camera;
  camera.position = {0, 0, 5};
  camera.focalPoint = {0, 0, 0};
  camera.parallelProjection = true;
  camera.parallelScale = 65.0 / 64.0 * 1.25;
  expectMatchesReference(data, View(camera, 65, 65), "ramp_parallel");
  camera.parallelProjection = false;
  expectMatchesReference(data, View(camera, 65, 65), "ramp_perspective");
}

TEST(ZSweepVsReference, CameraInsideTheSpxStyleMesh) {
  const TetMesh mesh = makeSpxStyleMesh();
  const Bounds3 b = meshBounds(mesh);
  const double diagonal = glm::length(b.hi - b.lo);
  const SceneData data = sceneOf(mesh, varyingTf(0.15 * diagonal));
  // A point inside the mesh: the centroid of a tet in the middle of the list.
  const Tet& t = data.mesh->tets[data.mesh->tetCount() / 2];
  glm::dvec3 inside(0.0);
  for (int32_t v : t) inside += 0.25 * glm::dvec3(data.mesh->positions[v]);
  Camera camera;
  camera.position = inside;
  camera.focalPoint = 0.5 * (b.lo + b.hi);
  camera.viewAngleDeg = 80;
  expectMatchesReference(data, View(camera, 96, 96), "inside_near0");
  camera.nearDepth = 0.05 * diagonal;
  expectMatchesReference(data, View(camera, 96, 96), "inside_near");
}

// Cells the transfer function leaves (nearly) transparent are left out of the walk: a third of
// the cells of SPX with its own transfer function. The built-in mesh with extinction zero over the
// lower half of its scalar range, or 1e-9 per unit there, from outside, through the holes, in
// parallel, and from inside a left-out cell (its cross-section pseudo-face goes too).
struct TransparentCase {
  SceneData data;
  std::vector<View> views;
};

TransparentCase transparentLowerHalf(double faintOpacity) {
  const TetMesh mesh = makeSpxStyleMesh();
  const auto [lo, hi] =
      std::minmax_element(mesh.fields[0].values.begin(), mesh.fields[0].values.end());
  const double mid = 0.5 * (*lo + *hi);
  const double diagonal = glm::length(meshBounds(mesh).hi - meshBounds(mesh).lo);
  TransparentCase c{sceneOf(mesh, TransferFunction({{*lo, {0.9, 0.3, 0.1}}, {*hi, {0.1, 0.4, 0.9}}},
                                                   {{*lo, faintOpacity},
                                                    {mid, faintOpacity},
                                                    {mid + 0.1 * (*hi - mid), 0.5},
                                                    {*hi, 1.0}},
                                                   0.1 * diagonal)),
                    {}};
  for (Camera camera : viewsAround(c.data.bounds)) {
    for (const bool parallel : {false, true}) {
      camera.parallelProjection = parallel;
      c.views.emplace_back(camera, 64, 64);
    }
  }
  // From the centroid of a cell wholly in the lower half, looking at the middle.
  for (const Tet& t : c.data.mesh->tets) {
    double top = -std::numeric_limits<double>::infinity();
    glm::dvec3 centroid(0.0);
    for (const int32_t v : t) {
      top = std::max(top, static_cast<double>(c.data.scalars->values[v]));
      centroid += 0.25 * glm::dvec3(c.data.mesh->positions[v]);
    }
    if (top >= mid) continue;
    Camera camera;
    camera.position = centroid;
    camera.focalPoint = 0.5 * (c.data.bounds.lo + c.data.bounds.hi);
    camera.viewAngleDeg = 80;
    c.views.emplace_back(camera, 64, 64);
    camera.nearDepth = 0.02 * diagonal;
    c.views.emplace_back(camera, 64, 64);
    break;
  }
  return c;
}

float maxAbsDifference(const Image& a, const Image& b) {
  return static_cast<float>(compareImages(a, b, 0.0).overall.maxAbs);
}

TEST(ZSweepTransparentCells, CellsOfZeroExtinctionAreLeftOutAndNoBitMoves) {
  const TransparentCase c = transparentLowerHalf(0.0);
  RenderOptions all;
  all.zsweep.skipTransparentCells = false;
  RenderOptions oneTile;
  oneTile.tiles.tilesX = oneTile.tiles.tilesY = 1;
  for (std::size_t k = 0; k < c.views.size(); ++k) {
    RunStats skipped, kept;
    const Image a = render(c.data, c.views[k], {}, &skipped);
    const Image b = render(c.data, c.views[k], all, &kept);
    const Image untiled = render(c.data, c.views[k], oneTile);
    EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(glm::vec4)), 0)
        << "view " << k << ": max abs " << maxAbsDifference(a, b);
    EXPECT_EQ(
        std::memcmp(a.pixels.data(), untiled.pixels.data(), a.pixels.size() * sizeof(glm::vec4)), 0)
        << "view " << k;
    EXPECT_GT(skipped.counts.at("cells_left_out_transparent"),
              static_cast<int64_t>(c.data.mesh->tetCount() / 5));
    EXPECT_EQ(kept.counts.at("cells_left_out_transparent"), 0);
    EXPECT_LT(skipped.counts.at("faces_projected"), kept.counts.at("faces_projected"))
        << "view " << k;
    float brightest = 0;
    for (const glm::vec4& p : a.pixels) brightest = std::max(brightest, p.a);
    EXPECT_GT(brightest, 0.01f) << "view " << k << " shows nothing";
  }
}

TEST(ZSweepTransparentCells, NegligibleCellsMoveNoChannelBeyondTheGivenError) {
  // Extinction 1e-9 / (0.1 diagonal) per unit: over the whole diagonal 1e-8 of alpha.
  const TransparentCase c = transparentLowerHalf(1e-9);
  RenderOptions all;
  all.zsweep.skipTransparentCells = false;
  RenderOptions exactOnly;
  exactOnly.zsweep.transparentError = 0.0;
  RenderOptions tight;
  tight.zsweep.transparentError = 1e-9;  // below what those cells may add: they stay
  float worst = 0;
  for (std::size_t k = 0; k < c.views.size(); ++k) {
    RunStats skipped, exact, kept;
    const Image a = render(c.data, c.views[k], {}, &skipped);
    const Image b = render(c.data, c.views[k], all);
    const Image e = render(c.data, c.views[k], exactOnly, &exact);
    const Image t = render(c.data, c.views[k], tight, &kept);
    EXPECT_GT(skipped.counts.at("cells_left_out_transparent"),
              static_cast<int64_t>(c.data.mesh->tetCount() / 5));
    EXPECT_EQ(exact.counts.at("cells_left_out_transparent"), 0);
    EXPECT_EQ(kept.counts.at("cells_left_out_transparent"), 0);
    EXPECT_EQ(std::memcmp(b.pixels.data(), e.pixels.data(), b.pixels.size() * sizeof(glm::vec4)),
              0);
    EXPECT_EQ(std::memcmp(b.pixels.data(), t.pixels.data(), b.pixels.size() * sizeof(glm::vec4)),
              0);
    const float difference = maxAbsDifference(a, b);
    EXPECT_LE(difference, RenderOptions{}.zsweep.transparentError) << "view " << k;
    worst = std::max(worst, difference);
  }
  // The faint cells did add light (else the case shows nothing about the bound).
  EXPECT_GT(worst, 0.0f);
}

}  // namespace
}  // namespace vf
