#include "apps/commands.h"
#include "engine/error.h"

namespace vf::app {

void addBenchCommand(CLI::App& root) {
  auto* sub = root.add_subcommand("bench", "bench (being built)");
  sub->callback([] { throw UsageError("'bench' is not built yet"); });
}

}  // namespace vf::app
