#pragma once
// A frame across ranks, in two steps: each rank renders its share (a local step that may fail;
// the caller then checks the phase on every rank), then the ranks assemble the frame on rank 0
// (collective).
//  - image mode: every rank holds the whole scene and renders a share of the frame's tiles,
//    dealt by predicted cost (image_mode.cpp);
//  - data mode (volumes): every rank holds a box of whole bricks of a k-d split; the sub-images
//    are composited in visibility order (data_mode.cpp);
//  - data mode (meshes): every rank holds the cells that meet its box of a k-d split over the
//    cells' centroids and renders them clipped to the box (mesh_data_mode.cpp).
#include <cstdint>
#include <functional>
#include <memory>

#include "datasets/volume_io.h"
#include "distributed/communicator.h"
#include "engine/image.h"
#include "engine/mesh.h"
#include "engine/render_options.h"
#include "engine/renderer.h"
#include "engine/scene.h"
#include "engine/stats.h"

namespace vf::dist {

class RankRenderer {
 public:
  virtual ~RankRenderer() = default;
  // This rank's share of the frame.
  virtual void renderShare(const View& view, RunStats& stats) = 0;
  // Collective: rank 0 returns the frame, the others an empty Image. Adds "composite" seconds.
  virtual Image assemble(Communicator& comm, RunStats& stats) = 0;
};

// Image mode over a renderer of the whole scene (the same on every rank). `data` predicts the
// tiles' costs for the first frame; later frames deal by the costs measured in the frame before.
std::unique_ptr<RankRenderer> makeImageModeRenderer(const Communicator& comm,
                                                    std::shared_ptr<const Renderer> renderer,
                                                    const SceneData& data,
                                                    const RenderOptions& options);

// Data mode. Collective: the brick grid is split into one box per rank, and every rank gets
// its box of voxels (with the halo) and the transfer function; `bounds` and `transferFunction` of
// `shared` are filled in on every rank. The voxels come from the file on every rank when rank 0
// has a `boxReader` (every rank reads a slab for the bricks' weights and the value range, then
// its box), else from rank 0's loaded volume (`rootData`), which it cuts and sends. Checks its
// phases on every rank ("distribute", "survey", "read", "setup").
struct DataModeInput {
  const SceneData* rootData = nullptr;         // rank 0, when it read the whole volume
  const VolumeBoxReader* boxReader = nullptr;  // every rank, for a file read in parts
  const Scene* scene = nullptr;                // the transfer function of a volume read in parts
};
struct DataModeSetup {
  std::unique_ptr<RankRenderer> renderer;
  SceneData shared;                  // bounds and transfer function only (no voxels)
  std::int64_t rankVolumeBytes = 0;  // the voxels this rank holds
  std::int64_t fileBytesRead = 0;    // read in parts: the bytes this rank read from the file
  std::int64_t voxels = 0;           // of the whole volume
};
DataModeSetup setUpDataMode(Communicator& comm, const DataModeInput& input,
                            const RenderOptions& options, RunStats& setupStats);

// Data mode for meshes, loading: this rank's share of the cells, with only the scene's field:
// the pieces of a .pvtu dealt to it (pieces [K r / N, K (r + 1) / N)), or for a single file (or
// the built-in mesh) the whole mesh on rank 0 and nothing on the others. Checks that the options
// are the mesh method's, and --max-memory against the files it reads.
TetMesh loadMeshShare(const Communicator& comm, const Scene& scene, bool builtInScene,
                      const RenderOptions& options);

// Data mode for meshes, collective: splits space by the shares' centroids, each weighing its
// cells' cost in the first frame's view (firstView of the whole mesh's bounds: the projected
// area of the cell, plus a fixed part), sends every cell to the ranks whose boxes its bounds
// meet, and builds each rank's clipped renderer. Checks its phases on every rank ("distribute",
// "setup"); --max-memory applies to each rank's cells.
struct MeshDataModeSetup {
  std::unique_ptr<RankRenderer> renderer;
  SceneData shared;                // the whole mesh's bounds and transfer function only
  std::int64_t cellsOwned = 0;     // cells whose centroid lies in this rank's box
  std::int64_t cellsHeld = 0;      // with the duplicated cells that cross into the box
  std::int64_t bytesReceived = 0;  // cells from other ranks
  std::int64_t totalCells = 0;     // the whole mesh
};
MeshDataModeSetup setUpMeshDataMode(Communicator& comm, TetMesh share, const Scene& scene,
                                    const RenderOptions& options,
                                    const std::function<View(const Bounds3&)>& firstView,
                                    RunStats& setupStats);

}  // namespace vf::dist
