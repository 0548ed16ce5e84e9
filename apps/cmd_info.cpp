#include "apps/commands.h"
#include "engine/error.h"

namespace vf::app {

void addInfoCommand(CLI::App& root) {
  auto* sub = root.add_subcommand("info", "info (being built)");
  sub->callback([] { throw UsageError("'info' is not built yet"); });
}

}  // namespace vf::app
