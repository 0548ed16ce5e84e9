// One suite run unchanged over every spatial index the factory knows (octree, bvh at each build
// quality, none): for every tile, the faces returned are strictly ascending (so no duplicates)
// and include every face whose visible projection really touches the tile, decided here by an
// exact screen-space polygon-rectangle overlap test. Then degenerate inputs, and images that must
// not depend on the index.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "datasets/scene_loader.h"
#include "engine/camera.h"
#include "engine/embree.h"
#include "engine/error.h"
#include "engine/mesh.h"
#include "engine/renderer.h"
#include "engine/spatial_index.h"
#include "passes/render_methods.h"
#include "tests/support/geometry.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

// Degenerate inputs may not make an index hold more than this per face (plus a constant): the
// octree on coincident points, the BVH on identical boxes.
constexpr std::size_t kMaxBytesPerFace = 256;
constexpr std::size_t kMaxBytesFixed = 1 << 20;

std::vector<glm::dvec2> visibleProjection(const View& view, const TetMesh& mesh, const TriFace& f,
                                          double zMin) {
  return test::visibleProjection(
      view,
      {glm::dvec3(mesh.positions[f[0]]), glm::dvec3(mesh.positions[f[1]]),
       glm::dvec3(mesh.positions[f[2]])},
      zMin);
}

struct Rect2 {
  double x0, y0, x1, y1;
};

Rect2 boundsOf(const std::vector<glm::dvec2>& poly) {
  Rect2 r{poly[0].x, poly[0].y, poly[0].x, poly[0].y};
  for (const auto& p : poly) {
    r.x0 = std::min(r.x0, p.x);
    r.x1 = std::max(r.x1, p.x);
    r.y0 = std::min(r.y0, p.y);
    r.y1 = std::max(r.y1, p.y);
  }
  return r;
}

// Separating-axis test of a convex polygon (points, segments included) against the closed
// rectangle: they are disjoint exactly when one of the rectangle's axes or one of the polygon's
// edge normals separates them.
bool touches(const std::vector<glm::dvec2>& poly, const Rect2& rect) {
  return test::polygonTouchesRect(poly, rect.x0, rect.y0, rect.x1, rect.y1);
}

// A tiling of the image: grid (W / nx, ...) when sizePx == 0, else square tiles of sizePx with
// partial ones at the right and bottom.
struct Tiling {
  int nx = 1, ny = 1, sizePx = 0;
};

std::vector<ScreenRect> tilesOf(const View& view, const Tiling& t) {
  std::vector<ScreenRect> tiles;
  const int w = view.widthPx(), h = view.heightPx();
  if (t.sizePx > 0) {
    for (int y = 0; y < h; y += t.sizePx) {
      for (int x = 0; x < w; x += t.sizePx) {
        tiles.push_back({static_cast<float>(x), static_cast<float>(y),
                         static_cast<float>(std::min(w, x + t.sizePx)),
                         static_cast<float>(std::min(h, y + t.sizePx))});
      }
    }
    return tiles;
  }
  for (int ty = 0; ty < t.ny; ++ty) {
    for (int tx = 0; tx < t.nx; ++tx) {
      tiles.push_back({static_cast<float>(tx * w / t.nx), static_cast<float>(ty * h / t.ny),
                       static_cast<float>((tx + 1) * w / t.nx),
                       static_cast<float>((ty + 1) * h / t.ny)});
    }
  }
  return tiles;
}

// Everything a frame's check needs: the faces' visible projections, conservative screen bounds
// standing in for face setup (one pixel wider than the projection each side, for `none`), and
// per tile the exact list of touching faces.
struct Truth {
  std::vector<ScreenRect> faceRects;
  std::vector<std::vector<int32_t>> touching;  // per tile, ascending
};

Truth truthOf(const TetMesh& mesh, const MeshTopology& topo, const View& view,
              const std::vector<ScreenRect>& tiles) {
  const double zMin = view.parallel() ? view.nearDepth() : std::max(view.nearDepth(), 1e-9);
  Truth truth;
  truth.touching.resize(tiles.size());
  for (std::size_t f = 0; f < topo.faces.size(); ++f) {
    const auto poly = visibleProjection(view, mesh, topo.faces[f], zMin);
    if (poly.empty()) {
      truth.faceRects.push_back({0, 0, 0, 0});
      continue;
    }
    const Rect2 b = boundsOf(poly);
    const auto clampF = [](double v) { return static_cast<float>(std::clamp(v, -1e7, 1e7)); };
    truth.faceRects.push_back({clampF(std::floor(b.x0) - 1), clampF(std::floor(b.y0) - 1),
                               clampF(std::floor(b.x1) + 2), clampF(std::floor(b.y1) + 2)});
    for (std::size_t t = 0; t < tiles.size(); ++t) {
      const Rect2 tile{tiles[t].x0, tiles[t].y0, tiles[t].x1, tiles[t].y1};
      if (b.x1 < tile.x0 || b.x0 > tile.x1 || b.y1 < tile.y0 || b.y0 > tile.y1) continue;
      if (touches(poly, tile)) truth.touching[t].push_back(static_cast<int32_t>(f));
    }
  }
  return truth;
}

struct Checked {
  std::size_t touching = 0;
  std::size_t returned = 0;
};

// Queries every tile; expects strictly ascending results that include every touching face.
Checked expectSuperset(const TetMesh& mesh, const MeshTopology& topo, const SpatialIndex& index,
                       const View& view, const Tiling& tiling) {
  const std::vector<ScreenRect> tiles = tilesOf(view, tiling);
  const Truth truth = truthOf(mesh, topo, view, tiles);
  Checked checked;
  std::vector<int32_t> faces;
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    index.query(ShaftQuery{view, tiles[t], truth.faceRects}, faces);
    const bool ascending = std::adjacent_find(faces.begin(), faces.end(), [](int32_t a, int32_t b) {
                             return a >= b;
                           }) == faces.end();
    EXPECT_TRUE(ascending) << "tile " << t << " not strictly ascending";
    if (!ascending) return checked;
    checked.returned += faces.size();
    checked.touching += truth.touching[t].size();
    for (const int32_t f : truth.touching[t]) {
      if (!std::binary_search(faces.begin(), faces.end(), f)) {
        ADD_FAILURE() << "face " << f << " touches tile " << t << " [" << tiles[t].x0 << ", "
                      << tiles[t].x1 << ") x [" << tiles[t].y0 << ", " << tiles[t].y1
                      << ") but was not returned";
        return checked;
      }
    }
  }
  return checked;
}

// Cameras around the mesh: random directions at the framing distance (perspective and
// parallel), one close enough that the near region cuts the mesh, one with a near depth.
std::vector<Camera> camerasAround(const TetMesh& mesh, unsigned seed, int count) {
  const Bounds3 bounds = meshBounds(mesh);
  const glm::dvec3 centre = 0.5 * (bounds.lo + bounds.hi);
  const double radius = 0.5 * glm::length(bounds.hi - bounds.lo);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Camera> cameras;
  for (int c = 0; c < count; ++c) {
    Camera camera = frameBounds(bounds);
    glm::dvec3 dir(unit(rng), unit(rng), unit(rng));
    if (glm::length(dir) < 1e-3) dir = {0, 0, 1};
    dir = glm::normalize(dir);
    const double distance = c == 2 ? 0.6 * radius : glm::length(camera.position - centre);
    camera.position = centre + distance * dir;
    camera.focalPoint = centre;
    camera.viewUp = std::fabs(dir.y) > 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    camera.parallelProjection = c % 2 == 1;
    camera.parallelScale = radius;
    if (c == 3) camera.nearDepth = 0.8 * distance;
    cameras.push_back(camera);
  }
  return cameras;
}

struct IndexCase {
  const char* index;
  const char* quality;  // bvh_quality, or nullptr for the default
};

struct LoadedMesh {
  TetMesh mesh;
  MeshTopology topology;
};

class SpatialIndexConformance : public ::testing::TestWithParam<IndexCase> {
 public:
  static void TearDownTestSuite() { realMeshes().clear(); }

 protected:
  // Real meshes are read once for the whole suite: every index is checked on the same data, and
  // reading Blunt Fin under ASan costs more than checking an index on it.
  static std::map<std::string, LoadedMesh>& realMeshes() {
    static std::map<std::string, LoadedMesh> meshes;
    return meshes;
  }
  template <class Read>
  static const LoadedMesh& realMesh(const std::string& key, Read read) {
    auto it = realMeshes().find(key);
    if (it == realMeshes().end()) {
      TetMesh mesh = read();
      MeshTopology topology = buildTopology(mesh);
      it = realMeshes().emplace(key, LoadedMesh{std::move(mesh), std::move(topology)}).first;
    }
    return it->second;
  }

  // Through the config path, as `--index` and the scene's render keys do.
  RenderOptions options() const {
    RenderOptions o;
    setRenderOption(o, "index", GetParam().index, "conformance");
    if (GetParam().quality != nullptr) {
      setRenderOption(o, "bvh_quality", GetParam().quality, "conformance");
    }
    return o;
  }
  std::unique_ptr<SpatialIndex> build(const TetMesh& mesh, const MeshTopology& topo) const {
    return makeSpatialIndex(mesh, topo, options().index);
  }

  void checkFromCameras(const TetMesh& mesh, unsigned seed, int cameras,
                        const std::vector<Tiling>& tilings, int widthPx, int heightPx) {
    checkFromCameras(mesh, buildTopology(mesh), seed, cameras, tilings, widthPx, heightPx);
  }
  void checkFromCameras(const TetMesh& mesh, const MeshTopology& topo, unsigned seed, int cameras,
                        const std::vector<Tiling>& tilings, int widthPx, int heightPx) {
    const auto index = build(mesh, topo);
    EXPECT_EQ(index->stats().kind, GetParam().index);
    int c = 0;
    for (const Camera& camera : camerasAround(mesh, seed, cameras)) {
      const View view(camera, widthPx, heightPx);
      for (const Tiling& tiling : tilings) {
        SCOPED_TRACE("camera " + std::to_string(c) + ", tiling " + std::to_string(tiling.nx) + "x" +
                     std::to_string(tiling.ny) + " size " + std::to_string(tiling.sizePx));
        const Checked checked = expectSuperset(mesh, topo, *index, view, tiling);
        EXPECT_GE(checked.returned, checked.touching);
        if (HasFailure()) return;
      }
      ++c;
    }
  }
};

// Random points in the unit cube and tets on random quadruples of them: overlapping cells of
// every shape and size, a mesh no generator would produce.
TetMesh randomTetSoup(unsigned seed, int vertices, int tets) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::uniform_int_distribution<int32_t> pick(0, vertices - 1);
  TetMesh mesh;
  for (int v = 0; v < vertices; ++v) mesh.positions.push_back({unit(rng), unit(rng), unit(rng)});
  while (static_cast<int>(mesh.tets.size()) < tets) {
    Tet t{pick(rng), pick(rng), pick(rng), pick(rng)};
    std::array<int32_t, 4> s = t;
    std::sort(s.begin(), s.end());
    if (std::adjacent_find(s.begin(), s.end()) == s.end()) mesh.tets.push_back(t);
  }
  std::vector<float> scalars;
  for (const glm::vec3& p : mesh.positions) scalars.push_back(p.x);
  mesh.fields.push_back({"x", scalars});
  return mesh;
}

TetMesh singleTet() {
  TetMesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  mesh.tets = {{0, 1, 2, 3}};
  mesh.fields.push_back({"scalar", {0, 1, 2, 3}});
  return mesh;
}

const std::vector<Tiling> kTilings{{1, 1, 0}, {4, 3, 0}, {8, 8, 0}, {0, 0, 13}};

TEST_P(SpatialIndexConformance, RandomMeshesFromSeveralCameras) {
  for (const unsigned seed : {11u, 12u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    checkFromCameras(randomTetSoup(seed, 300, 400), seed, 4, kTilings, 72, 56);
  }
}

TEST_P(SpatialIndexConformance, SubdividedBoxFromSeveralCameras) {
  const TetMesh mesh =
      subdivideMesh(makeBoxMesh({-1, -0.5, 0}, {1, 0.5, 2}, {3, 2, 4}, 5, 0.5, {0.1, 0, 0}), 1);
  checkFromCameras(mesh, 5, 4, kTilings, 64, 64);
}

TEST_P(SpatialIndexConformance, RealSpx) {
  VF_REAL_DATA_OR_SKIP(path, "spx/spx.off");
  const LoadedMesh& spx = realMesh("spx", [&] { return readOffMesh(path); });
  checkFromCameras(spx.mesh, spx.topology, 7, 4, {{12, 10, 0}}, 96, 80);
}

TEST_P(SpatialIndexConformance, RealBluntFin) {
  VF_REAL_DATA_OR_SKIP(xyz, "bluntfin/bluntfinxyz.bin");
  VF_REAL_DATA_OR_SKIP(q, "bluntfin/bluntfinq.bin");
  const LoadedMesh& fin = realMesh("bluntfin", [&] { return readPlot3dMesh(xyz, q, ""); });
  if (GetParam().quality != nullptr && std::string(GetParam().quality) == "high") {
    // Embree's spatial-split builder calls back per face and bin at every level: seconds on the
    // whole mesh's 381K faces. The first eighth of the cells (PLOT3D order: a contiguous block of
    // the grid, with the fin's curved wall) keeps the test short and the builder on real faces.
    TetMesh part;
    part.positions = fin.mesh.positions;
    part.fields = fin.mesh.fields;
    part.tets.assign(fin.mesh.tets.begin(), fin.mesh.tets.begin() + fin.mesh.tets.size() / 8);
    checkFromCameras(part, 9, 1, {{8, 8, 0}}, 64, 64);
    return;
  }
  checkFromCameras(fin.mesh, fin.topology, 9, 1, {{8, 8, 0}}, 64, 64);
}

TEST_P(SpatialIndexConformance, EmptyMeshReturnsNothing) {
  const TetMesh mesh;
  const MeshTopology topo = buildTopology(mesh);
  const auto index = build(mesh, topo);
  const View view(Camera{}, 16, 16);
  std::vector<int32_t> faces{7};
  index->query(ShaftQuery{view, {0, 0, 16, 16}, {}}, faces);
  EXPECT_TRUE(faces.empty());
  EXPECT_EQ(index->stats().leaves, 0u);
}

TEST_P(SpatialIndexConformance, SingleTet) {
  checkFromCameras(singleTet(), 3, 4, kTilings, 32, 32);
}

TEST_P(SpatialIndexConformance, OneHugeFaceCoversEveryTile) {
  const TetMesh mesh = singleTet();
  const MeshTopology topo = buildTopology(mesh);
  const auto index = build(mesh, topo);
  Camera camera;
  camera.position = {0.2, 0.2, 0.3};  // close above the face z = 0: it fills the view
  camera.focalPoint = {0.2, 0.2, 0.0};
  camera.viewAngleDeg = 60;
  const View view(camera, 48, 48);
  const Tiling tiling{6, 6, 0};
  const Checked checked = expectSuperset(mesh, topo, *index, view, tiling);
  // The face z = 0 touches all 36 tiles; the others too, or some of them.
  EXPECT_GE(checked.touching, 36u);
}

TEST_P(SpatialIndexConformance, FlatTets) {
  // Zero-volume tets: each tet's four vertices on its own random plane z = c.
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  TetMesh mesh;
  for (int t = 0; t < 60; ++t) {
    const float z = unit(rng);
    for (int k = 0; k < 4; ++k) mesh.positions.push_back({unit(rng), unit(rng), z});
    mesh.tets.push_back({4 * t, 4 * t + 1, 4 * t + 2, 4 * t + 3});
  }
  mesh.fields.push_back({"scalar", std::vector<float>(mesh.positions.size(), 0.5f)});
  checkFromCameras(mesh, 19, 4, kTilings, 48, 48);
}

TEST_P(SpatialIndexConformance, AllVerticesCoplanarIncludingEdgeOn) {
  TetMesh mesh = randomTetSoup(23, 100, 150);
  for (glm::vec3& p : mesh.positions) p.y = 0.25f;
  checkFromCameras(mesh, 29, 4, kTilings, 48, 48);
  // Seen edge-on, the whole mesh projects to one line.
  const MeshTopology topo = buildTopology(mesh);
  const auto index = build(mesh, topo);
  Camera camera;
  camera.position = {0.5, 0.25, 3.0};
  camera.focalPoint = {0.5, 0.25, 0.5};
  for (const bool parallel : {false, true}) {
    camera.parallelProjection = parallel;
    const Checked checked = expectSuperset(mesh, topo, *index, View(camera, 40, 40), {8, 8, 0});
    EXPECT_GT(checked.touching, 0u);
  }
}

TEST_P(SpatialIndexConformance, AllVerticesInOnePointTerminateWithBoundedMemory) {
  // 400 coincident vertices, 100 flat tets: no split can separate them.
  TetMesh mesh;
  mesh.positions.assign(400, glm::vec3(0.25f, -0.5f, 2.0f));
  for (int t = 0; t < 100; ++t) mesh.tets.push_back({4 * t, 4 * t + 1, 4 * t + 2, 4 * t + 3});
  mesh.fields.push_back({"scalar", std::vector<float>(400, 1.0f)});
  const MeshTopology topo = buildTopology(mesh);
  RenderOptions o = options();
  o.index.octree.leafCapacity = 1;  // the hardest case: every split is asked for
  o.index.octree.maxDepth = 30;
  const auto index = makeSpatialIndex(mesh, topo, o.index);
  EXPECT_LE(index->stats().bytes, kMaxBytesFixed + kMaxBytesPerFace * topo.faces.size());
  Camera camera;
  camera.position = {0.25, -0.5, 5.0};
  camera.focalPoint = {0.25, -0.5, 2.0};
  const View view(camera, 16, 16);
  const Checked checked = expectSuperset(mesh, topo, *index, view, {4, 4, 0});
  // The point projects to the image centre, a corner shared by four tiles.
  EXPECT_EQ(checked.touching, 4 * topo.faces.size());
}

TEST_P(SpatialIndexConformance, TilesThatSeeNothing) {
  const TetMesh mesh = randomTetSoup(31, 200, 250);
  const MeshTopology topo = buildTopology(mesh);
  const auto index = build(mesh, topo);
  // The mesh in one corner of a wide view: most tiles see nothing.
  Camera camera;
  camera.position = {3.0, 3.0, 4.0};
  camera.focalPoint = {2.5, 2.5, 0.5};
  camera.viewAngleDeg = 50;
  const Checked checked = expectSuperset(mesh, topo, *index, View(camera, 64, 64), {8, 8, 0});
  EXPECT_GT(checked.touching, 0u);
  // Wholly behind the camera: every index culls it completely (not required by the contract,
  // but each one tests depth against the near plane).
  camera.position = {0.5, 0.5, -1.0};
  camera.focalPoint = {0.5, 0.5, -3.0};
  const View behind(camera, 32, 32);
  const Truth truth = truthOf(mesh, topo, behind, tilesOf(behind, {4, 4, 0}));
  std::vector<int32_t> faces;
  index->query(ShaftQuery{behind, {0, 0, 32, 32}, truth.faceRects}, faces);
  EXPECT_TRUE(faces.empty()) << faces.size() << " faces behind the camera returned";
}

TEST_P(SpatialIndexConformance, CameraInsideTheMesh) {
  const TetMesh mesh = makeBoxMesh({-1, -1, -1}, {1, 1, 1}, {4, 4, 4}, 5, 0.5, {0, 0, 0});
  const MeshTopology topo = buildTopology(mesh);
  const auto index = build(mesh, topo);
  Camera camera;
  camera.position = {0.1, 0.05, 0.2};
  camera.focalPoint = {0.3, -0.2, -1.0};
  camera.viewAngleDeg = 70;
  for (const double nearDepth : {0.0, 0.4}) {
    camera.nearDepth = nearDepth;
    SCOPED_TRACE("near " + std::to_string(nearDepth));
    for (const Tiling& tiling : kTilings) {
      const Checked checked = expectSuperset(mesh, topo, *index, View(camera, 64, 64), tiling);
      EXPECT_GT(checked.touching, 0u);
    }
  }
}

SceneData sceneOf(TetMesh mesh) {
  SceneData data;
  auto shared = std::make_shared<const TetMesh>(std::move(mesh));
  data.topology = std::make_shared<const MeshTopology>(buildTopology(*shared));
  data.scalars = &shared->fields.at(0);
  data.bounds = meshBounds(*shared);
  data.mesh = std::move(shared);
  data.transferFunction =
      TransferFunction({{0.2, {0.1, 0.2, 0.9}}, {0.55, {0.9, 0.8, 0.1}}, {1.0, {0.9, 0.1, 0.1}}},
                       {{0.2, 0.05}, {0.45, 0.9}, {0.7, 0.2}, {1.0, 0.6}}, 0.5);
  return data;
}

std::unique_ptr<Renderer> zsweepWith(const SceneData& data, RenderOptions options) {
  options.method = MethodKind::ZSweep;
  options.tiles.tilesX = 4;
  options.tiles.tilesY = 3;
  RunStats stats;
  return makeRenderer(data, options, stats);
}

TEST_P(SpatialIndexConformance, ImagesMatchTheBruteForceIndexBitForBit) {
  const SceneData data = sceneOf(makeSpxStyleMesh());
  RenderOptions none;
  none.index.kind = IndexKind::None;
  const auto expectedRenderer = zsweepWith(data, none);
  const auto renderer = zsweepWith(data, options());
  int c = 0;
  for (const Camera& camera : camerasAround(*data.mesh, 41, 4)) {
    SCOPED_TRACE("camera " + std::to_string(c++));
    const View view(camera, 40, 32);
    RunStats stats;
    const Image expected = expectedRenderer->renderFrame(view, stats);
    const Image image = renderer->renderFrame(view, stats);
    ASSERT_EQ(image.pixels.size(), expected.pixels.size());
    float alpha = 0;
    for (const glm::vec4& p : expected.pixels) alpha += p.a;
    EXPECT_GT(alpha, 0.0f);  // something is drawn
    EXPECT_EQ(std::memcmp(image.pixels.data(), expected.pixels.data(),
                          image.pixels.size() * sizeof(glm::vec4)),
              0);
  }
}

INSTANTIATE_TEST_SUITE_P(Indexes, SpatialIndexConformance,
                         ::testing::Values(IndexCase{"octree", nullptr}, IndexCase{"bvh", nullptr},
                                           IndexCase{"bvh", "low"}, IndexCase{"bvh", "high"},
                                           IndexCase{"none", nullptr}),
                         [](const auto& param) {
                           return std::string(param.param.index) +
                                  (param.param.quality ? std::string("_") + param.param.quality
                                                       : std::string());
                         });

// The Embree-built hierarchy behind `bvh` (engine/embree.h): what the query relies on.
TEST(FaceBvh, NestedBoxesListEveryFace) {
  const TetMesh mesh = randomTetSoup(43, 400, 600);
  const MeshTopology topo = buildTopology(mesh);
  const EmbreeDevice device;
  for (const BvhQuality quality : {BvhQuality::Low, BvhQuality::Medium, BvhQuality::High}) {
    SCOPED_TRACE("quality " + std::to_string(static_cast<int>(quality)));
    FaceBvhOptions options;
    options.quality = quality;
    options.maxLeafSize = 4;
    options.minLeafSize = 1;
    const FaceBvh bvh = buildFaceBvh(device, mesh, topo, options);
    ASSERT_FALSE(bvh.nodes.empty());
    const auto inside = [](const FaceBvh::Node& outer, glm::vec3 lo, glm::vec3 hi) {
      return outer.lo.x <= lo.x && outer.lo.y <= lo.y && outer.lo.z <= lo.z && hi.x <= outer.hi.x &&
             hi.y <= outer.hi.y && hi.z <= outer.hi.z;
    };
    std::vector<int> listed(topo.faces.size(), 0);
    std::size_t leaves = 0;
    for (const FaceBvh::Node& node : bvh.nodes) {
      if (!node.leaf) {
        for (int c = 0; c < node.count; ++c) {
          const FaceBvh::Node& child = bvh.nodes.at(static_cast<std::size_t>(node.first + c));
          EXPECT_TRUE(inside(node, child.lo, child.hi));
        }
        continue;
      }
      ++leaves;
      EXPECT_LE(node.count, options.maxLeafSize);
      for (int k = node.first; k < node.first + node.count; ++k) {
        ++listed.at(static_cast<std::size_t>(bvh.faces.at(static_cast<std::size_t>(k))));
      }
    }
    EXPECT_EQ(leaves, bvh.leaves);
    for (std::size_t f = 0; f < topo.faces.size(); ++f) {
      // Spatial splits may list a face in several leaves (each holding a piece of it).
      if (bvh.mayRepeatFaces) {
        EXPECT_GE(listed[f], 1) << "face " << f;
      } else {
        EXPECT_EQ(listed[f], 1) << "face " << f;
      }
    }
    // Without splits each leaf box holds its faces whole.
    if (bvh.mayRepeatFaces) continue;
    for (const FaceBvh::Node& node : bvh.nodes) {
      if (!node.leaf) continue;
      for (int k = node.first; k < node.first + node.count; ++k) {
        const TriFace& t = topo.faces[static_cast<std::size_t>(bvh.faces[k])];
        for (const int32_t v : t) EXPECT_TRUE(inside(node, mesh.positions[v], mesh.positions[v]));
      }
    }
  }
}

TEST(FaceBvh, RejectsOptionsOutOfRange) {
  const TetMesh mesh = singleTet();
  const MeshTopology topo = buildTopology(mesh);
  const EmbreeDevice device;
  FaceBvhOptions options;
  options.maxLeafSize = 33;
  EXPECT_THROW(buildFaceBvh(device, mesh, topo, options), UsageError);
  options = {};
  options.maxBranchingFactor = 1;
  EXPECT_THROW(buildFaceBvh(device, mesh, topo, options), UsageError);
}

}  // namespace
}  // namespace vf
