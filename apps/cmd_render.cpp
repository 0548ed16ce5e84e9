#include "apps/commands.h"
#include "engine/error.h"

namespace vf::app {

void addRenderCommand(CLI::App& root) {
  auto* sub = root.add_subcommand("render", "render (being built)");
  sub->callback([] { throw UsageError("'render' is not built yet"); });
}

}  // namespace vf::app
