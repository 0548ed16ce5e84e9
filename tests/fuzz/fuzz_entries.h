#pragma once
// One entry per reader family and the scene parser, shared by the libFuzzer targets (*_fuzz.cpp,
// built with VF_FUZZ=ON) and by fuzz_regressions_test, which feeds them the files in regressions/
// and the seeds in corpus/ in every build. Each entry must return normally or throw vf::DataError;
// anything else (a crash, a sanitizer report, another exception) is a bug in the reader.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vf::fuzz {

using Entry = void (*)(const std::uint8_t* data, std::size_t size);

struct Family {
  const char* name;  // also the regressions/ and corpus/ subfolder
  Entry entry;
};

// Every family, in a fixed order.
const std::vector<Family>& families();

// Runs the entry, swallowing the DataError a bad input is expected to raise.
int runOne(Entry entry, const std::uint8_t* data, std::size_t size);

}  // namespace vf::fuzz
