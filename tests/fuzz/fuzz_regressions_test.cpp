// Feeds every file in tests/fuzz/regressions/<family>/ (inputs that once crashed a reader) and the
// seed corpus in tests/fuzz/corpus/<family>/ to the same entries the libFuzzer targets use: each
// must end normally or with a DataError, in every build (no libFuzzer needed).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "tests/fuzz/fuzz_entries.h"

namespace vf::fuzz {
namespace {

namespace fs = std::filesystem;

int feedFolder(const Family& family, const fs::path& folder) {
  if (!fs::is_directory(folder)) return 0;
  int fed = 0;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
    SCOPED_TRACE(entry.path().string());
    EXPECT_NO_THROW(
        runOne(family.entry, reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
    ++fed;
  }
  return fed;
}

TEST(FuzzRegressions, EveryRegressionAndSeedIsHandled) {
  const fs::path root = fs::path(VF_SOURCE_DIR) / "tests" / "fuzz";
  for (const Family& family : families()) {
    const int seeds = feedFolder(family, root / "corpus" / family.name);
    feedFolder(family, root / "regressions" / family.name);
    EXPECT_GT(seeds, 0) << "no seed corpus for " << family.name;
  }
}

TEST(FuzzRegressions, EmptyAndTinyInputs) {
  const std::uint8_t bytes[] = {0, '\n', '-', '-', '\n', 0xff};
  for (const Family& family : families()) {
    for (std::size_t n = 0; n <= sizeof bytes; ++n) {
      SCOPED_TRACE(std::string(family.name) + " with " + std::to_string(n) + " bytes");
      EXPECT_NO_THROW(runOne(family.entry, bytes, n));
    }
  }
}

}  // namespace
}  // namespace vf::fuzz
