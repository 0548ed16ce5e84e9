#include "engine/error.h"
#include "passes/methods.h"

namespace vf {

std::unique_ptr<Renderer> makeRaycastRenderer(const SceneData&, const RenderOptions&, RunStats&) {
  throw UsageError("method 'raycast' is not built yet");
}

}  // namespace vf
