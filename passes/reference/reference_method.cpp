// `--method reference`: the independent reference for tetrahedral meshes (passes/reference/
// README.md). Setup converts the mesh to double once; each frame bins the cells on screen and
// traces every pixel, bins in parallel over oneTBB workers.
#include <algorithm>

#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/parallel_for.h>
#include <glm/common.hpp>

#include "engine/error.h"
#include "engine/threads.h"
#include "passes/methods.h"
#include "passes/reference/reference_passes.h"

namespace vf {
namespace {

// Screen bins of 8 x 8 pixels: small enough that a bin's cell list is close to the cells each of
// its pixels really crosses, large enough that a cell lands in few bins.
constexpr int kBinSizePx = 8;

class ReferenceRenderer final : public Renderer {
 public:
  ReferenceRenderer(const SceneData& data, const RenderOptions& options, RunStats& setupStats)
      : data_(data), transfer_(data.transferFunction) {
    if (options.integrator.kind != IntegratorKind::Exact) {
      throw UsageError(std::string("method 'reference' integrates with its own quadrature; ") +
                       "--integrator " + toString(options.integrator.kind) +
                       " applies to zsweep and raycast");
    }
    const Stopwatch watch;
    const TetMesh& mesh = *data.mesh;
    const ScalarField& field = data.scalars != nullptr ? *data.scalars : mesh.field("");
    if (field.values.size() != mesh.positions.size()) {
      throw DataError("field '" + field.name + "': " + std::to_string(field.values.size()) +
                      " values for " + std::to_string(mesh.positions.size()) + " vertices");
    }
    for (const Tet& tet : mesh.tets) {
      for (const int32_t v : tet) {
        if (v < 0 || static_cast<std::size_t>(v) >= mesh.positions.size()) {
          throw DataError("a tet refers to vertex " + std::to_string(v) + " of " +
                          std::to_string(mesh.positions.size()));
        }
      }
    }
    mesh_.mesh = data.mesh.get();
    mesh_.positions.resize(mesh.positions.size());
    mesh_.scalars.resize(mesh.positions.size());
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
      mesh_.positions[v] = glm::dvec3(mesh.positions[v]);
      mesh_.scalars[v] = field.values[v];
    }
    if (!mesh_.positions.empty()) {
      mesh_.boundsLo = mesh_.boundsHi = mesh_.positions[0];
      for (const glm::dvec3& p : mesh_.positions) {
        mesh_.boundsLo = glm::min(mesh_.boundsLo, p);
        mesh_.boundsHi = glm::max(mesh_.boundsHi, p);
      }
    }
    setupStats.add("reference_setup", watch.seconds());
    setupStats.count("tets", static_cast<int64_t>(mesh.tets.size()));
  }

  Image renderFrame(const View& view, RunStats& stats) const override {
    Image image(view.widthPx(), view.heightPx());
    if (mesh_.positions.empty()) return image;

    Stopwatch watch;
    const detail::CellBins bins = detail::binCells(mesh_, view, kBinSizePx);
    stats.add("cell_setup", watch.seconds());
    stats.count("cells_binned", static_cast<int64_t>(bins.cells.size()));
    stats.count("cells_everywhere", static_cast<int64_t>(bins.everywhere.size()));

    const detail::TraceContext context{&mesh_, &view, &bins, &transfer_};
    PerThread<detail::TraceScratch> scratch;
    watch = Stopwatch();
    oneapi::tbb::parallel_for(oneapi::tbb::blocked_range2d<int>(0, bins.binsY, 1, 0, bins.binsX, 1),
                              [&](const oneapi::tbb::blocked_range2d<int>& r) {
                                detail::TraceScratch& local = scratch.local();
                                if (local.worker < 0) local.worker = workerIndex();
                                const Stopwatch busy;
                                for (int by = r.rows().begin(); by != r.rows().end(); ++by) {
                                  for (int bx = r.cols().begin(); bx != r.cols().end(); ++bx) {
                                    detail::traceBin(context, bx, by, local, image);
                                  }
                                }
                                local.busySeconds += busy.seconds();
                              });
    stats.add("trace", watch.seconds());
    scratch.forEach([&](detail::TraceScratch& local) {
      stats.count("segments", local.chords);  // chords integrated
      stats.count("intervals", local.intervals);
      if (local.worker < 0) return;
      if (stats.threadBusySeconds.size() <= static_cast<std::size_t>(local.worker)) {
        stats.threadBusySeconds.resize(local.worker + 1, 0.0);
      }
      stats.threadBusySeconds[local.worker] += local.busySeconds;
    });
    stats.count("pixels", static_cast<int64_t>(view.widthPx()) * view.heightPx());
    return image;
  }

  // The double-precision copies of positions and scalars (the view's cell bins are per frame).
  std::size_t setupBytes() const override {
    return mesh_.positions.size() * sizeof(glm::dvec3) + mesh_.scalars.size() * sizeof(double);
  }

 private:
  SceneData data_;
  detail::ReferenceMesh mesh_;
  detail::ReferenceTransfer transfer_;
};

}  // namespace

std::unique_ptr<Renderer> makeReferenceRenderer(const SceneData& data, const RenderOptions& options,
                                                RunStats& setupStats) {
  if (data.volume) return makeVolumeReferenceRenderer(data, options, setupStats);
  if (!data.mesh) throw DataError("method 'reference': the scene has neither a mesh nor a volume");
  return std::make_unique<ReferenceRenderer>(data, options, setupStats);
}

}  // namespace vf
