#pragma once
// Render methods: view-independent setup once, then frames.
#include <memory>

#include "engine/camera.h"
#include "engine/image.h"
#include "engine/mesh.h"
#include "engine/render_options.h"
#include "engine/stats.h"
#include "engine/transfer_function.h"
#include "engine/volume.h"

namespace vf {

// The data a renderer draws: a mesh with its topology and chosen scalar field, or a volume.
struct SceneData {
  std::shared_ptr<const TetMesh> mesh;
  std::shared_ptr<const MeshTopology> topology;
  const ScalarField* scalars = nullptr;  // points into *mesh
  std::shared_ptr<const Volume> volume;
  TransferFunction transferFunction;
  Bounds3 bounds;
};

class Renderer {
 public:
  virtual ~Renderer() = default;
  // Renders one frame with the threads of the calling arena. Adds per-phase times and counts to
  // stats. Must not depend on the thread count or scheduling (bit for bit).
  virtual Image renderFrame(const View& view, RunStats& stats) const = 0;
};

// The factory, makeRenderer, is in passes/render_methods.h.

}  // namespace vf
