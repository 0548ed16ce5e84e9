// Every mesh method on the geometric cases built to break renderers: ties, edge-on
// faces, sub-pixel and huge cells, and extreme cameras. The meshes are tetrahedralized boxes with
// a constant scalar, so every pixel is 1 - exp(-tau L) with L the ray's chord through the box.
#include <gtest/gtest.h>

#include <cmath>

#include "datasets/generators.h"
#include "tests/stability/stability_support.h"

namespace vf::stability {
namespace {

// Positions are floats placed on exact binary fractions here; methods carry depths in float
// (6e-8 relative) at depths up to ~10 units, i.e. <= 1e-6 per segment end, over <= 16 segments
// per ray, composited in float. 2e-5 keeps a wide margin while a lost or doubled cell (>= 1e-2
// of alpha in every case below) fails.
constexpr double kPixelTolerance = 2e-5;
// A pixel where the data is seen at 1e4 units (or lies at 1e4 from the origin) resolves depths
// only to the float ulp there (~1e-3 of a unit), times tau <= 1.
constexpr double kFarTolerance = 4e-3;

const glm::dvec3 kColor(0.8, 0.6, 0.3);

TransferFunction constantTf(double extinction) {
  return TransferFunction({{0.0, kColor}}, {{0.0, extinction}}, 1.0, "stability");
}

class MeshGeometry : public ::testing::TestWithParam<MeshMethod> {
 protected:
  // Renders a constant box mesh (tau = extinction per unit length) and checks every pixel off the
  // silhouettes against the chord closed form; returns the number of pixels checked.
  int expectChords(const TetMesh& mesh, const std::vector<Box>& boxes, double tau,
                   const Camera& camera, int widthPx, int heightPx, double tolerance,
                   const std::string& what) {
    const SceneData data = meshScene(mesh, constantTf(tau));
    auto rendered = tryRender(data, GetParam().options, camera, widthPx, heightPx);
    if (!rendered) {
      skipped_ = true;
      return 0;
    }
    EXPECT_EQ(nonFiniteCount(rendered->image), 0) << what;
    const View view(camera, widthPx, heightPx);
    const Comparison c = compareToChords(rendered->image, view, boxes, camera.nearDepth,
                                         [&](double l) { return constantSegment(kColor, tau, l); });
    for (const auto& p : rendered->image.pixels) {
      EXPECT_TRUE(p.a >= 0.0f && p.a <= 1.0f + 1e-6f) << what << ": alpha " << p.a;
    }
    EXPECT_LE(c.maxError, tolerance) << what << ": worst " << c.worst << " (" << c.checked
                                     << " pixels checked, " << c.silhouette << " on silhouettes)";
    return c.checked;
  }
  void skipIfNotBuilt() {
    if (skipped_) GTEST_SKIP() << GetParam().name << " is not built";
  }
  bool skipped_ = false;
};

TetMesh boxMesh(const Box& b, glm::ivec3 cells, int tetsPerCube) {
  return makeBoxMesh(b.lo, b.hi, cells, tetsPerCube, 0.5, glm::dvec3(0.0));
}

TEST_P(MeshGeometry, TiesParallelAlongAxisThroughEveryVertexColumn) {
  // Cells of 1/8 and pixel centres at odd multiples of 1/8 (8 px over [-1, 1]) or at multiples of
  // 1/4 (9 px over [-9/8, 9/8]): every ray runs exactly along a grid edge, i.e. along the
  // edge-on faces of its column; the box covers the whole view so there is no silhouette.
  const Box box{{-1.25, -1.25, -0.5}, {1.25, 1.25, 0.5}};
  for (int tetsPerCube : {5, 6}) {
    const TetMesh mesh = boxMesh(box, {20, 20, 2}, tetsPerCube);
    const Camera c8 = parallelAt({0, 0, 4}, {0, 0, 0}, 1.0);
    EXPECT_EQ(expectChords(mesh, {box}, 1.3, c8, 8, 8, kPixelTolerance, "8 px"), 64);
    const Camera c9 = parallelAt({0, 0, 4}, {0, 0, 0}, 9.0 / 8.0);
    EXPECT_EQ(expectChords(mesh, {box}, 1.3, c9, 9, 9, kPixelTolerance, "9 px"), 81);
  }
  skipIfNotBuilt();
}

TEST_P(MeshGeometry, TiesPerspectiveAlongAxisAndDiagonal) {
  // Odd image sizes put the centre ray on the focal point, here a grid vertex; the diagonal view
  // runs that ray along the main diagonals of the cubes it crosses (through their vertices).
  const Box box{{-1, -1, -1}, {1, 1, 1}};
  const TetMesh mesh = boxMesh(box, {4, 4, 4}, 5);
  int checked = expectChords(mesh, {box}, 0.7, lookAt({0, 0, 4}, {0, 0, 0}), 9, 9, kPixelTolerance,
                             "along z");
  checked += expectChords(mesh, {box}, 0.7, lookAt({3, 3, 3}, {0, 0, 0}, {0, 0, 1}), 11, 11,
                          kPixelTolerance, "diagonal");
  checked += expectChords(mesh, {box}, 0.7, lookAt({0.5, 0.5, 4}, {0.5, 0.5, 0}), 9, 9,
                          kPixelTolerance, "off-centre vertex");
  skipIfNotBuilt();
  EXPECT_GT(checked, 80);
}

TEST_P(MeshGeometry, TiesParallelAlongDiagonal) {
  const Box box{{-1, -1, -1}, {1, 1, 1}};
  const TetMesh mesh = boxMesh(box, {4, 4, 4}, 6);
  const Camera camera = parallelAt({3, 3, 3}, {0, 0, 0}, 1.5, {0, 0, 1});
  const int checked = expectChords(mesh, {box}, 0.7, camera, 13, 13, kPixelTolerance, "diagonal");
  skipIfNotBuilt();
  EXPECT_GT(checked, 30);
}

// Parallel rays in the planes of the cubes' face diagonals run along interior faces and through
// edges, and enter and leave the box through its edges. Raycast used to lose segments here
// (alpha up to 0.042 low): the float ray lies exactly in those planes, Embree reports the faces
// in them for neither side (or at a depth that is rounding noise) and puts the ends of the
// stretch along such a face on different sides (passes/raycast: kCoplanarSine,
// joinCoplanarSpans).
TEST_P(MeshGeometry, TiesParallelAlongFaceDiagonal) {
  const Box box{{-1, -1, -1}, {1, 1, 1}};
  const double s = 1.0 / std::sqrt(3.0);
  const TetMesh six = boxMesh(box, {4, 4, 4}, 6);
  expectChords(six, {box}, 0.7, parallelAt({0, 3 * s, 3 * s}, {0, 0, 0}, 1.5, {1, 0, 0}), 13, 13,
               kPixelTolerance, "face diagonal");
  // Pixel centres every h / sqrt(2) across the view (h = 0.5, the cell size), each on a
  // face-diagonal plane; the centre ray enters and leaves the box through its edges.
  const double h = 0.5;
  for (int tetsPerCube : {5, 6}) {
    const TetMesh mesh = boxMesh(box, {4, 4, 4}, tetsPerCube);
    for (const glm::dvec3& direction : {glm::dvec3(0, -1, 1), glm::dvec3(-1, 0, -1)}) {
      const glm::dvec3 up = direction.x == 0 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
      const double scale = 7 * h / (2 * std::sqrt(2.0));
      expectChords(mesh, {box}, 0.7,
                   parallelAt(3.0 * glm::normalize(direction), {0, 0, 0}, scale, up), 7, 7,
                   kPixelTolerance, std::to_string(tetsPerCube) + " tets, box-edge diagonal");
    }
  }
  skipIfNotBuilt();
}

TEST_P(MeshGeometry, SubPixelCells) {
  // 16^3 cubes over a box about 5 px wide: each cell covers ~0.3 px, most cells are hit by no ray.
  const Box box{{-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}};
  const TetMesh mesh = boxMesh(box, {16, 16, 16}, 5);
  const int checked = expectChords(mesh, {box}, 1.0, lookAt({0.013, 0.021, 4}, {0.013, 0.021, 0}),
                                   8, 8, kPixelTolerance, "perspective");
  skipIfNotBuilt();
  EXPECT_GT(checked, 8);
}

TEST_P(MeshGeometry, CellsMuchLargerThanTheScreen) {
  // One cube of side 1000 split into 5 tets, seen through a 2-unit window from inside its
  // footprint: the faces project far outside the view (1e3 x the screen).
  const Box box{{-500, -500, -500}, {500, 500, 500}};
  const TetMesh mesh = boxMesh(box, {1, 1, 1}, 5);
  expectChords(mesh, {box}, 1e-3, parallelAt({0.3, -0.2, 600}, {0.3, -0.2, 0}, 1.0), 8, 8,
               kPixelTolerance, "parallel");
  expectChords(mesh, {box}, 1e-3, lookAt({0.3, -0.2, 600}, {0.3, -0.2, 0}), 8, 8, kPixelTolerance,
               "perspective");
  skipIfNotBuilt();
}

TEST_P(MeshGeometry, CameraInsideTheMesh) {
  const Box box{{-1, -1, -1}, {1, 1, 1}};
  const TetMesh mesh = boxMesh(box, {3, 3, 3}, 5);
  Camera camera = lookAt({0.1, 0.2, 0.3}, {0.1, 0.2, -1});
  camera.viewAngleDeg = 90;
  expectChords(mesh, {box}, 0.8, camera, 12, 12, kPixelTolerance, "inside, perspective");
  Camera parallel = parallelAt({0.1, 0.2, 0.3}, {0.1, 0.2, -1}, 0.5);
  expectChords(mesh, {box}, 0.8, parallel, 12, 12, kPixelTolerance, "inside, parallel");
  skipIfNotBuilt();
}

TEST_P(MeshGeometry, CameraOnABoundaryFaceAndOnAnInnerFace) {
  const Box box{{-1, -1, -1}, {1, 1, 1}};
  const TetMesh mesh = boxMesh(box, {2, 2, 2}, 6);
  Camera onFace = lookAt({0.3, 0.2, 1.0}, {0.3, 0.2, 0});
  onFace.viewAngleDeg = 60;
  expectChords(mesh, {box}, 0.8, onFace, 10, 10, kPixelTolerance, "on the front face");
  Camera onInnerFace = lookAt({0.3, 0.2, 0}, {0.3, 0.2, -1});
  onInnerFace.viewAngleDeg = 60;
  expectChords(mesh, {box}, 0.8, onInnerFace, 10, 10, kPixelTolerance, "on an inner face");
  skipIfNotBuilt();
}

// A perspective eye in the plane of interior faces that cut the cubes diagonally (here x = y of
// the 6-tet split), with pixel centres exactly on the line those edge-on faces project to: the
// rays run inside the faces and through edges on both sides, whether the eye is outside the
// mesh, on its boundary face, on an inner edge or on an inner vertex. Rounded screen positions
// make those faces slivers covering the pixels, with no plane to interpolate depth from (see
// FaceRaster::edgeOn in passes/zsweep). For the reference these rays lie in face planes, where
// the tie rule of passes/reference/trace_cells.cpp gives the points to one side only.
TEST_P(MeshGeometry, PerspectiveRaysInDiagonalFacePlanes) {
  const Box box{{-1, -1, -1}, {1, 1, 1}};
  const TetMesh mesh = boxMesh(box, {2, 2, 2}, 6);
  struct Eye {
    const char* what;
    glm::dvec3 position;
  };
  for (const Eye& eye :
       {Eye{"outside, 2 units in front", {0.25, 0.25, 3.0}},
        Eye{"on the front face", {0.25, 0.25, 1.0}}, Eye{"on the inner vertex", {0.0, 0.0, 0.0}},
        Eye{"on an inner edge", {0.0, 0.0, 0.3}}}) {
    Camera camera = lookAt(eye.position, eye.position - glm::dvec3(0, 0, 1));
    camera.viewAngleDeg = 60;
    // Even and odd sizes: the principal point between pixel centres or on one; either way the
    // anti-diagonal pixel centres lie on the projected plane.
    for (int sizePx : {9, 10, 11}) {
      expectChords(mesh, {box}, 0.8, camera, sizePx, sizePx, kPixelTolerance,
                   std::string(eye.what) + ", " + std::to_string(sizePx) + " px");
    }
  }
  skipIfNotBuilt();
}

// The eye inside the mesh in the diagonal face planes of the 6-tet split (cube [-1, 0]^2 x [0, 1]
// at local (0.4, 0.4, 0.2) lies inside its face x = y; at (0.4, 0.4, 0.4) on its main diagonal,
// an edge of all six tets; with 3^3 cubes (0.5, 0.5, 0.5) is such a point too) and on the box's
// top face on the diagonal edge of its split, looking along -z and along face diagonals, so that
// rays leave the eye along faces and edges (the reference: its tie rule for rays in a face's
// plane; raycast: extendStartSpan, the start cell of an eye on an edge; ZSWEEP: sweep_tile.cpp
// nearSideCell, a walk stuck in a start cell; more such eyes in eye_in_face_plane_test.cpp).
TEST_P(MeshGeometry, EyeInsideTheMeshInDiagonalFacePlanes) {
  const Box box{{-1, -1, -1}, {1, 1, 1}};
  const TetMesh cubes2 = boxMesh(box, {2, 2, 2}, 6);
  const TetMesh cubes3 = boxMesh(box, {3, 3, 3}, 6);
  struct Eye {
    const char* what;
    glm::dvec3 position;
    const TetMesh& mesh;
  };
  for (const Eye& eye : {Eye{"inside an inner face", {-0.6, -0.6, 0.2}, cubes2},
                         Eye{"on a cube diagonal", {-0.6, -0.6, 0.4}, cubes2},
                         Eye{"on a boundary edge", {0.3, 0.3, 1.0}, cubes2},
                         Eye{"on a cube diagonal, 3^3 cubes", {0.5, 0.5, 0.5}, cubes3}}) {
    const TetMesh& mesh = eye.mesh;
    for (const glm::dvec3& look : {glm::dvec3(0, 0, -1), glm::dvec3(0, -1, -1),
                                   glm::dvec3(-1, -1, 0), glm::dvec3(-1, -1, -1)}) {
      Camera camera = lookAt(eye.position, eye.position + look, {1, 0, 0});
      if (look == glm::dvec3(0, 0, -1)) camera.viewUp = {0, 1, 0};
      for (double angleDeg : {60.0, 90.0}) {
        camera.viewAngleDeg = angleDeg;
        for (int sizePx : {10, 11}) {
          expectChords(mesh, {box}, 0.8, camera, sizePx, sizePx, kPixelTolerance,
                       std::string(eye.what) + ", look (" + std::to_string(look.x) + ", " +
                           std::to_string(look.y) + ", " + std::to_string(look.z) + "), " +
                           std::to_string(angleDeg) + " deg, " + std::to_string(sizePx) + " px");
        }
      }
    }
  }
  skipIfNotBuilt();
}

TEST_P(MeshGeometry, MeshCrossingTheNearPlane) {
  const Box box{{-1, -1, -1}, {1, 1, 1}};
  const TetMesh mesh = boxMesh(box, {3, 3, 3}, 5);
  for (double nearDepth : {2.5, 3.0, 3.37}) {
    Camera camera = lookAt({0.05, 0.1, 3.0}, {0.05, 0.1, 0});
    camera.viewAngleDeg = 50;
    camera.nearDepth = nearDepth;
    expectChords(mesh, {box}, 0.8, camera, 12, 12, kPixelTolerance,
                 "near " + std::to_string(nearDepth));
    Camera parallel = parallelAt({0.05, 0.1, 3.0}, {0.05, 0.1, 0}, 1.2);
    parallel.nearDepth = nearDepth;
    expectChords(mesh, {box}, 0.8, parallel, 12, 12, kPixelTolerance,
                 "parallel near " + std::to_string(nearDepth));
  }
  skipIfNotBuilt();
}

TEST_P(MeshGeometry, VeryNarrowAndVeryWideViewAngles) {
  const Box box{{-1, -1, -1}, {1, 1, 1}};
  const TetMesh mesh = boxMesh(box, {3, 3, 3}, 5);
  Camera narrow = lookAt({0.01, 0.02, 1000}, {0.01, 0.02, 0});
  narrow.viewAngleDeg = 0.05;  // 0.87 units across at the box
  expectChords(mesh, {box}, 0.8, narrow, 8, 8, kPixelTolerance, "0.05 degrees");
  Camera wide = lookAt({0.01, 0.02, 1.5}, {0.01, 0.02, 0});
  wide.viewAngleDeg = 175;
  expectChords(mesh, {box}, 0.8, wide, 16, 16, kPixelTolerance, "175 degrees");
  skipIfNotBuilt();
}

TEST_P(MeshGeometry, ParallelProjectionAtHugeAndTinyScales) {
  for (double scale : {1e-4, 1e6}) {
    const Box box{{-scale, -scale, -scale}, {scale, scale, scale}};
    const TetMesh mesh = boxMesh(box, {3, 3, 3}, 5);
    // tau L stays ~1 whatever the scale.
    expectChords(mesh, {box}, 0.5 / scale, parallelAt({0, 0, 5 * scale}, {0, 0, 0}, 1.3 * scale),
                 12, 12, kPixelTolerance, "scale " + std::to_string(scale));
  }
  skipIfNotBuilt();
}

TEST_P(MeshGeometry, FarAwayDataKeepsItsPrecision) {
  // A unit box 1e4 from the origin (float ulp there ~1e-3), and a camera 1e4 away from a box at
  // the origin with a matching narrow angle.
  const glm::dvec3 at(1e4, -1e4, 1e4);
  const Box far{at - 0.5, at + 0.5};
  expectChords(boxMesh(far, {2, 2, 2}, 5), {far}, 1.0,
               lookAt(at + glm::dvec3(0.1, 0.1, 3), at + glm::dvec3(0.1, 0.1, 0)), 8, 8,
               kFarTolerance, "data at 1e4");
  const Box near{glm::dvec3(-0.5), glm::dvec3(0.5)};
  Camera distant = lookAt({0.03, 0.01, 1e4}, {0.03, 0.01, 0});
  distant.viewAngleDeg = 0.008;
  expectChords(boxMesh(near, {2, 2, 2}, 5), {near}, 1.0, distant, 8, 8, kFarTolerance,
               "camera at 1e4");
  skipIfNotBuilt();
}

TEST_P(MeshGeometry, DisconnectedNestedAndNonConvex) {
  // A hollow box (3x3x3 cubes minus the centre one) holding a small box in its hole, and a second
  // component behind it, seen through the hole's axis: gaps must stay empty.
  const Box outer{{-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5}};
  TetMesh shell = boxMesh(outer, {3, 3, 3}, 5);
  {
    // Drop the tets of the centre cube (all four vertices within [-0.5, 0.5]^3).
    std::vector<Tet> kept;
    for (const Tet& t : shell.tets) {
      bool centre = true;
      for (int32_t v : t) {
        const glm::vec3 p = shell.positions[v];
        centre = centre && std::abs(p.x) <= 0.5f && std::abs(p.y) <= 0.5f && std::abs(p.z) <= 0.5f;
      }
      if (!centre) kept.push_back(t);
    }
    ASSERT_EQ(shell.tets.size() - kept.size(), 5u);
    shell.tets = kept;
  }
  const Box inner{{-0.25, -0.25, -0.25}, {0.25, 0.25, 0.25}};
  const Box behind{{-0.6, -0.6, -4}, {0.6, 0.6, -3}};
  const TetMesh mesh =
      merge(merge(shell, boxMesh(inner, {1, 1, 1}, 6)), boxMesh(behind, {2, 2, 1}, 5));
  // The chord through the shell is the outer chord minus the hole's.
  const SceneData data = meshScene(mesh, constantTf(0.6));
  const Camera camera = lookAt({0.07, 0.04, 6}, {0.07, 0.04, 0});
  auto rendered = tryRender(data, GetParam().options, camera, 16, 16);
  if (!rendered) GTEST_SKIP() << GetParam().name << " is not built";
  EXPECT_EQ(nonFiniteCount(rendered->image), 0);
  const View view(camera, 16, 16);
  const Box hole{{-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}};
  const std::vector<Box> all{outer, hole, inner, behind};
  double maxError = 0;
  int checked = 0;
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) {
      if (onSilhouette(view, x, y, all, 0.0)) continue;
      const Ray ray = view.pixelRay(x, y);
      const double l = boxChord(ray, outer.lo, outer.hi, 0) - boxChord(ray, hole.lo, hole.hi, 0) +
                       boxChord(ray, inner.lo, inner.hi, 0) +
                       boxChord(ray, behind.lo, behind.hi, 0);
      const glm::dvec4 want = constantSegment(kColor, 0.6, l);
      for (int ch = 0; ch < 4; ++ch) {
        maxError = std::max(maxError, std::abs(rendered->image.at(x, y)[ch] - want[ch]));
      }
      ++checked;
    }
  }
  EXPECT_LE(maxError, kPixelTolerance);
  EXPECT_GT(checked, 100);
}

INSTANTIATE_TEST_SUITE_P(Methods, MeshGeometry, ::testing::ValuesIn(meshMethods()), methodName);

}  // namespace
}  // namespace vf::stability
