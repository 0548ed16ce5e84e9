#include "engine/error.h"
#include "passes/methods.h"

namespace vf {

std::unique_ptr<Renderer> makeBricksRenderer(const SceneData&, const RenderOptions&, RunStats&) {
  throw UsageError("method 'bricks' is not built yet");
}

}  // namespace vf
