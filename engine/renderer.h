#pragma once
// Render methods: view-independent setup once, then frames.
#include <cstddef>
#include <memory>
#include <vector>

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

// A half-open pixel rectangle [x0, x1) x [y0, y1) of a frame.
struct ImageTile {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

// The frame cut into the options' tile grid (tilesX x tilesY, or square tiles of tileSizePx), row
// by row: the one tiling of the tile methods (zsweep) and of the ranks' tile deals.
std::vector<ImageTile> frameTileGrid(int widthPx, int heightPx, const TileOptions& options);

class Renderer {
 public:
  virtual ~Renderer() = default;
  // Renders one frame with the threads of the calling arena. Adds per-phase times and counts to
  // stats. Must not depend on the thread count or scheduling (bit for bit).
  virtual Image renderFrame(const View& view, RunStats& stats) const = 0;
  // Renders only the pixels of `tiles` (disjoint rectangles inside the frame, rendered in the
  // given order, e.g. costliest first); the other pixels are transparent. Every pixel of a tile
  // is bit for bit the pixel renderFrame gives, so ranks can share a frame's tiles. Throws
  // UsageError for a method that cannot render a part of the frame.
  virtual Image renderTiles(const View& view, const std::vector<ImageTile>& tiles,
                            RunStats& stats) const;
  // Bytes of what setup built and every frame reads, beyond the SceneData (index, BVH, bricks,
  // integrator tables, per-cell copies). Counted against --max-memory.
  virtual std::size_t setupBytes() const = 0;
};

// The factory, makeRenderer, is in passes/render_methods.h.

}  // namespace vf
