#include "engine/memory_budget.h"

#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "engine/error.h"

namespace vf {

std::size_t parseByteSize(std::string_view text, const std::string& where, std::string_view key) {
  const std::string quoted = "'" + std::string(text) + "'";
  unsigned long long value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec == std::errc::result_out_of_range)
    throwAtKey(where, std::string(key), quoted + " is too large");
  if (ec != std::errc() || ptr == text.data()) {
    throwAtKey(where, std::string(key), quoted + " is not a size like 4096, 512M or 2G");
  }
  std::string suffix(ptr, end);
  for (char& c : suffix) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (suffix.size() >= 2 && suffix.ends_with("IB"))
    suffix.resize(suffix.size() - 2);
  else if (suffix.size() >= 2 && suffix.ends_with("B"))
    suffix.resize(suffix.size() - 1);
  else if (suffix == "B")
    suffix.clear();
  int shift = 0;
  if (suffix == "K")
    shift = 10;
  else if (suffix == "M")
    shift = 20;
  else if (suffix == "G")
    shift = 30;
  else if (suffix == "T")
    shift = 40;
  else if (!suffix.empty()) {
    throwAtKey(where, std::string(key), quoted + " has an unknown unit (use K, M, G or T)");
  }
  if (value > (std::numeric_limits<std::size_t>::max() >> shift)) {
    throwAtKey(where, std::string(key), quoted + " is too large");
  }
  return static_cast<std::size_t>(value) << shift;
}

std::string formatBytes(std::size_t bytes) {
  static const char* const kUnits[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double v = static_cast<double>(bytes);
  int unit = 0;
  while (v >= 1024.0 && unit < 6) {
    v /= 1024.0;
    ++unit;
  }
  char text[48];
  if (unit == 0) {
    std::snprintf(text, sizeof text, "%zu bytes", bytes);
  } else {
    std::snprintf(text, sizeof text, "%.1f %s", v, kUnits[unit]);
  }
  return text;
}

void checkMemoryBudget(std::size_t neededBytes, std::size_t maxBytes, const std::string& what) {
  if (maxBytes == 0 || neededBytes <= maxBytes) return;
  throw DataError(what + ": needs about " + formatBytes(neededBytes) +
                  ", more than the memory limit (max_memory) of " + formatBytes(maxBytes));
}

std::size_t estimatedTopologyBytes(std::size_t tetCount, std::size_t vertexCount) {
  // Per tet: ~2 faces of 12 bytes + 8 of cell incidence, 16 of cell faces; the construction
  // sorts 4 face records of 12 bytes and their 1-byte radix keys per tet.
  constexpr std::size_t kPerTet = 2 * (12 + 8) + 16 + 4 * (12 + 1);
  constexpr std::size_t kPerVertex = 8 + 8 + 4;
  return tetCount * kPerTet + vertexCount * kPerVertex;
}

}  // namespace vf
