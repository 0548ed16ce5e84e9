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
// Runs a shell command line and collects what it prints.
CommandResult runCommand(const std::string& command);
// Runs the built `volflow` command with the given argument string (shell-quoted by the caller).
CommandResult runVolflow(const std::string& arguments);

}  // namespace vf::test

namespace vf::test {
// Whether the environment variable is set to 1: the CI (scripts/test.sh) sets VF_REQUIRE_DATA and
// VF_REQUIRE_PEERS so that what it cannot run fails instead of passing as a skip.
bool requiredByEnvironment(const char* variable);
}  // namespace vf::test

// Skips the current test with a clear message when the real dataset is missing; fails instead
// under VF_REQUIRE_DATA=1.
#define VF_REAL_DATA_OR_SKIP(var, relative)                                               \
  const auto var##Opt = ::vf::test::realDataPath(relative);                               \
  if (!var##Opt) {                                                                        \
    if (::vf::test::requiredByEnvironment("VF_REQUIRE_DATA"))                             \
      FAIL() << "real data absent (VF_REQUIRE_DATA=1): ../shared/data/real/" << relative; \
    GTEST_SKIP() << "real data absent: ../shared/data/real/" << relative;                 \
  }                                                                                       \
  const std::filesystem::path var = *var##Opt
