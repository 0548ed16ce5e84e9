#pragma once
// Helpers shared by the tests: paths to real data (skipped with a message when absent), running
// the volflow command, temporary folders.
#include <filesystem>
#include <optional>
#include <string>

#include <gtest/gtest.h>

namespace vf::test {

// ../shared/data/real/<relative> from the repo root, or nullopt if ../shared is absent.
std::optional<std::filesystem::path> realDataPath(const std::string& relative);

// A fresh, empty folder for one test, inside a folder unique to the test process (mkdtemp under
// the system temp folder) that is removed when the process ends.
std::filesystem::path scratchDir(const std::string& name);

struct CommandResult {
  int exitCode = -1;
  std::string output;  // stdout and stderr together
};
// Runs the built `volflow` command with the given argument string (shell-quoted by the caller).
CommandResult runVolflow(const std::string& arguments);

}  // namespace vf::test

// Skips the current test with a clear message when the real dataset is missing.
#define VF_REAL_DATA_OR_SKIP(var, relative)                                            \
  const auto var##Opt = ::vf::test::realDataPath(relative);                            \
  if (!var##Opt) GTEST_SKIP() << "real data absent: ../shared/data/real/" << relative; \
  const std::filesystem::path var = *var##Opt
