#include "engine/error.h"
#include "passes/methods.h"

namespace vf {

std::unique_ptr<Renderer> makeZSweepRenderer(const SceneData&, const RenderOptions&, RunStats&) {
  throw UsageError("method 'zsweep' is not built yet");
}

}  // namespace vf
