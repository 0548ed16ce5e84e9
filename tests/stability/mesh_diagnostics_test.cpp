// Mesh diagnostics: every defect built in code with its count computed, the
// `volflow info` report of them, and the real SPX file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <string>
#include <utility>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "engine/mesh.h"
#include "engine/mesh_quality.h"
#include "engine/threads.h"
#include "tests/stability/stability_support.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

using stability::merge;

// Areas and volumes here are sums of a few hundred double products of float coordinates that are
// exact binary fractions: rounding stays far below 1e-9.
constexpr double kExact = 1e-9;

// Fewer lattice rays than `volflow info` casts (2^18): the tolerances follow the spacing, and a
// tet soup, whose every face is crossed, stays fast under the sanitizers.
MeshQuality analyze(const TetMesh& mesh) {
  MeshQualityOptions options;
  options.overlapRays = 1 << 14;
  return analyzeMeshQuality(mesh, buildTopology(mesh), options);
}

// The lattice samples the projected footprint at ray centres: only rays within one spacing of the
// footprint's outline can be misjudged, so the error is at most perimeter * spacing * the longest
// chord of the overlap.
double latticeTolerance(const MeshQuality& q, double perimeter, double chord) {
  return perimeter * q.latticeSpacing * chord;
}

// [0, 2]^3 in 4^3 cubes (side 0.5): radius ratios 0.72 to 1, no defect.
TetMesh cleanGrid(int tetsPerCube) {
  return makeBoxMesh({0, 0, 0}, {2, 2, 2}, {4, 4, 4}, tetsPerCube, 0.5, {0.1, 0.2, 0.3});
}

int32_t addVertex(TetMesh& mesh, glm::vec3 p) {
  mesh.positions.push_back(p);
  mesh.fields[0].values.push_back(0.5f);
  return static_cast<int32_t>(mesh.positions.size() - 1);
}

TEST(MeshDiagnostics, CleanGridReportsNothing) {
  for (int tetsPerCube : {5, 6}) {
    const TetMesh mesh = cleanGrid(tetsPerCube);
    const MeshQuality q = analyze(mesh);
    SCOPED_TRACE(tetsPerCube);
    EXPECT_EQ(q.positiveTets + q.negativeTets, mesh.tetCount());
    EXPECT_EQ(q.degenerateTets, 0u);
    EXPECT_EQ(q.zeroVolumeTets, 0u);
    EXPECT_EQ(q.repeatedIndexTets, 0u);
    EXPECT_EQ(q.sliverTets, 0u);
    // The Kuhn and corner tets of the cube splits have radius ratios 0.717 and 0.732.
    EXPECT_GT(q.minRadiusRatio, 0.7);
    EXPECT_EQ(q.duplicatedVertices, 0u);
    EXPECT_EQ(q.unusedVertices, 0u);
    EXPECT_EQ(q.nonManifoldFaces, 0u);
    EXPECT_EQ(q.foldedFaces, 0u);
    EXPECT_EQ(q.nonConformingFaces, 0u);
    EXPECT_EQ(q.nonConformingArea, 0.0);
    // Neighbouring chords meet at depths computed from the same face: no overlap at all.
    EXPECT_EQ(q.overlapVolume, 0.0);
    EXPECT_NEAR(q.sumAbsVolume, 8.0, kExact);
    // The whole box's outline (perimeter 8) times its chord 2.
    EXPECT_NEAR(q.latticeVolume, 8.0, latticeTolerance(q, 8.0, 2.0));
    EXPECT_GT(q.latticeRays, 10000u);
  }
}

TEST(MeshDiagnostics, RadiusRatioOfKnownTets) {
  // A regular tet (ratio 1) and the unit cube's corner tet: r = 3V / A with V = 1/6 and
  // A = 3/2 + sqrt(3)/2, R = sqrt(3)/2 (the cube's circumsphere), ratio 3 r / R.
  TetMesh regular;
  regular.fields.push_back({"s", {}});
  for (glm::vec3 p :
       {glm::vec3(1, 1, 1), glm::vec3(1, -1, -1), glm::vec3(-1, 1, -1), glm::vec3(-1, -1, 1)})
    addVertex(regular, p);
  regular.tets.push_back({0, 1, 2, 3});
  EXPECT_NEAR(analyze(regular).minRadiusRatio, 1.0, kExact);

  TetMesh corner = regular;
  corner.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const double r = 3.0 * (1.0 / 6.0) / (1.5 + std::sqrt(3.0) / 2.0);
  EXPECT_NEAR(analyze(corner).minRadiusRatio, 3.0 * r / (std::sqrt(3.0) / 2.0), kExact);
}

TEST(MeshDiagnostics, SliversAreCounted) {
  // The classic sliver: a unit square's four corners, two of them raised by eps. Its volume is
  // eps/3 (well above zero-volume) but its radius ratio is O(eps).
  TetMesh mesh = cleanGrid(5);
  float y = 0.0f;
  for (float eps : {1e-2f, 1e-4f}) {
    const int32_t a = addVertex(mesh, {3, y, 0}), b = addVertex(mesh, {4, y + 1, 0}),
                  c = addVertex(mesh, {4, y, eps}), d = addVertex(mesh, {3, y + 1, eps});
    mesh.tets.push_back({a, b, c, d});
    y += 1.0f;
  }
  const MeshQuality q = analyze(mesh);
  EXPECT_EQ(q.sliverTets, 2u);
  EXPECT_EQ(q.zeroVolumeTets, 0u);
  EXPECT_LT(q.minRadiusRatio, 1e-3);
  EXPECT_EQ(q.overlapVolume, 0.0);
}

TEST(MeshDiagnostics, FlatTetsRepeatedIndicesAndUnusedVertices) {
  // Three flat tets (four coplanar vertices, volume exactly 0), one tet with a repeated index,
  // two vertices no tet uses, and a tiny but well-shaped tet that is not zero-volume
  // (edge 4e-3, against S = 6: volume 5e-11 S^3, above 1e-12 S^3).
  TetMesh mesh = cleanGrid(5);
  for (float z : {3.0f, 3.5f, 4.0f}) {
    const int32_t a = addVertex(mesh, {0.1f, 0.2f, z}), b = addVertex(mesh, {0.9f, 0.1f, z}),
                  c = addVertex(mesh, {0.3f, 0.8f, z}), d = addVertex(mesh, {0.4f, 0.4f, z});
    mesh.tets.push_back({a, b, c, d});
  }
  mesh.tets.push_back({0, 0, 1, 5});
  addVertex(mesh, {5, 5, 5});
  addVertex(mesh, {6, 5, 5});
  const float s = 4e-3f;
  const int32_t t0 = addVertex(mesh, {1.1f, 1.1f, 3}), t1 = addVertex(mesh, {1.1f + s, 1.1f, 3}),
                t2 = addVertex(mesh, {1.1f, 1.1f + s, 3}),
                t3 = addVertex(mesh, {1.1f, 1.1f, 3 + s});
  mesh.tets.push_back({t0, t1, t2, t3});
  const MeshQuality q = analyze(mesh);
  EXPECT_EQ(q.zeroVolumeTets, 4u);
  EXPECT_EQ(q.repeatedIndexTets, 1u);
  EXPECT_EQ(q.degenerateTets, 4u);
  EXPECT_EQ(q.unusedVertices, 2u);
  EXPECT_EQ(q.sliverTets, 0u);
  EXPECT_EQ(q.duplicatedVertices, 0u);
  // The flat tets' coplanar faces face each other but belong to no reliable cell.
  EXPECT_EQ(q.nonConformingFaces, 0u);
  EXPECT_EQ(q.overlapVolume, 0.0);
}

TEST(MeshDiagnostics, InvertedTetsAreCountedButNotFolded) {
  // Swapping two indices flips a tet's orientation, not its geometry: the counts move, nothing
  // overlaps.
  TetMesh mesh = cleanGrid(6);
  const MeshQuality before = analyze(mesh);
  std::size_t flipped = 0, wasPositive = 0;
  for (std::size_t t = 0; t < mesh.tets.size(); t += 3) {
    wasPositive += signedVolume(mesh, mesh.tets[t]) > 0.0;
    std::swap(mesh.tets[t][0], mesh.tets[t][1]);
    ++flipped;
  }
  const MeshQuality q = analyze(mesh);
  EXPECT_EQ(q.positiveTets, before.positiveTets - wasPositive + (flipped - wasPositive));
  EXPECT_EQ(q.negativeTets, before.negativeTets + wasPositive - (flipped - wasPositive));
  EXPECT_EQ(q.foldedFaces, 0u);
  EXPECT_EQ(q.nonConformingFaces, 0u);
  EXPECT_EQ(q.overlapVolume, 0.0);
  EXPECT_NEAR(q.sumAbsVolume, before.sumAbsVolume, kExact);
}

TEST(MeshDiagnostics, TetSoupReportsDuplicatedVerticesAndInnerBoundaryFaces) {
  // Every tet with its own copies of its vertices: each vertex of the grid is duplicated once per
  // extra tet using it, and every interior face of the grid becomes two coincident boundary faces
  // facing each other.
  const TetMesh grid = cleanGrid(5);
  const MeshTopology gridTopo = buildTopology(grid);
  TetMesh soup;
  soup.fields.push_back({"s", {}});
  for (const Tet& t : grid.tets) {
    Tet own;
    for (int k = 0; k < 4; ++k) own[k] = addVertex(soup, grid.positions[t[k]]);
    soup.tets.push_back(own);
  }
  double interiorArea = 0.0;
  for (std::size_t f = 0; f < gridTopo.faces.size(); ++f) {
    if (gridTopo.isBoundary(static_cast<int32_t>(f))) continue;
    const auto& v = gridTopo.faces[f];
    const glm::dvec3 a(grid.positions[v[0]]), b(grid.positions[v[1]]), c(grid.positions[v[2]]);
    interiorArea += 0.5 * glm::length(glm::cross(b - a, c - a));
  }
  const MeshQuality q = analyze(soup);
  EXPECT_EQ(q.duplicatedVertices, soup.vertexCount() - grid.vertexCount());
  const std::size_t interiorFaces = gridTopo.faces.size() - gridTopo.boundaryFaceCount;
  EXPECT_EQ(q.nonConformingFaces, 2 * interiorFaces);
  EXPECT_NEAR(q.nonConformingArea, interiorArea, kExact);
  EXPECT_EQ(q.overlapVolume, 0.0);
  EXPECT_EQ(q.foldedFaces, 0u);
}

TEST(MeshDiagnostics, TJunctionsReportTheNonConformingFaces) {
  // The front half of a slab in 4x4 cubes, the back half in 3x3: at z = 0, 4*4*2 triangles face
  // 3*3*2 others over the 2x2 interface, and only the four corner vertices coincide.
  const TetMesh front = makeBoxMesh({-1, -1, 0}, {1, 1, 0.5}, {4, 4, 1}, 5, 0.5, glm::dvec3(0.0));
  const TetMesh back = makeBoxMesh({-1, -1, -0.5}, {1, 1, 0}, {3, 3, 1}, 6, 0.5, glm::dvec3(0.0));
  const MeshQuality q = analyze(merge(front, back));
  EXPECT_EQ(q.nonConformingFaces, 4u * 4 * 2 + 3 * 3 * 2);
  EXPECT_NEAR(q.nonConformingArea, 4.0, kExact);
  EXPECT_EQ(q.duplicatedVertices, 4u);
  EXPECT_EQ(q.overlapVolume, 0.0);
  EXPECT_EQ(q.nonManifoldFaces, 0u);
}

TEST(MeshDiagnostics, TiltedTJunctionsSurviveFloatRounding) {
  // The same slab turned about a skew axis and moved off the origin: the interface is no longer a
  // float plane, its vertices are off it by up to half an ulp, and both sides' faces are still
  // found and overlap by the same area. The overlap the rounding creates stays below the
  // reported tolerance.
  TetMesh mesh = merge(makeBoxMesh({-1, -1, 0}, {1, 1, 0.5}, {4, 4, 1}, 5, 0.5, glm::dvec3(0.0)),
                       makeBoxMesh({-1, -1, -0.5}, {1, 1, 0}, {3, 3, 1}, 6, 0.5, glm::dvec3(0.0)));
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1, 2, 3));
  const double angle = 0.7;
  for (auto& p : mesh.positions) {
    const glm::dvec3 v(p);
    // Rodrigues' rotation.
    const glm::dvec3 r = v * std::cos(angle) + glm::cross(axis, v) * std::sin(angle) +
                         axis * glm::dot(axis, v) * (1.0 - std::cos(angle));
    p = glm::vec3(r + glm::dvec3(3.0, -2.0, 5.0));
  }
  const MeshQuality q = analyze(mesh);
  EXPECT_EQ(q.nonConformingFaces, 4u * 4 * 2 + 3 * 3 * 2);
  // Float positions move each face by ~1e-7 of its size: the area is 4 within 6e-7, and the
  // overlap the two sides' rounding creates (1.9e-7) is far below the reported tolerance (3e-5:
  // the plane tolerance times the interface area, plus 1e-9 of the volume).
  EXPECT_NEAR(q.nonConformingArea, 4.0, 6e-7);
  EXPECT_LE(q.overlapVolume, 2e-7);
  EXPECT_NEAR(q.overlapTolerance, 3e-5, 0.5e-5);
  EXPECT_LE(q.overlapVolume, q.overlapTolerance);
  EXPECT_EQ(q.foldedFaces, 0u);
}

TEST(MeshDiagnostics, TwoOverlappingBoxesReportTheOverlapVolume) {
  // [0, 2]^3 and [1, 3]^3 in unit cubes: they share the unit cube [1, 2]^3 (chord 1 through its
  // square footprint of perimeter 4), and the 8 vertices of {1, 2}^3.
  const TetMesh a = makeBoxMesh({0, 0, 0}, {2, 2, 2}, {2, 2, 2}, 5, 0.5, glm::dvec3(0.0));
  const TetMesh b = makeBoxMesh({1, 1, 1}, {3, 3, 3}, {2, 2, 2}, 6, 0.5, glm::dvec3(0.0));
  const MeshQuality q = analyze(merge(a, b));
  EXPECT_NEAR(q.overlapVolume, 1.0, latticeTolerance(q, 4.0, 1.0));
  EXPECT_NEAR(q.sumAbsVolume, 16.0, kExact);
  EXPECT_EQ(q.duplicatedVertices, 8u);
  EXPECT_EQ(q.nonConformingFaces, 0u);
  EXPECT_EQ(q.foldedFaces, 0u);
}

// The base triangle (0,0,0), (1,0,0), (0,1,0) under the apex (0,0,1), and a second tet on the
// same base with its apex (0.2, 0.2, 0.5) inside the first: it lies wholly inside it, so the
// overlap is its volume, 0.5 * 0.5 / 3 = 1/12, over the base's footprint (perimeter 2 + sqrt 2,
// chord at most 0.5).
TetMesh baseAndApexes(std::initializer_list<glm::vec3> apexes) {
  TetMesh mesh;
  mesh.fields.push_back({"s", {}});
  for (glm::vec3 p : {glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(0, 1, 0)})
    addVertex(mesh, p);
  for (glm::vec3 apex : apexes) mesh.tets.push_back({0, 1, 2, addVertex(mesh, apex)});
  return mesh;
}
const double kInnerTetVolume = 1.0 / 12.0;
const double kBasePerimeter = 2.0 + std::sqrt(2.0);

TEST(MeshDiagnostics, FoldedFaceIsAnOverlap) {
  const MeshQuality q = analyze(baseAndApexes({{0, 0, 1}, {0.2f, 0.2f, 0.5f}}));
  EXPECT_EQ(q.foldedFaces, 1u);
  EXPECT_EQ(q.nonManifoldFaces, 0u);
  EXPECT_NEAR(q.overlapVolume, kInnerTetVolume, latticeTolerance(q, kBasePerimeter, 0.5));
}

TEST(MeshDiagnostics, NonManifoldFace) {
  // The base shared by three tets: one below, and the two of the fold above.
  const MeshQuality q = analyze(baseAndApexes({{0, 0, 1}, {0, 0, -1}, {0.2f, 0.2f, 0.5f}}));
  EXPECT_EQ(q.nonManifoldFaces, 1u);
  EXPECT_NEAR(q.overlapVolume, kInnerTetVolume, latticeTolerance(q, kBasePerimeter, 0.5));
  EXPECT_EQ(q.nonConformingFaces, 0u);
}

TEST(MeshDiagnostics, ResultDoesNotDependOnVertexOrTetOrder) {
  // Reversing the tets and renumbering the vertices describes the same mesh.
  const TetMesh front = makeBoxMesh({-1, -1, 0}, {1, 1, 0.5}, {4, 4, 1}, 5, 0.5, glm::dvec3(0.0));
  const TetMesh back = makeBoxMesh({-1, -1, -0.5}, {1, 1, 0}, {3, 3, 1}, 6, 0.5, glm::dvec3(0.0));
  const TetMesh mesh = merge(front, back);
  TetMesh shuffled = mesh;
  const auto n = static_cast<int32_t>(mesh.vertexCount());
  for (int32_t v = 0; v < n; ++v) shuffled.positions[n - 1 - v] = mesh.positions[v];
  shuffled.tets.assign(mesh.tets.rbegin(), mesh.tets.rend());
  for (Tet& t : shuffled.tets) {
    for (int32_t& v : t) v = n - 1 - v;
  }
  const MeshQuality a = analyze(mesh), b = analyze(shuffled);
  EXPECT_EQ(a.nonConformingFaces, b.nonConformingFaces);
  EXPECT_NEAR(a.nonConformingArea, b.nonConformingArea, kExact);
  EXPECT_EQ(a.duplicatedVertices, b.duplicatedVertices);
  EXPECT_EQ(a.overlapVolume, b.overlapVolume);
  EXPECT_NEAR(a.latticeVolume, b.latticeVolume, kExact);
}

TEST(MeshDiagnostics, ResultDoesNotDependOnTheThreadCount) {
  // Every sum is a fixed-split reduction or ordered by the data: bit-identical results.
  TetMesh mesh =
      merge(makeBoxMesh({-1, -1, 0}, {1, 1, 0.5}, {8, 8, 2}, 5, 0.5, glm::dvec3(0.0)),
            makeBoxMesh({-0.5, -0.5, -0.5}, {1.5, 1.5, 0.25}, {7, 7, 3}, 6, 0.5, glm::dvec3(0.0)));
  MeshQuality q[2];
  for (int threads : {1, 2}) {
    const ThreadLimit limit(threads);
    q[threads - 1] = analyze(mesh);
  }
  EXPECT_EQ(q[0].sumAbsVolume, q[1].sumAbsVolume);
  EXPECT_EQ(q[0].minRadiusRatio, q[1].minRadiusRatio);
  EXPECT_EQ(q[0].duplicatedVertices, q[1].duplicatedVertices);
  EXPECT_EQ(q[0].nonConformingFaces, q[1].nonConformingFaces);
  EXPECT_EQ(q[0].nonConformingArea, q[1].nonConformingArea);
  EXPECT_EQ(q[0].overlapVolume, q[1].overlapVolume);
  EXPECT_EQ(q[0].latticeVolume, q[1].latticeVolume);
  EXPECT_GT(q[0].overlapVolume, 0.0);
}

TEST(MeshDiagnostics, NonFiniteCoordinatesAreLeftOutOfTheGeometricTests) {
  // A NaN and an infinite vertex: their tets have no shape to judge, the rest is still analysed
  // (and nothing converts a NaN to an integer, which UBSan would report).
  TetMesh mesh = cleanGrid(5);
  const int32_t nan = addVertex(mesh, {std::nanf(""), 0, 0});
  const int32_t inf = addVertex(mesh, {0, std::numeric_limits<float>::infinity(), 0});
  mesh.tets.push_back({0, 1, 5, nan});
  mesh.tets.push_back({0, 1, 5, inf});
  const MeshQuality q = analyze(mesh);
  EXPECT_EQ(q.positiveTets + q.negativeTets + q.degenerateTets, mesh.tetCount());
  EXPECT_EQ(q.nonConformingFaces, 0u);
  EXPECT_EQ(q.foldedFaces, 0u);
  EXPECT_EQ(q.overlapVolume, 0.0);
  EXPECT_NEAR(q.latticeVolume, 8.0, latticeTolerance(q, 8.0, 2.0));
}

std::string quoted(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

TEST(MeshDiagnostics, VolflowInfoNamesTheDefects) {
  // The T-junction slab, plus a tet with a repeated index and a copy of the fold above, written
  // as .off: the text names every defect, the JSON carries the library's counts.
  TetMesh mesh = merge(makeBoxMesh({-1, -1, 0}, {1, 1, 0.5}, {4, 4, 1}, 5, 0.5, glm::dvec3(0.0)),
                       makeBoxMesh({-1, -1, -0.5}, {1, 1, 0}, {3, 3, 1}, 6, 0.5, glm::dvec3(0.0)));
  mesh.tets.push_back({0, 0, 1, 2});
  TetMesh fold = baseAndApexes({{0, 0, 1}, {0.2f, 0.2f, 0.5f}});
  for (auto& p : fold.positions) p += glm::vec3(3, 0, 0);
  mesh = merge(mesh, fold);
  const auto dir = test::scratchDir("info");
  writeOffMesh(mesh, dir / "defects.off");
  const TetMesh written = readOffMesh(dir / "defects.off");
  const MeshQuality q = analyzeMeshQuality(written, buildTopology(written));

  const auto text = test::runVolflow("info " + quoted(dir / "defects.off"));
  ASSERT_EQ(text.exitCode, 0) << text.output;
  const auto line = text.output.find("defects: ");
  ASSERT_NE(line, std::string::npos) << text.output;
  const std::string defects = text.output.substr(line, text.output.find('\n', line) - line);
  for (const char* name : {"zero-volume tets", "repeated vertex indices", "duplicated vertices",
                           "non-conforming faces", "folded faces", "overlapping cells"}) {
    EXPECT_NE(defects.find(name), std::string::npos) << name << "\n" << text.output;
  }
  EXPECT_NE(text.output.find("non-conforming faces: " + std::to_string(q.nonConformingFaces)),
            std::string::npos)
      << text.output;

  const auto json = test::runVolflow("info --json " + quoted(dir / "defects.off"));
  ASSERT_EQ(json.exitCode, 0) << json.output;
  const auto j = nlohmann::json::parse(json.output)["quality"];
  EXPECT_EQ(j["zero_volume_tets"], q.zeroVolumeTets);
  EXPECT_EQ(j["repeated_index_tets"], 1u);
  EXPECT_EQ(j["non_conforming_faces"], q.nonConformingFaces);
  EXPECT_EQ(j["folded_faces"], 1u);
  EXPECT_EQ(j["duplicated_vertices"], q.duplicatedVertices);
  EXPECT_DOUBLE_EQ(j["overlap_volume"].get<double>(), q.overlapVolume);
  EXPECT_GT(q.overlapVolume, 0.0);
}

TEST(MeshDiagnostics, RealSpx) {
  VF_REAL_DATA_OR_SKIP(path, "spx/spx.off");
  const TetMesh mesh = readOffMesh(path);
  const MeshQuality q = analyze(mesh);
  // Verified independently (../shared/data/real/spx/SOURCE.md): mixed orientation, no
  // degenerate tet, a conforming manifold mesh, every vertex used.
  EXPECT_EQ(q.positiveTets, 12u);
  EXPECT_EQ(q.negativeTets, 12924u);
  EXPECT_EQ(q.degenerateTets, 0u);
  EXPECT_EQ(q.nonManifoldFaces, 0u);
  EXPECT_EQ(q.unusedVertices, 0u);
  EXPECT_NEAR(q.sumAbsVolume, 118.3818, 1e-4);
  // Measured by volflow info (tests/stability/README.md "Mesh diagnostics").
  EXPECT_EQ(q.zeroVolumeTets, 0u);
  EXPECT_EQ(q.sliverTets, 32u);
  EXPECT_NEAR(q.minRadiusRatio, 1.84e-4, 0.01e-4);
  EXPECT_EQ(q.duplicatedVertices, 0u);
  EXPECT_EQ(q.foldedFaces, 0u);
  EXPECT_EQ(q.nonConformingFaces, 0u);
  EXPECT_EQ(q.overlapVolume, 0.0);
  EXPECT_NEAR(q.latticeVolume, 118.3899, 1e-4);
  std::cout << std::setprecision(8) << "SPX: zero-volume " << q.zeroVolumeTets << ", slivers "
            << q.sliverTets << " (min radius ratio " << q.minRadiusRatio
            << "), duplicated vertices " << q.duplicatedVertices << ", folded faces "
            << q.foldedFaces << ", non-conforming faces " << q.nonConformingFaces << " (area "
            << q.nonConformingArea << "), overlap volume " << q.overlapVolume << " (lattice volume "
            << q.latticeVolume << " of " << q.sumAbsVolume << ")\n";
  for (const auto& [key, value] : {std::pair<const char*, double>{"zero_volume", q.zeroVolumeTets},
                                   {"slivers", q.sliverTets},
                                   {"min_radius_ratio", q.minRadiusRatio},
                                   {"duplicated_vertices", q.duplicatedVertices},
                                   {"folded_faces", q.foldedFaces},
                                   {"non_conforming_faces", q.nonConformingFaces},
                                   {"overlap_volume", q.overlapVolume}})
    RecordProperty(key, std::to_string(value));
}

TEST(MeshDiagnostics, RealBluntFin) {
  // The PLOT3D Blunt Fin split into tets: its boundary-layer cells are slivers, some flat; it is
  // conforming and nothing overlaps.
  VF_REAL_DATA_OR_SKIP(xyz, "bluntfin/bluntfinxyz.bin");
  VF_REAL_DATA_OR_SKIP(solution, "bluntfin/bluntfinq.bin");
  const MeshQuality q = analyze(readPlot3dMesh(xyz, solution, ""));
  std::cout << "Blunt Fin: tets " << q.positiveTets + q.negativeTets + q.degenerateTets
            << ", zero-volume " << q.zeroVolumeTets << " (degenerate " << q.degenerateTets
            << "), duplicated vertices " << q.duplicatedVertices << ", slivers " << q.sliverTets
            << " (min radius ratio " << q.minRadiusRatio << "), non-conforming "
            << q.nonConformingFaces << ", overlap " << q.overlapVolume << "\n";
  EXPECT_EQ(q.positiveTets + q.negativeTets + q.degenerateTets, 187395u);
  EXPECT_EQ(q.zeroVolumeTets, 151u);
  EXPECT_EQ(q.degenerateTets, 77u);
  EXPECT_EQ(q.duplicatedVertices, 39u);
  EXPECT_EQ(q.sliverTets, 75430u);
  EXPECT_NEAR(q.minRadiusRatio, 5e-4, 0.5e-4);
  EXPECT_EQ(q.nonConformingFaces, 0u);
  EXPECT_EQ(q.foldedFaces, 0u);
  EXPECT_EQ(q.nonManifoldFaces, 0u);
  EXPECT_LE(q.overlapVolume, q.overlapTolerance);
}

TEST(MeshDiagnostics, RealLoxPostHasAnInnerSeam) {
  // Conforming by topology (../shared/data/real/lox_post_tets_vtk/SOURCE.md: every face in at
  // most two tets), but 88 of its points repeat others and 280 of its boundary faces lie inside:
  // 140 facing 140, as an 8 x 11 sheet of grid points cut open and doubled (2 * 7 * 10 triangles)
  // would give. The two sides only touch.
  VF_REAL_DATA_OR_SKIP(path, "lox_post_tets_vtk/post.vtk");
  const MeshQuality q = analyze(readMesh(path));
  EXPECT_EQ(q.positiveTets, 8750u);
  EXPECT_EQ(q.nonManifoldFaces, 0u);
  EXPECT_EQ(q.duplicatedVertices, 88u);
  EXPECT_EQ(q.nonConformingFaces, 280u);
  EXPECT_LE(q.overlapVolume, q.overlapTolerance);
  EXPECT_EQ(q.foldedFaces, 0u);
}

}  // namespace
}  // namespace vf
