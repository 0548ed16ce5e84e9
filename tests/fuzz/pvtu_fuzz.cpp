// libFuzzer target for the pvtu family (see fuzz_entries.h); built with VF_FUZZ=ON and clang.
#include <string_view>

#include "tests/fuzz/fuzz_entries.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  for (const auto& family : vf::fuzz::families()) {
    if (std::string_view(family.name) == "pvtu") return vf::fuzz::runOne(family.entry, data, size);
  }
  return 0;
}
