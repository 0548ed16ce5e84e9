// The reference's own pieces (passes/reference/optics.h, reference_passes.h) against closed forms
// worked out here: the Gauss-Kronrod rule, one interval's emission-absorption, the transfer
// function, a tet's chord and the tie rule on a shared face, overlapping media.
#include <gtest/gtest.h>

#include <cmath>

#include "passes/reference/optics.h"
#include "passes/reference/reference_passes.h"

namespace vf::detail {
namespace {

TEST(ReferenceOptics, KronrodWeightsSumToTheIntervalLength) {
  long double kronrod = KronrodRule::kKronrodWeights[7], gauss = KronrodRule::kGaussWeights[3];
  for (int k = 0; k < 7; ++k) kronrod += 2 * KronrodRule::kKronrodWeights[k];
  for (int k = 0; k < 3; ++k) gauss += 2 * KronrodRule::kGaussWeights[k];
  EXPECT_NEAR(static_cast<double>(kronrod), 2.0, 1e-17);
  EXPECT_NEAR(static_cast<double>(gauss), 2.0, 1e-17);
}

TEST(ReferenceOptics, KronrodIsExactOnPolynomialsAndAdaptsToSteepExponentials) {
  // 15 Kronrod points integrate degree 22 exactly: x^22 on [0, 1] is 1/23.
  long double sum = 0;
  integrateAdaptive<1>([](long double x, long double* v) { v[0] = std::pow(x, 22); }, 0.0L, 1.0L,
                       1e-30L, &sum, 40);  // depth 40: one panel, no bisection
  EXPECT_NEAR(static_cast<double>(sum), 1.0 / 23.0, 1e-16);
  // exp(-300 x) on [0, 1]: (1 - e^-300) / 300, which one panel gets badly wrong.
  long double one = 0, adaptive = 0;
  const auto steep = [](long double x, long double* v) { v[0] = std::exp(-300 * x); };
  integrateAdaptive<1>(steep, 0.0L, 1.0L, 1e-30L, &one, 40);
  integrateAdaptive<1>(steep, 0.0L, 1.0L, 1e-15L, &adaptive);
  EXPECT_GT(std::abs(static_cast<double>(one) - 1.0 / 300.0), 1e-6);
  EXPECT_NEAR(static_cast<double>(adaptive), 1.0 / 300.0, 1e-15);
}

TEST(ReferenceOptics, IntervalWithConstantAndLinearExtinction) {
  const glm::dvec3 c(0.8, 0.5, 0.2);
  // Constant: rgb = C (1 - e^{-tau L}), transmittance e^{-tau L}.
  RayLight light;
  addPolynomialInterval(2.0, 0.7, 0.7, 0.7 * c, 0.7 * c, 0.7 * c, light);
  EXPECT_NEAR(static_cast<double>(light.transmittance), std::exp(-1.4), 1e-15);
  EXPECT_NEAR(static_cast<double>(light.r), 0.8 * (1 - std::exp(-1.4)), 1e-14);
  // Linear extinction 0.2 -> 1.8 over 1.5, constant color: optical depth 1.5, rgb C (1 - e^-1.5).
  RayLight ramp;
  addPolynomialInterval(1.5, 0.2, 1.8, 0.2 * c, 1.0 * c, 1.8 * c, ramp);
  EXPECT_NEAR(static_cast<double>(ramp.transmittance), std::exp(-1.5), 1e-15);
  EXPECT_NEAR(static_cast<double>(ramp.g), 0.5 * (1 - std::exp(-1.5)), 1e-14);
  // A second interval behind the first is attenuated by the first's transmittance.
  addPolynomialInterval(1.0, 1.0, 1.0, c, c, c, ramp);
  EXPECT_NEAR(static_cast<double>(ramp.g),
              0.5 * (1 - std::exp(-1.5)) + std::exp(-1.5) * 0.5 * (1 - std::exp(-1.0)), 1e-14);
}

TEST(ReferenceOptics, IntervalWithColorVaryingAtConstantExtinction) {
  // tau constant, color c0 + k u: the integral of tau (c0 + k u) e^{-tau u} over [0, L] is
  // c0 (1 - e^{-tau L}) + k (1 - e^{-tau L} (1 + tau L)) / tau.
  const double tau = 1.3, length = 2.2, c0 = 0.1, c1 = 0.9;
  const double k = (c1 - c0) / length;
  RayLight light;
  addPolynomialInterval(length, tau, tau, glm::dvec3(tau * c0), glm::dvec3(tau * 0.5 * (c0 + c1)),
                        glm::dvec3(tau * c1), light);
  const double e = std::exp(-tau * length);
  EXPECT_NEAR(static_cast<double>(light.b), c0 * (1 - e) + k * (1 - e * (1 + tau * length)) / tau,
              1e-14);
}

TEST(ReferenceOptics, OpaqueIntervalShowsItsFrontColor) {
  RayLight light;
  addPolynomialInterval(1.0, 1e6, 1e6, glm::dvec3(1e6 * 0.25), glm::dvec3(1e6 * 0.5),
                        glm::dvec3(1e6 * 0.75), light);
  EXPECT_NEAR(static_cast<double>(light.r), 0.25, 1e-6);  // the color varies by 0.5 per unit
  EXPECT_EQ(static_cast<double>(light.transmittance), 0.0);
}

TEST(ReferenceOptics, TransferFunctionInterpolatesClampsAndListsBreakpoints) {
  const TransferFunction tf({{0.0, {0, 0, 0}}, {1.0, {1, 0.5, 0}}},
                            {{0.5, 0.2}, {0.75, 1.8}, {1.5, 0.6}}, 2.0, "test");
  const ReferenceTransfer t(tf);
  EXPECT_EQ(t.breakpoints(), (std::vector<double>{0.0, 0.5, 0.75, 1.0, 1.5}));
  EXPECT_DOUBLE_EQ(t.opacity(-3.0), 0.2);
  EXPECT_DOUBLE_EQ(t.opacity(0.625), 1.0);
  EXPECT_DOUBLE_EQ(t.opacity(9.0), 0.6);
  EXPECT_DOUBLE_EQ(t.color(0.25).g, 0.125);
  EXPECT_DOUBLE_EQ(t.color(7.0).r, 1.0);
  EXPECT_DOUBLE_EQ(t.maxOpacity(0.0, 0.7), 1.8 - 1.6 * 0.05 / 0.25);
  EXPECT_DOUBLE_EQ(t.unitDistance(), 2.0);
  // Opacity 1 is crossed rising at 0.5 + 0.25 * 0.8 / 1.6 and falling at 0.75 + 0.75 * 0.8 / 1.2.
  const std::vector<double> crossings = t.opacityCrossings(1.0);
  ASSERT_EQ(crossings.size(), 2u);
  EXPECT_DOUBLE_EQ(crossings[0], 0.625);
  EXPECT_DOUBLE_EQ(crossings[1], 1.25);
}

struct TwoTets {
  TetMesh mesh;
  ReferenceMesh reference;
};

// Tets A = (0,0,0) (0,1,0) (0,0,1) (1,0,0) and B, its mirror in x = 0, sharing the face x = 0;
// scalar x + 2 y + 3 z.
std::unique_ptr<TwoTets> twoTets() {
  auto t = std::make_unique<TwoTets>();
  t->mesh.positions = {{0, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}, {-1, 0, 0}};
  t->mesh.tets = {{0, 1, 2, 3}, {0, 2, 1, 4}};
  t->reference.mesh = &t->mesh;
  for (const glm::vec3& p : t->mesh.positions) {
    t->reference.positions.emplace_back(p);
    t->reference.scalars.push_back(p.x + 2.0 * p.y + 3.0 * p.z);
  }
  return t;
}

TEST(ReferenceChords, ChordThroughATetByHand) {
  const auto t = twoTets();
  // Along +z through (0.2, 0.1): enters z = 0 at t = 1, leaves x + y + z = 1 at z = 0.7.
  CellChord c{};
  ASSERT_TRUE(cellChord(t->reference, 0, Ray{{0.2, 0.1, -1.0}, {0, 0, 1}}, 0.0, c));
  EXPECT_DOUBLE_EQ(c.t0, 1.0);
  EXPECT_NEAR(c.t1, 1.7, 1e-15);
  EXPECT_NEAR(c.s0, 0.4, 1e-15);
  EXPECT_NEAR(c.s1, 0.4 + 2.1, 1e-14);
  EXPECT_FALSE(cellChord(t->reference, 1, Ray{{0.2, 0.1, -1.0}, {0, 0, 1}}, 0.0, c));
  // The start depth clips the chord: from t = 1.5 on.
  ASSERT_TRUE(cellChord(t->reference, 0, Ray{{0.2, 0.1, -1.0}, {0, 0, 1}}, 1.5, c));
  EXPECT_DOUBLE_EQ(c.t0, 1.5);
  EXPECT_NEAR(c.s0, 0.4 + 1.5, 1e-14);
}

TEST(ReferenceChords, ARayInTheSharedFaceCountsInExactlyOneTet) {
  const auto t = twoTets();
  // In the plane x = 0, inside the shared face from z = 0 to z = 0.8 (y + z <= 1).
  const Ray inFace{{0.0, 0.2, -1.0}, {0, 0, 1}};
  CellChord a{}, b{};
  const bool inA = cellChord(t->reference, 0, inFace, 0.0, a);
  const bool inB = cellChord(t->reference, 1, inFace, 0.0, b);
  EXPECT_NE(inA, inB);
  // A's inward normal on x = 0 is +x: lexicographically positive, so A owns the face.
  ASSERT_TRUE(inA);
  EXPECT_DOUBLE_EQ(a.t0, 1.0);
  EXPECT_NEAR(a.t1, 1.8, 1e-15);
  // Crossing the shared face obliquely: the two chords meet at the same depth.
  const Ray across{{-0.5, 0.2, 0.1}, {1.0, 0.0, 0.05}};
  ASSERT_TRUE(cellChord(t->reference, 0, across, 0.0, a));
  ASSERT_TRUE(cellChord(t->reference, 1, across, 0.0, b));
  EXPECT_EQ(b.t1, a.t0);
  EXPECT_DOUBLE_EQ(a.t0, 0.5);
}

TEST(ReferenceChords, FlatTetsAndNonFiniteScalarsAreNoMedium) {
  auto t = twoTets();
  CellChord c{};
  t->reference.scalars[3] = std::nan("");
  EXPECT_FALSE(cellChord(t->reference, 0, Ray{{0.2, 0.1, -1.0}, {0, 0, 1}}, 0.0, c));
  t = twoTets();
  t->reference.positions[3] = {0.0, 0.5, 0.5};  // A is flat in x = 0
  EXPECT_FALSE(cellChord(t->reference, 0, Ray{{0.0, 0.2, -1.0}, {0, 0, 1}}, 0.0, c));
}

TEST(ReferencePieces, OverlappingMediaAddTheirExtinctionAndEmission) {
  // Two media over the same depths [1, 3] (world length 2): tau 0.4 color red, tau 0.9 blue.
  std::vector<MediumPiece> pieces = {{1.0, 3.0, 0.4, 0.4, {1, 0, 0}, {1, 0, 0}},
                                     {1.0, 3.0, 0.9, 0.9, {0, 0, 1}, {0, 0, 1}}};
  TraceScratch scratch;
  const glm::dvec4 p = integratePieces(pieces, 1.0, scratch);
  const double alpha = 1.0 - std::exp(-1.3 * 2.0);
  EXPECT_NEAR(p.a, alpha, 1e-14);
  EXPECT_NEAR(p.r, 0.4 / 1.3 * alpha, 1e-14);
  EXPECT_NEAR(p.b, 0.9 / 1.3 * alpha, 1e-14);
  // Half overlapping: [0, 2] red and [1, 3] blue, depth 2 world units per t.
  pieces = {{0.0, 2.0, 0.4, 0.4, {1, 0, 0}, {1, 0, 0}}, {1.0, 3.0, 0.9, 0.9, {0, 0, 1}, {0, 0, 1}}};
  const glm::dvec4 q = integratePieces(pieces, 2.0, scratch);
  const double t1 = std::exp(-0.8), t2 = std::exp(-1.3 * 2), t3 = std::exp(-1.8);
  EXPECT_NEAR(q.a, 1.0 - t1 * t2 * t3, 1e-14);
  EXPECT_NEAR(q.r, (1 - t1) + t1 * 0.4 / 1.3 * (1 - t2), 1e-14);
  EXPECT_NEAR(q.b, t1 * 0.9 / 1.3 * (1 - t2) + t1 * t2 * (1 - t3), 1e-14);
}

TEST(ReferencePieces, ChordsSplitAtEveryBreakpointInside) {
  const TransferFunction tf({{0.0, {0, 0, 0}}, {1.0, {1, 1, 1}}}, {{0.25, 0.0}, {0.5, 2.0}}, 1.0,
                            "test");
  const ReferenceTransfer t(tf);
  std::vector<MediumPiece> pieces;
  // Falling from 1.2 to -0.2 over t in [2, 4]: breakpoints 1.0, 0.5, 0.25, 0.0 inside; the piece
  // below 0.25 is transparent and left out.
  appendPieces(t, CellChord{2.0, 4.0, 1.2, -0.2}, pieces);
  ASSERT_EQ(pieces.size(), 3u);
  EXPECT_DOUBLE_EQ(pieces[0].t0, 2.0);
  EXPECT_NEAR(pieces[0].t1, 2.0 + 0.2 / 0.7, 1e-15);
  EXPECT_NEAR(pieces[1].t1, 2.0 + 0.7 / 0.7, 1e-15);
  EXPECT_NEAR(pieces[2].t1, 2.0 + 0.95 / 0.7, 1e-15);
  EXPECT_DOUBLE_EQ(pieces[2].tau1, 0.0);
  EXPECT_DOUBLE_EQ(pieces[1].tau0, 2.0);
  EXPECT_DOUBLE_EQ(pieces[0].color1.r, 1.0);
}

}  // namespace
}  // namespace vf::detail
