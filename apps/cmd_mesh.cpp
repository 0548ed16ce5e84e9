#include "apps/commands.h"
#include "engine/error.h"

namespace vf::app {

void addMeshCommand(CLI::App& root) {
  auto* sub = root.add_subcommand("mesh", "mesh (being built)");
  sub->callback([] { throw UsageError("'mesh' is not built yet"); });
}

}  // namespace vf::app
