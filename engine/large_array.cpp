#include "engine/large_array.h"

#include <cstdint>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace vf {

void prefaultLargeStorage(void* data, std::size_t bytes) {
  constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;
  if (data == nullptr || bytes < 2 * kHugePageBytes) return;
#if defined(__linux__)
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
#else
  const std::size_t page = 4096;
#endif
  const auto begin = reinterpret_cast<uintptr_t>(data);
  const uintptr_t first = (begin + page - 1) / page * page;
  const uintptr_t last = (begin + bytes) / page * page;
  if (last <= first) return;
#if defined(MADV_HUGEPAGE)
  // Advice only: a kernel without transparent huge pages refuses and nothing changes.
  madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#endif
  // Fresh anonymous memory reads as zero, so writing a zero changes nothing but the mapping.
  auto* bytesAt = static_cast<unsigned char*>(data);
  const std::size_t pages = (last - first) / page;
  const std::size_t pagesPerChunk = kHugePageBytes / page;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pages, pagesPerChunk),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t p = r.begin(); p != r.end(); ++p) {
                        bytesAt[first - begin + p * page] = 0;
                      }
                    });
}

}  // namespace vf
