#include "passes/render_methods.h"

#include "engine/error.h"
#include "passes/methods.h"

namespace vf {

Image Renderer::renderTiles(const View&, const std::vector<ImageTile>&, RunStats&) const {
  throw UsageError(
      "this render method renders whole frames only (a share of the frame's tiles: "
      "zsweep and bricks)");
}

std::size_t renderFootprintBytes(const SceneData& data, const Renderer& renderer, int framesHeld,
                                 int widthPx, int heightPx) {
  std::size_t bytes = renderer.setupBytes();
  if (data.mesh) bytes += data.mesh->bytes();
  if (data.topology) bytes += data.topology->bytes();
  if (data.volume) bytes += data.volume->bytes();
  return bytes + static_cast<std::size_t>(framesHeld) * static_cast<std::size_t>(widthPx) *
                     static_cast<std::size_t>(heightPx) * sizeof(glm::vec4);
}

std::unique_ptr<Renderer> makeRenderer(const SceneData& data, const RenderOptions& options,
                                       RunStats& setupStats) {
  const bool isMesh = data.mesh != nullptr;
  checkOptionsRead(options, isMesh ? DataKind::Mesh : DataKind::Volume);
  switch (options.method) {
    case MethodKind::ZSweep:
      if (!isMesh)
        throw UsageError("method 'zsweep' renders tetrahedral meshes; use 'bricks' for volumes");
      return makeZSweepRenderer(data, options, setupStats);
    case MethodKind::Raycast:
      if (!isMesh)
        throw UsageError("method 'raycast' renders tetrahedral meshes; use 'bricks' for volumes");
      return makeRaycastRenderer(data, options, setupStats);
    case MethodKind::Reference:
      return makeReferenceRenderer(data, options, setupStats);
    case MethodKind::Bricks:
      if (isMesh) throw UsageError("method 'bricks' renders rectilinear volumes");
      return makeBricksRenderer(data, options, setupStats);
  }
  throw UsageError("unknown render method");
}

}  // namespace vf
