#pragma once
// Per-method renderer constructors, called only by the factory in render_methods.cpp.
#include <memory>

#include "engine/renderer.h"

namespace vf {

std::unique_ptr<Renderer> makeZSweepRenderer(const SceneData& data, const RenderOptions& options,
                                             RunStats& setupStats);
std::unique_ptr<Renderer> makeReferenceRenderer(const SceneData& data, const RenderOptions& options,
                                                RunStats& setupStats);
std::unique_ptr<Renderer> makeRaycastRenderer(const SceneData& data, const RenderOptions& options,
                                              RunStats& setupStats);
// The exact reference for volumes (passes/reference/volume_reference.cpp); makeReferenceRenderer
// forwards to it when the scene holds a volume.
std::unique_ptr<Renderer> makeVolumeReferenceRenderer(const SceneData& data,
                                                      const RenderOptions& options,
                                                      RunStats& setupStats);
std::unique_ptr<Renderer> makeBricksRenderer(const SceneData& data, const RenderOptions& options,
                                             RunStats& setupStats);

}  // namespace vf
