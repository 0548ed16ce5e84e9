// Every mesh method on hostile content: extreme transfer functions, NaN/Inf scalars,
// degenerate cells, and thousands of layers along one ray with bounded pixel lists.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "datasets/generators.h"
#include "tests/stability/stability_support.h"

namespace vf::stability {
namespace {

// As in mesh_geometry_test: float depths (<= 1e-6 per segment end at these depths) over a few
// segments per ray, composited in float; a lost or doubled cell costs >= 1e-2.
constexpr double kPixelTolerance = 2e-5;
// The steep step and the narrow peak are integrated in closed form by the exact integrator; the
// peak's optical depth (1) is carried by a scalar interval of 2e-3, which float scalars at the
// segment ends (6e-8) resolve to 1e-4 relative.
constexpr double kSteepTfTolerance = 2e-4;
// Extinction 1e6 over a unit chord: the color reached is the front color up to C' / tau = 1e-6.
constexpr double kOpaqueTolerance = 1e-5;

// n layers of thickness 0.5 / n whose planes are floats (rounded to 6e-8 at |z| <= 2): the summed
// chord may drift by n * 1.2e-7 = 2.4e-4 for 2000 layers, times dalpha/dL = tau e^-2 ~ 0.55.
constexpr double kLayerTolerance = 3e-4;

const glm::dvec3 kColor(0.8, 0.6, 0.3);

class MeshContent : public ::testing::TestWithParam<MeshMethod> {};

// [-1, 1]^2 x [-0.5, 0.5] with scalar 0 at the front face (z = 0.5) and 1 at the back, viewed
// along -z through a window inside its footprint: every ray has chord 1 and ds/dl = 1.
const Box kSlab{{-1, -1, -0.5}, {1, 1, 0.5}};
TetMesh rampSlab() {
  return makeBoxMesh(kSlab.lo, kSlab.hi, {4, 4, 4}, 5, 0.5, {0, 0, -1});
}
Camera slabCamera() {
  return parallelAt({0.01, 0.03, 3}, {0.01, 0.03, 0}, 0.6);
}
constexpr int kSlabPx = 8;

// Renders and checks every pixel equals `want` (the slab is seen without silhouettes).
void expectUniform(const SceneData& data, const MeshMethod& method, glm::dvec4 want,
                   double tolerance, const std::string& what) {
  auto r = tryRender(data, method.options, slabCamera(), kSlabPx, kSlabPx);
  if (!r) GTEST_SKIP() << method.name << " is not built";
  EXPECT_EQ(nonFiniteCount(r->image), 0) << what;
  double maxError = 0;
  for (const auto& p : r->image.pixels) {
    for (int c = 0; c < 4; ++c) maxError = std::max(maxError, std::abs(p[c] - want[c]));
  }
  EXPECT_LE(maxError, tolerance) << what << ": first pixel " << r->image.pixels[0].r << " "
                                 << r->image.pixels[0].a;
}

TEST_P(MeshContent, AllTransparentTransferFunctionGivesAnEmptyImage) {
  const SceneData data =
      meshScene(rampSlab(), TransferFunction({{0.0, kColor}}, {{0.0, 0.0}}, 1.0, "t"));
  expectUniform(data, GetParam(), glm::dvec4(0.0), 0.0, "transparent");
}

TEST_P(MeshContent, OpaqueExtinctionShowsTheFrontColor) {
  const glm::dvec3 front(0.9, 0.1, 0.2), back(0.1, 0.9, 0.7);
  const SceneData data = meshScene(
      rampSlab(), TransferFunction({{0.0, front}, {1.0, back}}, {{0.0, 1e6}}, 1.0, "opaque"));
  expectUniform(data, GetParam(), glm::dvec4(front, 1.0), kOpaqueTolerance, "extinction 1e6");
}

TEST_P(MeshContent, SteepStepInOpacity) {
  // tau = 0 for s < 0.5, A for s > 0.5 + 1e-6 (linear in between): optical depth A (0.5 - 5e-7).
  constexpr double kA = 1.7;
  const SceneData data =
      meshScene(rampSlab(),
                TransferFunction({{0.0, kColor}},
                                 {{0.0, 0.0}, {0.5, 0.0}, {0.5 + 1e-6, kA}, {1.0, kA}}, 1.0, "s"));
  expectUniform(data, GetParam(), constantSegment(kColor, kA, 0.5 - 5e-7), kSteepTfTolerance,
                "step");
}

TEST_P(MeshContent, PeakNarrowerThanACellsScalarSpan) {
  // A tent of height H and half-width w at s = 0.3 (cells span 0.25 in s): optical depth H w.
  constexpr double kH = 1000, kW = 1e-3;
  const SceneData data = meshScene(
      rampSlab(),
      TransferFunction({{0.0, kColor}}, {{0.0, 0.0}, {0.3 - kW, 0.0}, {0.3, kH}, {0.3 + kW, 0.0}},
                       1.0, "peak"));
  expectUniform(data, GetParam(), constantSegment(kColor, 1.0, kH * kW), kSteepTfTolerance, "peak");
}

TEST_P(MeshContent, ScalarsOutsideTheTransferFunctionRangeAreClamped) {
  // Nodes over [10, 20]; every scalar is below, so the first node holds: tau 0.9, color c0.
  const glm::dvec3 c0(0.2, 0.4, 0.9);
  const SceneData data = meshScene(
      rampSlab(),
      TransferFunction({{10.0, c0}, {20.0, kColor}}, {{10.0, 0.9}, {20.0, 0.1}}, 1.0, "range"));
  expectUniform(data, GetParam(), constantSegment(c0, 0.9, 1.0), kPixelTolerance, "below range");
}

TEST_P(MeshContent, NanAndInfiniteScalarsNeverGiveNanPixels) {
  // No value is right for a NaN scalar; the contract is a finite image with alpha in [0, 1].
  TetMesh mesh = rampSlab();
  auto& values = mesh.fields[0].values;
  values[values.size() / 3] = std::numeric_limits<float>::quiet_NaN();
  values[values.size() / 2] = std::numeric_limits<float>::infinity();
  values[2 * values.size() / 3] = -std::numeric_limits<float>::infinity();
  const SceneData data = meshScene(mesh, TransferFunction({{0.0, kColor}, {1.0, {0.1, 0.2, 0.3}}},
                                                          {{0.0, 0.5}, {1.0, 2.0}}, 1.0, "nan"));
  auto r = tryRender(data, GetParam().options, lookAt({0.1, 0.2, 3}, {0, 0, 0}), 16, 16);
  if (!r) GTEST_SKIP() << GetParam().name << " is not built";
  EXPECT_EQ(nonFiniteCount(r->image), 0);
  for (const auto& p : r->image.pixels) {
    ASSERT_GE(p.a, 0.0f);
    ASSERT_LE(p.a, 1.0f + 1e-6f);
  }
}

// --- Degenerate cells: a constant box of chord 1 plus cells that must add nothing. ---

TransferFunction constantTf(double tau) {
  return TransferFunction({{0.0, kColor}}, {{0.0, tau}}, 1.0, "constant");
}

TetMesh constantSlab(glm::ivec3 cells = {4, 4, 2}, int tetsPerCube = 5) {
  return makeBoxMesh(kSlab.lo, kSlab.hi, cells, tetsPerCube, 0.5, glm::dvec3(0.0));
}

const glm::dvec4 kSlabWant = constantSegment(kColor, 0.8, 1.0);

TEST_P(MeshContent, ZeroVolumeTetsAddNothing) {
  // Flat tets (four coplanar vertices) in front of the slab, in its front face's plane, and a tet
  // with a repeated vertex id inside it.
  TetMesh mesh = constantSlab();
  auto addVertex = [&](glm::vec3 p) {
    mesh.positions.push_back(p);
    mesh.fields[0].values.push_back(0.5f);
    return static_cast<int32_t>(mesh.positions.size() - 1);
  };
  for (float z : {1.0f, 0.5f, 0.1f}) {
    const int32_t a = addVertex({-0.9f, -0.9f, z}), b = addVertex({0.9f, -0.8f, z}),
                  c = addVertex({0.1f, 0.9f, z}), d = addVertex({0.0f, 0.0f, z});
    mesh.tets.push_back({a, b, c, d});
  }
  mesh.tets.push_back({mesh.tets[0][0], mesh.tets[0][0], mesh.tets[0][1], mesh.tets[0][2]});
  expectUniform(meshScene(mesh, constantTf(0.8)), GetParam(), kSlabWant, kPixelTolerance,
                "zero-volume tets");
}

TEST_P(MeshContent, DuplicatedVerticesTetSoup) {
  // Every tet with its own copies of its vertices: no face is shared, every face is boundary and
  // coincides with its neighbour's copy.
  const TetMesh conforming = constantSlab();
  TetMesh soup;
  soup.fields.push_back({"s", {}});
  for (const Tet& t : conforming.tets) {
    Tet own;
    for (int k = 0; k < 4; ++k) {
      own[k] = static_cast<int32_t>(soup.positions.size());
      soup.positions.push_back(conforming.positions[t[k]]);
      soup.fields[0].values.push_back(conforming.fields[0].values[t[k]]);
    }
    soup.tets.push_back(own);
  }
  expectUniform(meshScene(soup, constantTf(0.8)), GetParam(), kSlabWant, kPixelTolerance, "soup");
}

TEST_P(MeshContent, NonConformingInterfaceWithTJunctions) {
  // The slab's front half in 4x4 cubes, its back half in 3x3: the two meet at z = 0 with no shared
  // face (every interface face is a boundary face, vertices of one lie inside faces of the other).
  const TetMesh front = makeBoxMesh({-1, -1, 0}, {1, 1, 0.5}, {4, 4, 1}, 5, 0.5, glm::dvec3(0.0));
  const TetMesh back = makeBoxMesh({-1, -1, -0.5}, {1, 1, 0}, {3, 3, 1}, 6, 0.5, glm::dvec3(0.0));
  expectUniform(meshScene(merge(front, back), constantTf(0.8)), GetParam(), kSlabWant,
                kPixelTolerance, "T-junctions");
}

TEST_P(MeshContent, SliverLayer) {
  // The middle plane of three cell layers moved to 1e-6 of the next: a conforming layer of
  // slivers (positive but ~1e-6 volume).
  TetMesh mesh = makeBoxMesh(kSlab.lo, kSlab.hi, {4, 4, 3}, 6, 0.5, glm::dvec3(0.0));
  const float lower = -0.5f + 1.0f / 3.0f, upper = 0.5f - 1.0f / 3.0f;
  for (auto& p : mesh.positions) {
    if (std::abs(p.z - lower) < 1e-5f) p.z = 0.0f;
    if (std::abs(p.z - upper) < 1e-5f) p.z = 1e-6f;
  }
  expectUniform(meshScene(mesh, constantTf(0.8)), GetParam(), kSlabWant, kPixelTolerance,
                "slivers");
}

TEST_P(MeshContent, InvertedAndMixedOrientation) {
  for (int every : {1, 2}) {
    TetMesh mesh = constantSlab({4, 4, 2}, 6);
    for (std::size_t t = 0; t < mesh.tets.size(); t += every)
      std::swap(mesh.tets[t][0], mesh.tets[t][1]);
    expectUniform(meshScene(mesh, constantTf(0.8)), GetParam(), kSlabWant, kPixelTolerance,
                  every == 1 ? "all inverted" : "mixed");
  }
}

TEST_P(MeshContent, ThousandsOfLayersKeepPixelListsBounded) {
  // N disjoint slabs of thickness h stacked along the ray: alpha = 1 - exp(-tau N h). Live
  // pixel-list entries must not grow with N (each slab is flushed once the sweep passes it).
  constexpr double kTauTotal = 2.0;
  const auto layered = [](int n) {
    const TetMesh one =
        makeBoxMesh({-1, -1, 0}, {1, 1, 0.5 / n}, {1, 1, 1}, 5, 0.5, glm::dvec3(0.0));
    TetMesh mesh = one;
    for (int k = 1; k < n; ++k) {
      const auto offset = static_cast<int32_t>(mesh.positions.size());
      for (const auto& p : one.positions) {
        mesh.positions.push_back({p.x, p.y, p.z - static_cast<float>(k) / n});
      }
      mesh.fields[0].values.insert(mesh.fields[0].values.end(), one.fields[0].values.begin(),
                                   one.fields[0].values.end());
      for (Tet t : one.tets)
        mesh.tets.push_back({t[0] + offset, t[1] + offset, t[2] + offset, t[3] + offset});
    }
    return mesh;
  };
  std::int64_t peak[2] = {0, 0};
  int index = 0;
  for (int n : {200, 2000}) {
    const SceneData data = meshScene(layered(n), constantTf(kTauTotal * 2.0));
    auto r = tryRender(data, GetParam().options, parallelAt({0.01, 0.02, 3}, {0.01, 0.02, 0}, 0.5),
                       4, 4);
    if (!r) GTEST_SKIP() << GetParam().name << " is not built";
    EXPECT_EQ(nonFiniteCount(r->image), 0);
    const glm::dvec4 want = constantSegment(kColor, kTauTotal * 2.0, 0.5);
    for (const auto& p : r->image.pixels)
      ASSERT_NEAR(p.a, want.a, kLayerTolerance) << n << " layers";
    const auto it = r->stats.counts.find("peak_pixel_entries");
    if (it != r->stats.counts.end()) {
      peak[index] = it->second;
      RecordProperty("peak_pixel_entries_" + std::to_string(n), std::to_string(it->second));
    }
    ++index;
  }
  if (GetParam().options.method == MethodKind::ZSweep) {
    EXPECT_GT(peak[0], 0);
    EXPECT_LE(peak[1], 2 * peak[0]) << "pixel lists grow with the depth complexity";
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, MeshContent, ::testing::ValuesIn(meshMethods()), methodName);

}  // namespace
}  // namespace vf::stability
