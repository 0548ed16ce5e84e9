#pragma once
// Subcommands of `volflow`. Each registers itself on the root app; its callback does the work and
// throws vf::DataError / vf::UsageError, which main() reports as exit code 1 / 2.
#include <CLI/CLI.hpp>

namespace vf::app {

void addRenderCommand(CLI::App& root);
void addCompareCommand(CLI::App& root);
void addInfoCommand(CLI::App& root);
void addMeshCommand(CLI::App& root);
void addBenchCommand(CLI::App& root);

}  // namespace vf::app
