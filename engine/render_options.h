#pragma once
// Typed render options. Strings become enums only in render_options.cpp (the config boundary).
#include <cstddef>
#include <string>
#include <string_view>

namespace vf {

enum class MethodKind { ZSweep, Reference, Raycast, Bricks };
enum class IndexKind { Octree, Bvh, None };
enum class IntegratorKind { Exact, Partial, Preintegrated, Midpoint };
enum class BlendSchedule { Pipeline, Tree };
enum class BvhQuality { Low, Medium, High };

struct IntegratorOptions {
  IntegratorKind kind = IntegratorKind::Exact;
  int partialTableSize = 256;        // Psi table entries per axis (partial)
  int preintegratedTableSize = 128;  // entries per axis of the 3-D table (preintegrated)
};

struct OctreeOptions {
  int leafCapacity = 64;  // vertices per leaf before it splits
  int maxDepth = 12;
};

struct RenderOptions {
  MethodKind method = MethodKind::ZSweep;
  IndexKind index = IndexKind::Octree;
  IntegratorOptions integrator;
  OctreeOptions octree;
  BvhQuality bvhQuality = BvhQuality::Medium;
  int tilesX = 16;  // tile grid (ZSWEEP, raycast)
  int tilesY = 16;
  int tileSizePx = 0;  // when > 0, overrides the grid: square tiles of this size
  int threads = 0;     // 0: all cores
  bool earlyCompositing = true;
  // ZSWEEP leaves out the cells whose light moves no pixel channel by more than
  // transparentError in all (0: only cells of exactly zero extinction, which move no bit).
  bool skipTransparentCells = true;
  double transparentError = 1e-6;
  double earlyTerminationAlpha = 1.0;  // raycast stops a ray at this accumulated alpha
  int bricksX = 2, bricksY = 2, bricksZ = 2;
  double stepVoxels = 1.0;  // volume sample step in voxels
  BlendSchedule blend = BlendSchedule::Pipeline;
  bool brickHalo = true;           // debug switch for the stability tests
  bool vectorSpans = true;         // debug switch: false keeps ZSWEEP's row spans scalar
  std::size_t maxMemoryBytes = 0;  // max_memory: loaders and renderers refuse more (0: no limit)
};

// Set one option from its textual key and value (scene "render" keys and CLI flags share these
// names: method, index, integrator, tiles "16x16", tile_size, threads, early_compositing,
// skip_transparent, transparent_error, early_termination, bricks "2x2x2", step, blend, bvh_quality,
// octree_leaf_capacity, octree_max_depth, partial_table_size, preintegrated_table_size, brick_halo,
// vector_spans,
// max_memory "2G"). Throws DataError "<where>: key '<key>': ..." for an unknown key or a bad value.
void setRenderOption(RenderOptions& options, std::string_view key, std::string_view value,
                     const std::string& where);

const char* toString(MethodKind kind);
const char* toString(IndexKind kind);
const char* toString(IntegratorKind kind);
const char* toString(BlendSchedule kind);

}  // namespace vf
