#include "tests/support/test_support.h"

#include <stdlib.h>
#include <sys/wait.h>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <system_error>

namespace vf::test {

bool requiredByEnvironment(const char* variable) {
  const char* value = std::getenv(variable);
  return value != nullptr && std::string(value) == "1";
}

std::optional<std::filesystem::path> realDataPath(const std::string& relative) {
  const auto path =
      std::filesystem::path(VF_SOURCE_DIR) / ".." / "shared" / "data" / "real" / relative;
  if (!std::filesystem::exists(path)) return std::nullopt;
  return path;
}

namespace {

// This process's own folder under the system temp folder (mkdtemp: unique even when several
// checkouts test at once), removed with everything in it when the process ends.
class ScratchRoot {
 public:
  ScratchRoot() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "volflow-tests-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) {
      throw std::system_error(errno, std::generic_category(), "mkdtemp " + pattern);
    }
    path_ = pattern;
  }
  ~ScratchRoot() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchRoot(const ScratchRoot&) = delete;
  ScratchRoot& operator=(const ScratchRoot&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace

std::filesystem::path scratchDir(const std::string& name) {
  static const ScratchRoot root;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string leaf = name;
  if (info != nullptr)
    leaf = std::string(info->test_suite_name()) + "." + info->name() + "." + name;
  for (char& c : leaf) {
    if (c == '/') c = '_';
  }
  const auto dir = root.path() / leaf;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

CommandResult runVolflow(const std::string& arguments) {
  return runCommand(std::string("\"") + VF_VOLFLOW_EXE + "\" " + arguments + " 2>&1");
}

CommandResult runCommand(const std::string& command) {
  CommandResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace vf::test
