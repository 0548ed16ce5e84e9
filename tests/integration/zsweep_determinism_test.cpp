// ZSWEEP images are bit-identical whatever the thread count, tile grid, early compositing and
// spatial index: the per-pixel sequence of float operations depends on none of them.
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "engine/renderer.h"
#include "engine/threads.h"
#include "passes/render_methods.h"

namespace vf {
namespace {

SceneData spxStyleScene() {
  SceneData data;
  auto mesh = std::make_shared<const TetMesh>(makeSpxStyleMesh());
  data.topology = std::make_shared<const MeshTopology>(buildTopology(*mesh));
  data.scalars = &mesh->fields.at(0);
  data.bounds.lo = data.bounds.hi = glm::dvec3(mesh->positions.at(0));
  for (const glm::vec3& p : mesh->positions) {
    data.bounds.lo = glm::min(data.bounds.lo, glm::dvec3(p));
    data.bounds.hi = glm::max(data.bounds.hi, glm::dvec3(p));
  }
  const double diagonal = glm::length(data.bounds.hi - data.bounds.lo);
  data.mesh = std::move(mesh);
  data.transferFunction =
      TransferFunction({{0.2, {0.1, 0.2, 0.9}}, {0.55, {0.9, 0.8, 0.1}}, {1.0, {0.9, 0.1, 0.1}}},
                       {{0.2, 0.05}, {0.45, 0.9}, {0.7, 0.2}, {1.0, 0.6}}, 0.15 * diagonal);
  return data;
}

struct Variant {
  std::string name;
  int threads;
  int tiles;
  bool early;
  IndexKind index;
  bool vectorSpans = true;
};

Image renderVariant(const SceneData& data, const View& view, const Variant& v) {
  const ThreadLimit limit(v.threads);
  RenderOptions options;
  options.tiles.tilesX = options.tiles.tilesY = v.tiles;
  options.zsweep.earlyCompositing = v.early;
  options.index.kind = v.index;
  options.zsweep.vectorSpans = v.vectorSpans;
  RunStats stats;
  return makeRenderer(data, options, stats)->renderFrame(view, stats);
}

bool bitIdentical(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height &&
         std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(glm::vec4)) == 0;
}

int differingPixels(const Image& a, const Image& b) {
  int n = 0;
  for (std::size_t k = 0; k < a.pixels.size(); ++k) {
    n += std::memcmp(&a.pixels[k], &b.pixels[k], sizeof(glm::vec4)) != 0 ? 1 : 0;
  }
  return n;
}

void expectAllVariantsIdentical(const SceneData& data, const View& view,
                                float minimumAlphaSum = 10.0f) {
  const Variant base{"2 threads, 16x16, early, octree", 2, 16, true, IndexKind::Octree};
  const Image expected = renderVariant(data, view, base);
  float total = 0;
  for (const glm::vec4& p : expected.pixels) total += p.a;
  ASSERT_GT(total, minimumAlphaSum) << "the view shows nothing: the comparison would be vacuous";
  const Variant variants[] = {
      {"1 thread", 1, 16, true, IndexKind::Octree},
      {"tiles 1x1", 2, 1, true, IndexKind::Octree},
      {"tiles 4x4", 2, 4, true, IndexKind::Octree},
      {"tiles 64x64", 2, 64, true, IndexKind::Octree},
      {"1 thread, tiles 1x1", 1, 1, true, IndexKind::Octree},
      {"no early compositing", 2, 16, false, IndexKind::Octree},
      {"no early compositing, tiles 4x4", 1, 4, false, IndexKind::Octree},
      {"index none", 2, 16, true, IndexKind::None},
      {"index none, tiles 64x64, 1 thread", 1, 64, true, IndexKind::None},
      // Row spans four rows at a time (AVX2, where the CPU has it) or row by row.
      {"scalar spans", 2, 16, true, IndexKind::Octree, false},
      {"scalar spans, tiles 1x1", 1, 1, true, IndexKind::Octree, false},
      {"scalar spans, tiles 7x5", 2, 7, true, IndexKind::Octree, false},
  };
  for (const Variant& v : variants) {
    const Image got = renderVariant(data, view, v);
    EXPECT_TRUE(bitIdentical(expected, got))
        << v.name << ": " << differingPixels(expected, got) << " pixels differ from " << base.name;
  }
}

TEST(ZSweepDeterminism, PerspectiveView) {
  const SceneData data = spxStyleScene();
  Camera camera = frameBounds(data.bounds);
  const glm::dvec3 centre = 0.5 * (data.bounds.lo + data.bounds.hi);
  camera.position =
      centre + glm::length(camera.position - centre) * glm::normalize(glm::dvec3(0.5, 0.45, 0.74));
  expectAllVariantsIdentical(data, View(camera, 96, 96));
}

TEST(ZSweepDeterminism, ParallelView) {
  const SceneData data = spxStyleScene();
  Camera camera = frameBounds(data.bounds);
  camera.parallelProjection = true;
  expectAllVariantsIdentical(data, View(camera, 80, 96));
}

TEST(ZSweepDeterminism, RaysThroughGridEdgesAndVertices) {
  // Pixel centres on the projected grid lines and vertices of an axis-aligned box, and on its
  // edge-on faces: the rasterizer's exact predicate decides rows at every grid line.
  SceneData data;
  auto mesh = std::make_shared<const TetMesh>(
      makeBoxMesh({-1, -1, -1}, {1, 1, 1}, {4, 4, 4}, 5, 0.6, {0.15, 0.1, -0.12}));
  data.topology = std::make_shared<const MeshTopology>(buildTopology(*mesh));
  data.scalars = &mesh->fields.at(0);
  data.bounds.lo = glm::dvec3(-1);
  data.bounds.hi = glm::dvec3(1);
  data.mesh = std::move(mesh);
  data.transferFunction = TransferFunction({{0.0, {0.9, 0.5, 0.2}}, {1.0, {0.2, 0.5, 0.9}}},
                                           {{0.0, 0.3}, {1.0, 0.9}}, 1.0);
  Camera camera;
  camera.position = {0, 0, 5};
  camera.focalPoint = {0, 0, 0};
  camera.parallelProjection = true;
  camera.parallelScale = 65.0 / 64.0 * 1.25;
  expectAllVariantsIdentical(data, View(camera, 65, 65));
  camera.parallelProjection = false;
  expectAllVariantsIdentical(data, View(camera, 65, 65));
  camera.position = {1.5, 2.5, 4};  // oblique: grid lines cross rows at rational abscissas
  expectAllVariantsIdentical(data, View(camera, 65, 65));
}

TEST(ZSweepDeterminism, SliversWithEdgesThroughPixelCentresAndNearlyHorizontalEdges) {
  // Faces one row high whose nearly horizontal edges (slopes about 1e13 px per px, slack beyond
  // half a pixel) put their roots far outside the tile and send every row to the exact predicate,
  // as does a vertical edge through a column of pixel centres: the exact lanes must clamp such
  // bounds into int range and give the scalar loop's spans.
  SceneData data;
  auto mesh = std::make_shared<TetMesh>();
  mesh->fields.push_back({"s", {}});
  for (const float side : {1.0f, -1.0f}) {
    const auto base = static_cast<int32_t>(mesh->positions.size());
    const float x = 10.5f;
    // The nearly horizontal edge first in the face's edge order (its far vertex has the lowest id).
    mesh->positions.push_back({x + side * 50.2f, 1e-12f, 0.0f});
    mesh->positions.push_back({x, 0.0f, 0.0f});
    mesh->positions.push_back({x, -0.7f, 0.0f});
    mesh->positions.push_back({x + side * 9.5f, -0.3f, -1.0f});
    mesh->tets.push_back({base, base + 1, base + 2, base + 3});
    for (const float v : {0.2f, 0.5f, 0.9f, 0.4f}) mesh->fields[0].values.push_back(v);
  }
  data.topology = std::make_shared<const MeshTopology>(buildTopology(*mesh));
  data.scalars = &mesh->fields.at(0);
  data.bounds.lo = glm::dvec3(-40, -1, -1);
  data.bounds.hi = glm::dvec3(61, 1, 0);
  data.mesh = std::move(mesh);
  data.transferFunction = TransferFunction({{0.0, {0.9, 0.5, 0.2}}, {1.0, {0.2, 0.5, 0.9}}},
                                           {{0.0, 5.0}, {1.0, 9.0}}, 1.0);
  // Parallel, one world unit per pixel, world y = 0 on screen row 5.2.
  Camera camera;
  camera.parallelProjection = true;
  camera.parallelScale = 32.0;
  camera.position = {32.0, -26.8, 10.0};
  camera.focalPoint = {32.0, -26.8, 0.0};
  expectAllVariantsIdentical(data, View(camera, 64, 64), 0.1f);
}

TEST(ZSweepDeterminism, CameraInsideTheMesh) {
  const SceneData data = spxStyleScene();
  const Tet& t = data.mesh->tets[data.mesh->tetCount() / 3];
  glm::dvec3 inside(0.0);
  for (int32_t v : t) inside += 0.25 * glm::dvec3(data.mesh->positions[v]);
  Camera camera;
  camera.position = inside;
  camera.focalPoint = 0.5 * (data.bounds.lo + data.bounds.hi);
  camera.viewAngleDeg = 80;
  expectAllVariantsIdentical(data, View(camera, 64, 64));
}

}  // namespace
}  // namespace vf
