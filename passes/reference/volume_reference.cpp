#include "engine/error.h"
#include "passes/methods.h"

namespace vf {

std::unique_ptr<Renderer> makeVolumeReferenceRenderer(const SceneData&, const RenderOptions&,
                                                      RunStats&) {
  throw UsageError("the volume reference is not built yet");
}

}  // namespace vf
