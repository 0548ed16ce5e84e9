// Overlapping cells: two tetrahedralized boxes that interpenetrate, in one mesh with no
// shared face. The defined result is that every cell contributes its own chord, as if the
// overlapping parts were separate media whose extinctions add: for a constant transfer function
// alpha = 1 - exp(-tau (L_a + L_b)) with L_a and L_b the ray's chords through the two boxes.
// ZSWEEP's walk gives it (inside a cell, faces of other cells are ignored until its exit; the
// other box's entry stays pending and is walked next), and so does the reference, which
// intersects every cell with the ray on its own. The ray caster walks one cell at a time, so it
// refuses such a mesh at setup, naming those two methods; `volflow info` reports the overlap
// volume it checks (mesh_diagnostics_test.cpp).
#include <gtest/gtest.h>

#include <string>

#include "datasets/generators.h"
#include "tests/stability/stability_support.h"

namespace vf::stability {
namespace {

// Float depths over a few dozen segments, as in mesh_geometry_test.cpp.
constexpr double kPixelTolerance = 2e-5;
constexpr double kExtinction = 0.8;
const glm::dvec3 kColor(0.8, 0.6, 0.3);

class OverlappingCells : public ::testing::TestWithParam<MeshMethod> {};

TEST_P(OverlappingCells, EveryCellContributesItsOwnChord) {
  const Box a{{-1, -1, -1}, {0.5, 0.5, 0.5}};
  const Box b{{-0.3, -0.4, -0.6}, {1, 1, 1}};
  const TransferFunction tf({{0.0, kColor}}, {{0.0, kExtinction}}, 1.0, "stability");
  for (const int tetsPerCube : {5, 6}) {
    const SceneData data =
        meshScene(merge(makeBoxMesh(a.lo, a.hi, {3, 3, 3}, tetsPerCube, 0.5, glm::dvec3(0.0)),
                        makeBoxMesh(b.lo, b.hi, {2, 2, 2}, tetsPerCube, 0.5, glm::dvec3(0.0))),
                  tf);
    // Along an axis (the boxes' faces edge-on at the silhouettes) and obliquely.
    for (const glm::dvec3& eye : {glm::dvec3(0.1, 0.13, 4), glm::dvec3(3, 2.5, 2.2)}) {
      Camera camera = lookAt(eye, glm::dvec3(0.0));
      camera.viewAngleDeg = 40;
      for (const int sizePx : {12, 17}) {
        if (GetParam().options.method == MethodKind::Raycast) {
          RunStats stats;
          try {
            makeRenderer(data, GetParam().options, stats);
            ADD_FAILURE() << "the ray caster accepted overlapping cells";
          } catch (const DataError& e) {
            const std::string message = e.what();
            EXPECT_NE(message.find("cells overlap"), std::string::npos) << message;
            EXPECT_NE(message.find("--method zsweep"), std::string::npos) << message;
            EXPECT_NE(message.find("--method reference"), std::string::npos) << message;
          } catch (const UsageError& e) {
            if (std::string(e.what()).find("not built") == std::string::npos) throw;
            GTEST_SKIP() << "raycast is not built";
          }
          continue;
        }
        const auto rendered = tryRender(data, GetParam().options, camera, sizePx, sizePx);
        if (!rendered) GTEST_SKIP() << GetParam().name << " is not built";
        EXPECT_EQ(nonFiniteCount(rendered->image), 0);
        const View view(camera, sizePx, sizePx);
        // compareToChords sums the chords through the listed boxes.
        const Comparison c =
            compareToChords(rendered->image, view, {a, b}, camera.nearDepth,
                            [](double l) { return constantSegment(kColor, kExtinction, l); });
        const std::string what = std::to_string(tetsPerCube) + " tets per cube, eye (" +
                                 std::to_string(eye.x) + ", " + std::to_string(eye.y) + ", " +
                                 std::to_string(eye.z) + "), " + std::to_string(sizePx) + " px";
        EXPECT_GT(c.checked, sizePx * sizePx / 4) << what;
        EXPECT_LE(c.maxError, kPixelTolerance) << what << ": worst " << c.worst;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, OverlappingCells, ::testing::ValuesIn(meshMethods()), methodName);

}  // namespace
}  // namespace vf::stability
