#pragma once
// Sizing big arrays so that the kernel backs them with huge pages: touching a fresh 4 KiB page
// costs a page fault, and for arrays of hundreds of megabytes (a 6.6M-tet mesh's topology) those
// faults cost more than the work done in them.
#include <cstddef>
#include <vector>

namespace vf {

// A hint that [data, data + bytes) should use transparent huge pages; no effect where unsupported
// or for small ranges. Call before the memory is first touched.
void adviseHugePages(const void* data, std::size_t bytes);

// Resizes an empty vector to n value-initialized elements, advising huge pages first.
template <class T>
void resizeLarge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  adviseHugePages(v.data(), n * sizeof(T));
  v.resize(n);
}

}  // namespace vf
