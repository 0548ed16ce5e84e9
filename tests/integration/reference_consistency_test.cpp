// The reference renderer's own consistency: screen binning drops no cell a ray can cross, and the
// image does not depend on the number of threads (bit for bit).
#include <gtest/gtest.h>

#include <memory>
#include <numeric>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "datasets/generators.h"
#include "datasets/mesh_io.h"
#include "datasets/scene_loader.h"
#include "engine/renderer.h"
#include "engine/threads.h"
#include "passes/reference/reference_passes.h"
#include "passes/render_methods.h"
#include "tests/support/test_support.h"

namespace vf {
namespace {

struct Fixture {
  std::shared_ptr<const TetMesh> mesh;
  detail::ReferenceMesh reference;
  TransferFunction tf;
};

std::unique_ptr<Fixture> makeFixture(TetMesh mesh) {
  auto f = std::make_unique<Fixture>();
  f->mesh = std::make_shared<const TetMesh>(std::move(mesh));
  f->reference.mesh = f->mesh.get();
  const auto& values = f->mesh->fields[0].values;
  for (std::size_t v = 0; v < f->mesh->positions.size(); ++v) {
    f->reference.positions.emplace_back(f->mesh->positions[v]);
    f->reference.scalars.push_back(values[v]);
  }
  f->reference.boundsLo = f->reference.boundsHi = f->reference.positions[0];
  for (const auto& p : f->reference.positions) {
    f->reference.boundsLo = glm::min(f->reference.boundsLo, p);
    f->reference.boundsHi = glm::max(f->reference.boundsHi, p);
  }
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  f->tf = TransferFunction::makeDefault(*lo, *hi, 0.1);
  return f;
}

Image trace(const Fixture& f, const View& view, const detail::CellBins& bins) {
  Image image(view.widthPx(), view.heightPx());
  const detail::ReferenceTransfer transfer(f.tf);
  const detail::TraceContext context{&f.reference, &view, &bins, &transfer};
  detail::TraceScratch scratch;
  for (int by = 0; by < bins.binsY; ++by) {
    for (int bx = 0; bx < bins.binsX; ++bx) detail::traceBin(context, bx, by, scratch, image);
  }
  return image;
}

// Every cell tested by every pixel: no culling at all.
detail::CellBins unculled(const Fixture& f, const View& view) {
  detail::CellBins bins;
  bins.binSizePx = 8;
  bins.binsX = (view.widthPx() + 7) / 8;
  bins.binsY = (view.heightPx() + 7) / 8;
  bins.offsets.assign(static_cast<std::size_t>(bins.binsX) * bins.binsY + 1, 0);
  bins.everywhere.resize(f.mesh->tets.size());
  std::iota(bins.everywhere.begin(), bins.everywhere.end(), 0);
  return bins;
}

void expectBinningLosesNothing(const Fixture& f, const Camera& camera) {
  const View view(camera, 32, 32);
  const Image binned = trace(f, view, detail::binCells(f.reference, view, 8));
  const Image all = trace(f, view, unculled(f, view));
  EXPECT_EQ(binned.pixels, all.pixels);
  float maxAlpha = 0;
  for (const auto& p : binned.pixels) maxAlpha = std::max(maxAlpha, p.a);
  EXPECT_GT(maxAlpha, 0.05f);  // the mesh is in view
}

TEST(ReferenceConsistency, BinningDropsNoCellOnTheBuiltInMesh) {
  const auto f = makeFixture(makeSpxStyleMesh());
  Camera perspective = *builtInScene().camera;
  expectBinningLosesNothing(*f, perspective);
  Camera parallel = perspective;
  parallel.parallelProjection = true;
  parallel.parallelScale = 0.5 * glm::length(f->reference.boundsHi - f->reference.boundsLo);
  expectBinningLosesNothing(*f, parallel);
  // The eye inside the mesh's bounds, looking through it.
  Camera inside = perspective;
  inside.position = 0.5 * (f->reference.boundsLo + f->reference.boundsHi);
  inside.focalPoint = inside.position + (perspective.focalPoint - perspective.position);
  inside.viewAngleDeg = 90;
  expectBinningLosesNothing(*f, inside);
}

TEST(ReferenceConsistency, RealSpxBinningDropsNoCell) {
  VF_REAL_DATA_OR_SKIP(path, "spx/spx.off");
  const auto f = makeFixture(readOffMesh(path));
  Camera camera = frameBounds({f->reference.boundsLo, f->reference.boundsHi});
  expectBinningLosesNothing(*f, camera);
}

TEST(ReferenceConsistency, ImageIndependentOfThreadCount) {
  SceneData data;
  auto mesh = std::make_shared<const TetMesh>(makeSpxStyleMesh());
  data.topology = std::make_shared<const MeshTopology>(buildTopology(*mesh));
  data.scalars = &mesh->fields[0];
  data.mesh = mesh;
  data.transferFunction = TransferFunction::makeDefault(0.2, 1.0, 0.2);
  RenderOptions options;
  options.method = MethodKind::Reference;
  const View view(*builtInScene().camera, 40, 40);
  Image images[2];
  for (int threads : {1, 2}) {
    const ThreadLimit limit(threads);
    RunStats stats;
    images[threads - 1] = makeRenderer(data, options, stats)->renderFrame(view, stats);
  }
  EXPECT_EQ(images[0].pixels, images[1].pixels);
}

}  // namespace
}  // namespace vf
