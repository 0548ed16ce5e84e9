#pragma once
// The one factory for render methods. It lives in passes/ because every method does: a caller
// of makeRenderer depends on passes/, and includes this header to say so.
#include <cstddef>
#include <memory>

#include "engine/render_options.h"
#include "engine/renderer.h"
#include "engine/stats.h"

namespace vf {

// Checks that the chosen method reads every option that was set by key (checkOptionsRead) and fits
// the data (a UsageError otherwise), then does the method's view-independent setup (spatial
// index, bricks) and records its time in setupStats.
std::unique_ptr<Renderer> makeRenderer(const SceneData& data, const RenderOptions& options,
                                       RunStats& setupStats);

// What rendering holds at once: the data (mesh and topology, or voxels), what the renderer's
// setup built (Renderer::setupBytes) and framesHeld float RGBA images of the frame's size.
// --max-memory is checked against it before the first frame.
std::size_t renderFootprintBytes(const SceneData& data, const Renderer& renderer, int framesHeld,
                                 int widthPx, int heightPx);

}  // namespace vf
