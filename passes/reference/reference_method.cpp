#include "engine/error.h"
#include "passes/methods.h"

namespace vf {

std::unique_ptr<Renderer> makeReferenceRenderer(const SceneData&, const RenderOptions&, RunStats&) {
  throw UsageError("method 'reference' is not built yet");
}

}  // namespace vf
