#include "apps/commands.h"
#include "engine/error.h"

namespace vf::app {

void addCompareCommand(CLI::App& root) {
  auto* sub = root.add_subcommand("compare", "compare (being built)");
  sub->callback([] { throw UsageError("'compare' is not built yet"); });
}

}  // namespace vf::app
