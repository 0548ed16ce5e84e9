#pragma once
// The `max_memory` limit (`--max-memory`): sizes with unit suffixes and the check that loaders and
// renderers make before they allocate.
#include <cstddef>
#include <string>
#include <string_view>

namespace vf {

// "4096", "64K", "512M", "2G", "1T" (powers of 1024; an optional trailing "B" or "iB", any case).
// Throws DataError "<where>: key '<key>': ..." for anything else or a size that overflows.
std::size_t parseByteSize(std::string_view text, const std::string& where, std::string_view key);

// "1.5 GiB"-style text for messages.
std::string formatBytes(std::size_t bytes);

// Throws DataError "<what>: needs about N bytes, more than the memory limit (max_memory) of M"
// when maxBytes > 0 and neededBytes > maxBytes.
void checkMemoryBudget(std::size_t neededBytes, std::size_t maxBytes, const std::string& what);

// Bytes of the MeshTopology of a conforming mesh (about two faces per tet) and of the scratch
// its construction sorts, so that the limit can be checked before building it.
std::size_t estimatedTopologyBytes(std::size_t tetCount, std::size_t vertexCount);

}  // namespace vf
