// A perspective eye inside the mesh, lying in the plane of interior faces (the grid planes and the
// diagonal planes that split the cubes into tets), looking along and across those planes. The
// rays of the pixels on the line the planes project to run inside faces: where such a ray starts
// (the near-plane cross-section of one cell) and which faces it crosses behind (each decided by
// its own rounded projection) need not agree on the side of the face it runs on. Every pixel must
// still be 1 - exp(-tau L) with L the ray's chord through the box (see mesh_geometry_test.cpp for
// the eye outside, on a face, on an edge and on a vertex).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "datasets/generators.h"
#include "tests/stability/stability_support.h"

namespace vf::stability {
namespace {

// As in mesh_geometry_test.cpp: float depths (<= 1e-6 per segment end at these depths) over at
// most a few dozen segments; a lost or doubled cell costs >= 1e-2 of alpha here.
constexpr double kPixelTolerance = 2e-5;
constexpr double kExtinction = 0.8;
const glm::dvec3 kColor(0.8, 0.6, 0.3);

class EyeInFacePlane : public ::testing::TestWithParam<MeshMethod> {};

TEST_P(EyeInFacePlane, EveryPixelIsTheChordThroughTheBox) {
  const Box box{{-1, -1, -1}, {1, 1, 1}};
  const TransferFunction tf({{0.0, kColor}}, {{0.0, kExtinction}}, 1.0, "stability");
  // Eyes on the diagonal planes x = y or x = -y of some cube, inside a cell's face, for both
  // grid sizes (cells of 1 and of 1/2); (0.5, 0.1, 0.5) also lies on a grid plane of the finer
  // grid.
  const glm::dvec3 eyes[] = {{-0.6, -0.6, 0.4},  {0.3, 0.3, 0.5}, {-0.5, -0.5, -0.2},
                             {0.25, -0.25, 0.1}, {0.5, 0.1, 0.5}, {0.3, 0.7, 0.7}};
  // Along the planes (z), across them (x), along a diagonal of them and oblique.
  const glm::dvec3 directions[] = {{0, 0, -1}, {0, 0, 1}, {1, 1, 0}, {0.3, 0.3, -1}, {1, 0, 0}};
  int failures = 0;
  for (const int tetsPerCube : {5, 6}) {
    for (const int cellsPerAxis : {2, 4}) {
      const SceneData data = meshScene(
          makeBoxMesh(box.lo, box.hi, glm::ivec3(cellsPerAxis), tetsPerCube, 0.5, glm::dvec3(0.0)),
          tf);
      for (const glm::dvec3& eye : eyes) {
        for (const glm::dvec3& direction : directions) {
          const bool horizontal = direction.z == 0.0;
          Camera camera =
              lookAt(eye, eye + direction, horizontal ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0));
          camera.viewAngleDeg = 60;
          // Odd and even sizes: the principal point on a pixel centre or between four.
          for (const int sizePx : {9, 10, 11}) {
            const auto rendered = tryRender(data, GetParam().options, camera, sizePx, sizePx);
            if (!rendered) GTEST_SKIP() << GetParam().name << " is not built";
            const View view(camera, sizePx, sizePx);
            const Comparison c =
                compareToChords(rendered->image, view, {box}, camera.nearDepth,
                                [](double l) { return constantSegment(kColor, kExtinction, l); });
            EXPECT_EQ(nonFiniteCount(rendered->image), 0);
            if (c.maxError > kPixelTolerance && ++failures <= 10) {
              ADD_FAILURE() << tetsPerCube << " tets per cube, " << cellsPerAxis
                            << " cells per axis, eye (" << eye.x << ", " << eye.y << ", " << eye.z
                            << "), looking (" << direction.x << ", " << direction.y << ", "
                            << direction.z << "), " << sizePx << " px: " << c.worst;
            }
          }
        }
      }
    }
  }
  EXPECT_EQ(failures, 0);
}

INSTANTIATE_TEST_SUITE_P(Methods, EyeInFacePlane, ::testing::ValuesIn(meshMethods()), methodName);

}  // namespace
}  // namespace vf::stability
