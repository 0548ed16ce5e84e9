#include "engine/embree.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "engine/mesh.h"
#include "passes/raycast/raycast_passes.h"

namespace vf {
namespace {

// Hits are found in float: t carries float rounding (2^-24 relative, t of order 5 here) and a
// face met within rounding of its edge may or may not be reported. Margins for "surely hit" and
// "surely not hit" are in barycentric units of a unit-cube face, far above that rounding.
constexpr double kSureMargin = 1e-4;
constexpr double kLengthTolerance = 1e-5;

struct Box {
  TetMesh mesh;
  MeshTopology topology;
};

Box makeBox(int tetsPerCube) {
  Box box;
  box.mesh = makeBoxMesh({0, 0, 0}, {2, 2, 2}, {2, 2, 2}, tetsPerCube, 0.0, {0, 0, 0});
  box.topology = buildTopology(box.mesh);
  return box;
}

// Exact (double) intersection of the ray with a face: t and the smallest barycentric coordinate
// (negative outside the triangle); nullopt when the ray is parallel to the face's plane.
std::optional<std::pair<double, double>> exactFaceHit(const TetMesh& mesh, const TriFace& face,
                                                      glm::dvec3 o, glm::dvec3 d) {
  const glm::dvec3 p0 = mesh.positions[face[0]];
  const glm::dvec3 e1 = glm::dvec3(mesh.positions[face[1]]) - p0;
  const glm::dvec3 e2 = glm::dvec3(mesh.positions[face[2]]) - p0;
  const glm::dvec3 q = glm::cross(d, e2);
  const double det = glm::dot(e1, q);
  if (std::abs(det) < 1e-12) return std::nullopt;
  const glm::dvec3 s = o - p0;
  const double u = glm::dot(s, q) / det;
  const glm::dvec3 r = glm::cross(s, e1);
  const double v = glm::dot(d, r) / det;
  const double t = glm::dot(e2, r) / det;
  return std::make_pair(t, std::min({u, v, 1.0 - u - v}));
}

// Exact depth interval of the ray inside a tet (clipped by its four face planes), length 0 if
// the ray misses it.
double exactCellLength(const TetMesh& mesh, const Tet& tet, glm::dvec3 o, glm::dvec3 d) {
  double t0 = -std::numeric_limits<double>::infinity();
  double t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 4; ++k) {
    const glm::dvec3 a = mesh.positions[tet[(k + 1) % 4]];
    const glm::dvec3 b = mesh.positions[tet[(k + 2) % 4]];
    const glm::dvec3 c = mesh.positions[tet[(k + 3) % 4]];
    glm::dvec3 n = glm::cross(b - a, c - a);
    if (glm::dot(n, glm::dvec3(mesh.positions[tet[k]]) - a) < 0) n = -n;  // inward
    const double num = glm::dot(n, o - a);
    const double den = glm::dot(n, d);
    if (den == 0.0) {
      if (num < 0) return 0.0;
      continue;
    }
    const double t = -num / den;
    if (den > 0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
  }
  return std::max(0.0, t1 - t0);
}

struct RayCase {
  const char* name;
  glm::dvec3 through;  // a point the ray passes through exactly (float inputs are exact)
  double depthInBox;   // the ray's depth range inside the box [0, 2]^3 (direction z is 1)
};

// Directions and points are dyadic, so the float ray passes exactly through edges and vertices.
const glm::dvec3 kDirection(0.25, 0.125, 1.0);
const RayCase kCases[] = {
    {"interior vertex", {1.0, 1.0, 1.0}, 2.0}, {"interior edge midpoint", {1.0, 1.0, 0.5}, 2.0},
    {"face diagonal", {0.5, 0.5, 1.0}, 2.0},   {"cube centre", {0.5, 1.5, 0.5}, 2.0},
    {"boundary vertex", {0.0, 0.0, 1.0}, 1.0},  // enters through x = y = 0 at z = 1
};

class EmbreeBox : public ::testing::TestWithParam<int> {};

TEST_P(EmbreeBox, EachFaceCrossedOnceAndEveryCellSpanHasItsExactLength) {
  const Box box = makeBox(GetParam());
  const EmbreeDevice device;
  const EmbreeFaceScene scene(device, box.mesh, box.topology, BvhQuality::Medium);
  for (const RayCase& c : kCases) {
    SCOPED_TRACE(c.name);
    const glm::dvec3 o = c.through - 3.0 * kDirection;
    FaceRay ray{glm::vec3(o), glm::vec3(kDirection), 0.0f, 10.0f};
    std::vector<FaceHit> hits;
    scene.allHits(ray, hits);

    std::set<int32_t> reported;
    for (std::size_t i = 0; i < hits.size(); ++i) {
      EXPECT_TRUE(reported.insert(hits[i].face).second) << "face " << hits[i].face << " twice";
      if (i > 0) {
        EXPECT_LE(hits[i - 1].t, hits[i].t);
      }
    }
    for (std::size_t f = 0; f < box.topology.faces.size(); ++f) {
      const auto exact = exactFaceHit(box.mesh, box.topology.faces[f], o, kDirection);
      if (!exact) continue;
      const auto [t, margin] = *exact;
      if (margin > kSureMargin) {
        EXPECT_TRUE(reported.count(static_cast<int32_t>(f))) << "face " << f << " missed";
      }
      if (margin < -kSureMargin) {
        EXPECT_FALSE(reported.count(static_cast<int32_t>(f))) << "face " << f << " spurious";
      }
    }
    for (const FaceHit& h : hits) {
      const auto exact = exactFaceHit(box.mesh, box.topology.faces[h.face], o, kDirection);
      ASSERT_TRUE(exact);
      EXPECT_NEAR(h.t, exact->first, kLengthTolerance);
    }

    // Watertightness where it matters: every cell the ray passes through has its exact span.
    std::vector<detail::HitPoint> points;
    for (const FaceHit& h : hits) points.push_back({h.t, 0.0, box.topology.faceCells[h.face]});
    std::vector<detail::CellSpan> spans;
    detail::CellSpanIndex index;
    detail::buildCellSpans(points, index, spans);
    std::map<int32_t, double> spanLength;
    for (const auto& s : spans) {
      EXPECT_FALSE(spanLength.count(s.cell)) << "cell " << s.cell << " has two spans";
      spanLength[s.cell] = s.tBack - s.tFront;
    }
    double total = 0.0;
    for (std::size_t t = 0; t < box.mesh.tets.size(); ++t) {
      const double exact = exactCellLength(box.mesh, box.mesh.tets[t], o, kDirection);
      const auto it = spanLength.find(static_cast<int32_t>(t));
      EXPECT_NEAR(it == spanLength.end() ? 0.0 : it->second, exact, kLengthTolerance)
          << "cell " << t;
      total += exact;
    }
    EXPECT_NEAR(total, c.depthInBox, 1e-12);
  }
}

TEST_P(EmbreeBox, PacketsAndEveryBuildQualityGiveTheSingleRayHits) {
  const Box box = makeBox(GetParam());
  const EmbreeDevice device;
  const EmbreeFaceScene medium(device, box.mesh, box.topology, BvhQuality::Medium);
  std::vector<FaceRay> rays;
  for (std::size_t i = 0; i < EmbreeFaceScene::kMaxPacketRays; ++i) {
    const glm::dvec3 through(0.25 * (i % 4) + 0.5, 0.25 * (i / 4) + 0.5, 1.0);
    rays.push_back(
        FaceRay{glm::vec3(through - 3.0 * kDirection), glm::vec3(kDirection), 0.0f, 10.0f});
  }
  std::vector<std::vector<FaceHit>> expected(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) medium.allHits(rays[i], expected[i]);

  for (const BvhQuality quality : {BvhQuality::Low, BvhQuality::Medium, BvhQuality::High}) {
    const EmbreeFaceScene scene(device, box.mesh, box.topology, quality);
    EXPECT_EQ(scene.faceCount(), box.topology.faces.size());
    EXPECT_GT(scene.bytes(), 0u);
    for (const std::size_t packet : {std::size_t{3}, std::size_t{8}, std::size_t{16}}) {
      std::vector<std::vector<FaceHit>> hits(packet);
      scene.allHits(std::span<const FaceRay>(rays.data(), packet), hits);
      for (std::size_t i = 0; i < packet; ++i) {
        ASSERT_EQ(hits[i].size(), expected[i].size()) << "ray " << i << " packet " << packet;
        for (std::size_t k = 0; k < hits[i].size(); ++k) {
          EXPECT_EQ(hits[i][k].face, expected[i][k].face);
          EXPECT_EQ(hits[i][k].t, expected[i][k].t);
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(TetsPerCube, EmbreeBox, ::testing::Values(5, 6));

TEST(Embree, RayWithEmptyIntervalOrMissingTheMeshHasNoHits) {
  const Box box = makeBox(5);
  const EmbreeDevice device;
  const EmbreeFaceScene scene(device, box.mesh, box.topology, BvhQuality::Low);
  std::vector<FaceHit> hits{{1.0f, 1, 0.0f, 0.0f}};
  scene.allHits(FaceRay{{5, 5, -1}, {0, 0, 1}, 0.0f, 10.0f}, hits);
  EXPECT_TRUE(hits.empty());
  scene.allHits(FaceRay{{1, 1, -1}, {0.25f, 0.125f, 1}, 5.0f, 4.0f}, hits);
  EXPECT_TRUE(hits.empty());
}

TEST(Embree, ErrorsReportedThroughTheCallbackAreRaisedAtTheCall) {
  const EmbreeDevice device;
  EXPECT_GE(device.version(), 30000);
  try {
    (void)device.property(987654);
    FAIL() << "an unknown device property was accepted";
  } catch (const EmbreeError& e) {
    EXPECT_NE(std::string(e.what()).find("rtcGetDeviceProperty"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("invalid argument"), std::string::npos) << e.what();
  }
  // The error was consumed: the device keeps working.
  EXPECT_EQ(device.version(), device.version());
}

TEST(Embree, PacketLargerThanTheLimitIsAUsageError) {
  const Box box = makeBox(5);
  const EmbreeDevice device;
  const EmbreeFaceScene scene(device, box.mesh, box.topology, BvhQuality::Low);
  std::vector<FaceRay> rays(EmbreeFaceScene::kMaxPacketRays + 1);
  std::vector<std::vector<FaceHit>> hits(rays.size());
  EXPECT_THROW(scene.allHits(rays, hits), UsageError);
}

}  // namespace
}  // namespace vf
