// Every render method on small scenes with 2 and 4 threads, compared bit for bit with 1 thread.
// Small enough for ThreadSanitizer (the tsan preset runs this file; scripts/test.sh): the point
// is that the threads really share the work (setup and frame), and that each image is the same
// whatever the thread count, as renderer.h requires.
#include <cstring>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "datasets/scene_loader.h"
#include "engine/renderer.h"
#include "engine/threads.h"
#include "passes/render_methods.h"

namespace vf {
namespace {

// Sizes: a few tiles and a few hundred pixels per thread keep TSan's slowdown (5-15x) to seconds.
constexpr int kWidthPx = 40;
constexpr int kHeightPx = 32;
constexpr int kThreadCounts[] = {2, 4};

SceneData meshScene() {
  SceneData data;
  auto mesh = std::make_shared<const TetMesh>(makeSpxStyleMesh());
  data.topology = std::make_shared<const MeshTopology>(buildTopology(*mesh));
  data.scalars = &mesh->fields.at(0);
  data.bounds = meshBounds(*mesh);
  data.mesh = std::move(mesh);
  const double diagonal = glm::length(data.bounds.hi - data.bounds.lo);
  data.transferFunction = TransferFunction::makeDefault(0.2, 1.0, 0.2 * diagonal);
  return data;
}

SceneData volumeScene() {
  SceneData data;
  Volume volume = makeMarschnerLobbVolume(24);
  data.bounds = {volume.origin, volume.origin + glm::dvec3(volume.dims - 1) * volume.spacing};
  data.volume = std::make_shared<const Volume>(std::move(volume));
  data.transferFunction = TransferFunction::makeDefault(0.0, 1.0, 0.5);
  return data;
}

Camera obliqueCamera(const Bounds3& bounds) {
  Camera camera = frameBounds(bounds);
  const glm::dvec3 centre = 0.5 * (bounds.lo + bounds.hi);
  camera.position =
      centre + glm::length(camera.position - centre) * glm::normalize(glm::dvec3(0.5, 0.45, 0.74));
  return camera;
}

// Setup and frame both run under the limit, so the index, table and brick builds are threaded
// too, except where the setup builds an Embree structure (the BVH index, whose builder calls
// volflow code back; the raycast scene): libembree is not built with TSan and its tasks' hand-overs
// are invisible, so every access across them would be reported. Those setups run on one thread;
// their frames (Embree queries from the graph's threads) are threaded as the others.
Image renderWithThreads(const SceneData& data, const RenderOptions& options, int threads,
                        bool serialSetup) {
  RunStats stats;
  std::unique_ptr<Renderer> renderer;
  {
    const ThreadLimit limit(serialSetup ? 1 : threads);
    renderer = makeRenderer(data, options, stats);
  }
  const ThreadLimit limit(threads);
  return renderer->renderFrame(View(obliqueCamera(data.bounds), kWidthPx, kHeightPx), stats);
}

int differingPixels(const Image& a, const Image& b) {
  int n = 0;
  for (std::size_t k = 0; k < a.pixels.size(); ++k) {
    n += std::memcmp(&a.pixels[k], &b.pixels[k], sizeof(glm::vec4)) != 0 ? 1 : 0;
  }
  return n;
}

struct Case {
  std::string name;
  bool volume;
  RenderOptions options;
  bool serialSetup = false;  // the setup builds an Embree structure
};

void PrintTo(const Case& c, std::ostream* out) {
  *out << c.name;
}

std::vector<Case> cases() {
  std::vector<Case> out;
  auto mesh = [&](const char* name, MethodKind method, auto&& tweak) {
    RenderOptions o;
    o.method = method;
    tweak(o);
    out.push_back(
        {name, false, o, o.index.kind == IndexKind::Bvh || method == MethodKind::Raycast});
  };
  auto none = [](RenderOptions&) {};
  mesh("zsweep_octree", MethodKind::ZSweep, none);
  mesh("zsweep_octree_tiles1x1", MethodKind::ZSweep,
       [](RenderOptions& o) { o.tiles.tilesX = o.tiles.tilesY = 1; });
  mesh("zsweep_octree_tiles4x4_late", MethodKind::ZSweep, [](RenderOptions& o) {
    o.tiles.tilesX = o.tiles.tilesY = 4;
    o.zsweep.earlyCompositing = false;
  });
  mesh("zsweep_none_tile7px", MethodKind::ZSweep, [](RenderOptions& o) {
    o.index.kind = IndexKind::None;
    o.tiles.tileSizePx = 7;
  });
  mesh("zsweep_bvh", MethodKind::ZSweep, [](RenderOptions& o) { o.index.kind = IndexKind::Bvh; });
  mesh("zsweep_preintegrated", MethodKind::ZSweep, [](RenderOptions& o) {
    o.integrator.kind = IntegratorKind::Preintegrated;
    o.integrator.preintegratedTableSize = 16;
  });
  mesh("raycast", MethodKind::Raycast, [](RenderOptions& o) { o.tiles.tileSizePx = 7; });
  mesh("reference_mesh", MethodKind::Reference, none);
  RenderOptions bricks;
  bricks.method = MethodKind::Bricks;
  bricks.bricks.bricksX = 3;
  bricks.bricks.bricksY = bricks.bricks.bricksZ = 2;
  out.push_back({"bricks_pipeline", true, bricks});
  bricks.bricks.blend = BlendSchedule::Tree;
  out.push_back({"bricks_tree", true, bricks});
  RenderOptions reference;
  reference.method = MethodKind::Reference;
  out.push_back({"reference_volume", true, reference});
  return out;
}

class RenderThreads : public ::testing::TestWithParam<Case> {};

TEST_P(RenderThreads, ImageIsBitIdenticalWithOneTwoAndFourThreads) {
  // Built once for all cases: the mesh's topology build costs seconds under TSan.
  static const SceneData mesh = meshScene();
  static const SceneData volume = volumeScene();
  const SceneData& data = GetParam().volume ? volume : mesh;
  const bool serialSetup = GetParam().serialSetup;
  const Image one = renderWithThreads(data, GetParam().options, 1, serialSetup);
  float coverage = 0;
  for (const glm::vec4& p : one.pixels) coverage += p.a;
  ASSERT_GT(coverage, 10.0f) << "the view shows nothing: the comparison would be vacuous";
  for (const int threads : kThreadCounts) {
    const Image many = renderWithThreads(data, GetParam().options, threads, serialSetup);
    ASSERT_EQ(many.pixels.size(), one.pixels.size());
    EXPECT_EQ(differingPixels(one, many), 0) << threads << " threads";
  }
}

std::string caseName(const ::testing::TestParamInfo<Case>& info) {
  return info.param.name;
}

INSTANTIATE_TEST_SUITE_P(Methods, RenderThreads, ::testing::ValuesIn(cases()), caseName);

}  // namespace
}  // namespace vf
