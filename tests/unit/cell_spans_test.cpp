// The ray caster's hit -> cell span -> pixel passes on hand-made hit lists (passes/raycast).
#include <algorithm>
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "engine/integrator.h"
#include "passes/raycast/raycast_passes.h"

namespace vf::detail {
namespace {

// Spans are copied from the hits without arithmetic, so they are compared exactly.
constexpr double kExact = 0.0;
// The exact integrator against 1 - exp(-tau L) (1e-9 relative), but integrateSpans composites
// pieces that Integrator::integrateBatch returns in float (as the image is): each is within 2^-24
// relative of the exact piece, so a few pieces stay within 1e-7.
constexpr double kIntegratorTolerance = 1e-7;

HitPoint hit(double t, int32_t a, int32_t b, double scalar = 0.0) {
  return {t, scalar, {a, b}};
}

std::vector<CellSpan> spansOf(const std::vector<HitPoint>& hits) {
  CellSpanIndex index;
  std::vector<CellSpan> spans;
  buildCellSpans(hits, index, spans);
  return spans;
}

TEST(CellSpans, GenericRayGivesOneSpanPerCellInOrder) {
  // Outside -> cell 4 -> cell 7 -> outside.
  const auto spans = spansOf({hit(1.0, 4, -1, 0.1), hit(2.0, 4, 7, 0.2), hit(3.5, 7, -1, 0.3)});
  ASSERT_EQ(spans.size(), 2u);
  EXPECT_EQ(spans[0].cell, 4);
  EXPECT_NEAR(spans[0].tFront, 1.0, kExact);
  EXPECT_NEAR(spans[0].tBack, 2.0, kExact);
  EXPECT_NEAR(spans[0].scalarFront, 0.1, kExact);
  EXPECT_NEAR(spans[0].scalarBack, 0.2, kExact);
  EXPECT_EQ(spans[1].cell, 7);
  EXPECT_NEAR(spans[1].tFront, 2.0, kExact);
  EXPECT_NEAR(spans[1].tBack, 3.5, kExact);
}

TEST(CellSpans, TiesAtAnEdgeInAnyOrderGiveTheSameSpans) {
  // A ray through an edge shared by four cells 0..3 (faces 0|1, 1|2, 2|3, 3|0 at depth 2), coming
  // from cell 0 (entered at 1) and going on in cell 2 (left at 3). However the four tied faces
  // are ordered, cell 0 spans [1, 2], cell 2 spans [2, 3], cells 1 and 3 are only touched.
  std::vector<HitPoint> tie = {hit(2.0, 0, 1), hit(2.0, 1, 2), hit(2.0, 2, 3), hit(2.0, 3, 0)};
  std::sort(tie.begin(), tie.end(),
            [](const HitPoint& a, const HitPoint& b) { return a.cells < b.cells; });
  do {
    std::vector<HitPoint> hits = {hit(1.0, 0, -1)};
    hits.insert(hits.end(), tie.begin(), tie.end());
    hits.push_back(hit(3.0, 2, -1));
    double length[4] = {0, 0, 0, 0};
    for (const CellSpan& s : spansOf(hits)) length[s.cell] += s.tBack - s.tFront;
    EXPECT_NEAR(length[0], 1.0, kExact);
    EXPECT_NEAR(length[1], 0.0, kExact);
    EXPECT_NEAR(length[2], 1.0, kExact);
    EXPECT_NEAR(length[3], 0.0, kExact);
  } while (std::next_permutation(tie.begin(), tie.end(), [](const HitPoint& a, const HitPoint& b) {
    return a.cells < b.cells;
  }));
}

TEST(CellSpans, CellStaysOpenWhileOtherCellsAreHitAlongItsFace) {
  // A ray lying in the face between cell 5 (one side) and cells 8, 9 (other side): cell 5 is hit
  // at 1 and 4, while 8 and 9 meet at 2.5 in between. Cell 5 still gets [1, 4].
  const auto spans =
      spansOf({hit(1.0, 5, -1), hit(1.0, 8, -1), hit(2.5, 8, 9), hit(4.0, 5, -1), hit(4.0, 9, -1)});
  ASSERT_EQ(spans.size(), 3u);
  EXPECT_EQ(spans[0].cell, 5);
  EXPECT_NEAR(spans[0].tBack, 4.0, kExact);
}

TEST(CellSpans, RayStartingInsideACellGetsThatCellFromItsStart) {
  // The unit corner tet with scalar = x. A ray from (0.1, 0.1, 0.1) along +x leaves through the
  // face x + y + z = 1 at depth 0.7: the only hit, and its cell is extended back to depth 0.
  TetMesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  mesh.tets = {{0, 1, 2, 3}};
  const std::vector<float> scalars = {0.0f, 1.0f, 0.0f, 0.0f};
  std::vector<CellSpan> spans = {{0, 0.7, 0.7, 0.8, 0.8}};
  ASSERT_TRUE(extendStartSpan({0.1, 0.1, 0.1}, 0.0, mesh, scalars.data(), 1e-6, spans));
  ASSERT_EQ(spans.size(), 1u);
  EXPECT_NEAR(spans[0].tFront, 0.0, kExact);
  EXPECT_NEAR(spans[0].tBack, 0.7, kExact);
  EXPECT_NEAR(spans[0].scalarFront, 0.1, 1e-12);  // barycentric interpolation in double
  // A start point outside the tet leaves the spans alone.
  std::vector<CellSpan> outside = {{0, 0.7, 0.7, 0.8, 0.8}};
  EXPECT_FALSE(extendStartSpan({-0.1, 0.1, 0.1}, 0.0, mesh, scalars.data(), 1e-6, outside));
  EXPECT_NEAR(outside[0].tFront, 0.7, kExact);
}

TEST(CellSpans, RayStartingOnAnEdgeGetsTheCellItEnters) {
  // Tets A (x >= 0) and B (x <= 0) share the face x = 0. From (0, 0.1, 0.1) on that face the ray
  // along +x enters A and leaves it through x + y + z = 1 at depth 0.8; B is only touched at the
  // start (a hit at depth 1e-9 after rounding). A is found though its only hit is at the second
  // depth, and gets [0, 0.8]; B's touch is left empty.
  TetMesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1, 0, 0}};
  mesh.tets = {{0, 1, 2, 3}, {0, 4, 2, 3}};
  const std::vector<float> scalars = {0.0f, 1.0f, 0.0f, 0.0f, 0.0f};
  std::vector<CellSpan> spans = {{1, 1e-9, 1e-9, 0.0, 0.0}, {0, 0.8, 0.8, 0.8, 0.8}};
  ASSERT_TRUE(extendStartSpan({0.0, 0.1, 0.1}, 0.0, mesh, scalars.data(), 1e-6, spans));
  EXPECT_EQ(spans[0].cell, 0);
  EXPECT_NEAR(spans[0].tFront, 0.0, kExact);
  EXPECT_NEAR(spans[0].tBack, 0.8, kExact);
  EXPECT_NEAR(spans[0].scalarFront, 0.0, 1e-12);
}

// Tets A (apex y = 1) and B (apex y = -1) sharing the face F = (0,0,0), (2,0,0), (0,0,2) in the
// plane y = 0, and a ray along +x at y = 0, z = 0.5 from x = -1: it runs inside F from x = 0
// (depth 1, on F's edge on the x = 0 axis) to x = 1.5 (depth 2.5, on F's edge x + z = 2), so both
// cells span [1, 2.5]. Hits put the entry on A's face only and the exit on B's only.
struct TwoTetsOnAPlane {
  TwoTetsOnAPlane() {
    mesh.positions = {{0, 0, 0}, {2, 0, 0}, {0, 0, 2}, {0.5, 1, 0.5}, {0.5, -1, 0.5}};
    mesh.tets = {{0, 1, 2, 3}, {0, 1, 2, 4}};
    topology = buildTopology(mesh);
  }
  TetMesh mesh;
  MeshTopology topology;
};

// Spans are joined only by copying hits, so they compare exactly; the plane tolerance is tiny.
constexpr double kPlaneTolerance = 1e-9;
constexpr double kReach = 4.0;

TEST(CellSpans, CellsAcrossAFaceHoldingTheRayGetTheHullOfTheirHits) {
  const TwoTetsOnAPlane scene;
  std::vector<CellSpan> spans;
  CellSpanIndex index;
  buildCellSpans(std::vector<HitPoint>{hit(1.0, 0, -1, 0.25), hit(2.5, 1, -1, 0.75)}, index, spans);
  std::vector<int32_t> cells;
  ASSERT_TRUE(joinCoplanarSpans({-1.0, 0.0, 0.5}, {1.0, 0.0, 0.0}, scene.mesh, scene.topology,
                                kPlaneTolerance, kPlaneTolerance, kReach, index, cells, spans));
  ASSERT_EQ(spans.size(), 2u);
  for (const CellSpan& span : spans) {
    EXPECT_NEAR(span.tFront, 1.0, kExact);
    EXPECT_NEAR(span.tBack, 2.5, kExact);
    EXPECT_NEAR(span.scalarFront, 0.25, kExact);
    EXPECT_NEAR(span.scalarBack, 0.75, kExact);
  }
}

TEST(CellSpans, CellsAcrossAFaceNotHoldingTheRayStayApart) {
  // The same hits for a ray 0.01 off the plane, or tilted by 0.01 within it: nothing joins.
  const TwoTetsOnAPlane scene;
  for (const auto& [origin, direction] :
       {std::pair{glm::dvec3(-1.0, 0.01, 0.5), glm::dvec3(1.0, 0.0, 0.0)},
        std::pair{glm::dvec3(-1.0, 0.0, 0.5), glm::dvec3(1.0, 0.01, 0.0)}}) {
    std::vector<CellSpan> spans;
    CellSpanIndex index;
    buildCellSpans(std::vector<HitPoint>{hit(1.0, 0, -1), hit(2.5, 1, -1)}, index, spans);
    std::vector<int32_t> cells;
    EXPECT_FALSE(joinCoplanarSpans(origin, direction, scene.mesh, scene.topology, kPlaneTolerance,
                                   kPlaneTolerance, kReach, index, cells, spans));
    ASSERT_EQ(spans.size(), 2u);
    EXPECT_NEAR(spans[0].tBack - spans[0].tFront, 0.0, kExact);
    EXPECT_NEAR(spans[1].tBack - spans[1].tFront, 0.0, kExact);
  }
}

class ConstantIntegrator : public ::testing::Test {
 protected:
  // Constant extinction 2 per unit length, white: a segment of length L has alpha 1 - exp(-2 L).
  ConstantIntegrator()
      : integrator_(makeIntegrator(
            TransferFunction({{0.0, {1, 1, 1}}, {1.0, {1, 1, 1}}}, {{0.0, 2.0}, {1.0, 2.0}}, 1.0),
            IntegratorOptions{})) {}
  std::unique_ptr<Integrator> integrator_;
};

TEST_F(ConstantIntegrator, OverlappingSpansAreCountedOnce) {
  // Two cells sharing the face the ray lies in both span [1, 3]; a third follows at [3, 4].
  const std::vector<CellSpan> spans = {
      {5, 1.0, 3.0, 0.5, 0.5}, {6, 1.0, 3.0, 0.5, 0.5}, {7, 3.0, 4.0, 0.5, 0.5}};
  glm::dvec4 rgba(0.0);
  EXPECT_EQ(integrateSpans(spans, 0.0, 1.0, *integrator_, 1.0, rgba), 2);
  EXPECT_NEAR(rgba.a, 1.0 - std::exp(-2.0 * 3.0), kIntegratorTolerance);
}

TEST_F(ConstantIntegrator, EmptySpansAndTheNearDepthAreRespected) {
  // A touched cell (empty span) contributes nothing; the part before startT is not seen; world
  // length is depth times lengthPerDepth.
  const std::vector<CellSpan> spans = {{1, 0.5, 0.5, 0.5, 0.5}, {2, 0.5, 2.0, 0.5, 0.5}};
  glm::dvec4 rgba(0.0);
  EXPECT_EQ(integrateSpans(spans, 1.0, 1.5, *integrator_, 1.0, rgba), 1);
  EXPECT_NEAR(rgba.a, 1.0 - std::exp(-2.0 * 1.0 * 1.5), kIntegratorTolerance);
}

TEST_F(ConstantIntegrator, StopsOnceAlphaReachesTheThreshold) {
  std::vector<CellSpan> spans;
  for (int i = 0; i < 10; ++i) spans.push_back({i, i * 0.5, (i + 1) * 0.5, 0.5, 0.5});
  glm::dvec4 rgba(0.0);
  // Each span has alpha 1 - exp(-1); after k spans alpha is 1 - exp(-k): 0.9 is passed at k = 3.
  EXPECT_EQ(integrateSpans(spans, 0.0, 1.0, *integrator_, 0.9, rgba), 3);
  EXPECT_NEAR(rgba.a, 1.0 - std::exp(-3.0), kIntegratorTolerance);
}

}  // namespace
}  // namespace vf::detail
