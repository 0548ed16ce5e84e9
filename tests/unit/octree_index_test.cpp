// The octree index (and the brute-force `none` index beside it) against exact screen-space
// triangle-rectangle overlap: every face whose visible projection touches a tile is returned,
// ascending, without duplicates; degenerate inputs terminate with bounded memory.
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "datasets/scene_loader.h"
#include "engine/camera.h"
#include "engine/mesh.h"
#include "engine/spatial_index.h"
#include "tests/support/geometry.h"

namespace vf {
namespace {

// Conservative screen bounds per face, standing in for face setup (for the `none` index).
std::vector<ScreenRect> faceRects(const View& view, const TetMesh& mesh, const MeshTopology& topo,
                                  double zMin) {
  std::vector<ScreenRect> rects;
  for (const TriFace& f : topo.faces) {
    const auto poly =
        test::visibleProjection(view,
                                {glm::dvec3(mesh.positions[f[0]]), glm::dvec3(mesh.positions[f[1]]),
                                 glm::dvec3(mesh.positions[f[2]])},
                                zMin);
    if (poly.empty()) {
      rects.push_back({0, 0, 0, 0});
      continue;
    }
    double minX = 1e300, maxX = -1e300, minY = 1e300, maxY = -1e300;
    for (const auto& p : poly) {
      minX = std::min(minX, p.x);
      maxX = std::max(maxX, p.x);
      minY = std::min(minY, p.y);
      maxY = std::max(maxY, p.y);
    }
    auto clampF = [](double v) { return static_cast<float>(std::clamp(v, -1e7, 1e7)); };
    rects.push_back({clampF(std::floor(minX)), clampF(std::floor(minY)),
                     clampF(std::floor(maxX) + 1), clampF(std::floor(maxY) + 1)});
  }
  return rects;
}

struct Checked {
  std::size_t touching = 0;
  std::size_t returned = 0;
};

// For every tile of a grid: the exact set of touching faces is a subset of the returned faces,
// which are strictly ascending.
Checked expectSuperset(const TetMesh& mesh, const MeshTopology& topo, const SpatialIndex& index,
                       const View& view, int tilesX, int tilesY) {
  const double zMin = view.parallel() ? view.nearDepth() : std::max(view.nearDepth(), 1e-9);
  const std::vector<ScreenRect> rects = faceRects(view, mesh, topo, zMin);
  std::vector<std::vector<glm::dvec2>> projected;
  for (const TriFace& f : topo.faces) {
    projected.push_back(
        test::visibleProjection(view,
                                {glm::dvec3(mesh.positions[f[0]]), glm::dvec3(mesh.positions[f[1]]),
                                 glm::dvec3(mesh.positions[f[2]])},
                                zMin));
  }
  Checked checked;
  std::vector<int32_t> faces;
  for (int ty = 0; ty < tilesY; ++ty) {
    for (int tx = 0; tx < tilesX; ++tx) {
      const ScreenRect tile{static_cast<float>(tx * view.widthPx() / tilesX),
                            static_cast<float>(ty * view.heightPx() / tilesY),
                            static_cast<float>((tx + 1) * view.widthPx() / tilesX),
                            static_cast<float>((ty + 1) * view.heightPx() / tilesY)};
      index.query(ShaftQuery{view, tile, rects}, faces);
      bool ascending = true;
      for (std::size_t k = 1; k < faces.size(); ++k)
        ascending = ascending && faces[k - 1] < faces[k];
      EXPECT_TRUE(ascending) << "tile (" << tx << ", " << ty << ") not strictly ascending";
      if (!ascending) return checked;
      checked.returned += faces.size();
      for (std::size_t f = 0; f < topo.faces.size(); ++f) {
        if (!test::polygonTouchesRect(projected[f], tile.x0, tile.y0, tile.x1, tile.y1)) continue;
        ++checked.touching;
        const bool found = std::binary_search(faces.begin(), faces.end(), static_cast<int32_t>(f));
        EXPECT_TRUE(found) << "face " << f << " touches tile (" << tx << ", " << ty << ") of "
                           << tilesX << "x" << tilesY << " but was not returned";
        if (!found) return checked;
      }
    }
  }
  return checked;
}

std::unique_ptr<SpatialIndex> makeIndex(const TetMesh& mesh, const MeshTopology& topo,
                                        IndexKind kind, int leafCapacity = 64, int maxDepth = 12) {
  RenderOptions options;
  options.index.kind = kind;
  options.index.octree.leafCapacity = leafCapacity;
  options.index.octree.maxDepth = maxDepth;
  return makeSpatialIndex(mesh, topo, options.index);
}

class IndexSuperset : public ::testing::TestWithParam<IndexKind> {};

TEST_P(IndexSuperset, SpxStyleMeshFromSeveralCameras) {
  const TetMesh mesh = makeSpxStyleMesh();
  const MeshTopology topo = buildTopology(mesh);
  const auto index = makeIndex(mesh, topo, GetParam(), 32, 12);
  const Bounds3 bounds = meshBounds(mesh);
  const glm::dvec3 centre = 0.5 * (bounds.lo + bounds.hi);
  std::mt19937 rng(20240601);  // fixed seed: failures name the camera number
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int cam = 0; cam < 4; ++cam) {
    Camera camera = frameBounds(bounds);
    glm::dvec3 dir(unit(rng), unit(rng), unit(rng));
    if (glm::length(dir) < 1e-3) dir = {0, 0, 1};
    camera.position = centre + glm::length(camera.position - centre) * glm::normalize(dir);
    camera.viewUp =
        std::fabs(glm::normalize(dir).y) > 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    camera.parallelProjection = cam % 2 == 1;
    const View view(camera, 96, 80);
    SCOPED_TRACE("camera " + std::to_string(cam));
    const Checked c = expectSuperset(mesh, topo, *index, view, cam < 2 ? 8 : 16, cam < 2 ? 8 : 16);
    EXPECT_GT(c.touching, 0u);
    EXPECT_GE(c.returned, c.touching);
  }
}

TEST_P(IndexSuperset, CameraInsideTheMesh) {
  const TetMesh mesh = makeBoxMesh({-1, -1, -1}, {1, 1, 1}, {4, 4, 4}, 5, 0.5, {0, 0, 0});
  const MeshTopology topo = buildTopology(mesh);
  const auto index = makeIndex(mesh, topo, GetParam(), 4, 8);
  Camera camera;
  camera.position = {0.1, 0.05, 0.2};
  camera.focalPoint = {0.3, -0.2, -1.0};
  camera.viewAngleDeg = 70;
  for (const double nearDepth : {0.0, 0.4}) {
    camera.nearDepth = nearDepth;
    const View view(camera, 64, 64);
    SCOPED_TRACE("near " + std::to_string(nearDepth));
    const Checked c = expectSuperset(mesh, topo, *index, view, 8, 8);
    EXPECT_GT(c.touching, 0u);
  }
}

TEST_P(IndexSuperset, SingleTetAndOneHugeFace) {
  TetMesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  mesh.tets = {{0, 1, 2, 3}};
  mesh.fields.push_back({"scalar", {0, 1, 2, 3}});
  const MeshTopology topo = buildTopology(mesh);
  const auto index = makeIndex(mesh, topo, GetParam());
  Camera camera;
  camera.position = {0.2, 0.2, 0.9};  // close: the faces cover every tile
  camera.focalPoint = {0.2, 0.2, 0.0};
  camera.viewAngleDeg = 60;
  const Checked c = expectSuperset(mesh, topo, *index, View(camera, 32, 32), 4, 4);
  EXPECT_GT(c.touching, 0u);
}

INSTANTIATE_TEST_SUITE_P(Kinds, IndexSuperset,
                         ::testing::Values(IndexKind::Octree, IndexKind::None),
                         [](const auto& param) { return std::string(toString(param.param)); });

TEST(OctreeIndex, EmptyMeshBuildsAndReturnsNothing) {
  const TetMesh mesh;
  const MeshTopology topo = buildTopology(mesh);
  const auto index = makeIndex(mesh, topo, IndexKind::Octree);
  const View view(Camera{}, 16, 16);
  std::vector<int32_t> faces{7};
  index->query(ShaftQuery{view, {0, 0, 16, 16}, {}}, faces);
  EXPECT_TRUE(faces.empty());
  EXPECT_EQ(index->stats().leaves, 0u);
}

TEST(OctreeIndex, AllVerticesInOnePointTerminateWithBoundedMemory) {
  // 400 coincident vertices, 100 flat tets: no split can separate them.
  TetMesh mesh;
  mesh.positions.assign(400, glm::vec3(0.25f, -0.5f, 2.0f));
  for (int t = 0; t < 100; ++t) mesh.tets.push_back({4 * t, 4 * t + 1, 4 * t + 2, 4 * t + 3});
  mesh.fields.push_back({"scalar", std::vector<float>(400, 1.0f)});
  const MeshTopology topo = buildTopology(mesh);
  const auto index = makeIndex(mesh, topo, IndexKind::Octree, 1, 12);
  const IndexStats s = index->stats();
  EXPECT_LE(s.nodes, 1u);  // the root box is a point: it stays a leaf
  Camera camera;
  camera.position = {0.25, -0.5, 5.0};
  camera.focalPoint = {0.25, -0.5, 2.0};
  const View view(camera, 16, 16);
  std::vector<int32_t> faces;
  index->query(ShaftQuery{view, {0, 0, 16, 16}, {}}, faces);
  EXPECT_EQ(faces.size(), topo.faces.size());
}

TEST(OctreeIndex, TwoCoincidentClustersStopAtMaxDepth) {
  // Two clusters of coincident points: splitting separates them once and then makes no progress
  // inside either cluster, so the depth cap must end it.
  TetMesh mesh;
  for (int i = 0; i < 200; ++i) mesh.positions.push_back(i < 100 ? glm::vec3(0) : glm::vec3(1));
  for (int t = 0; t < 50; ++t) mesh.tets.push_back({4 * t, 4 * t + 1, 4 * t + 2, 4 * t + 3});
  mesh.fields.push_back({"scalar", std::vector<float>(200, 1.0f)});
  const MeshTopology topo = buildTopology(mesh);
  constexpr int kMaxDepth = 10;
  const auto index = makeIndex(mesh, topo, IndexKind::Octree, 4, kMaxDepth);
  const IndexStats s = index->stats();
  EXPECT_LE(s.depth, kMaxDepth);
  EXPECT_LE(s.nodes, 1u + 8u * 2u * kMaxDepth);  // two paths of eight-way splits
}

TEST(OctreeIndex, StatsDescribeTheTree) {
  const TetMesh mesh = makeSpxStyleMesh();
  const MeshTopology topo = buildTopology(mesh);
  const auto index = makeIndex(mesh, topo, IndexKind::Octree, 64, 12);
  const IndexStats s = index->stats();
  EXPECT_EQ(s.kind, "octree");
  EXPECT_GT(s.leaves, mesh.vertexCount() / 64 / 8);
  EXPECT_GT(s.depth, 0);
  EXPECT_GT(s.bytes, 0u);
  EXPECT_GE(s.facesPerLeaf, 1.0);
  EXPECT_EQ(s.nodes % 8, 1u);  // the root plus eight per split
}

}  // namespace
}  // namespace vf
