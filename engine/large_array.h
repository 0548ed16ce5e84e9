#pragma once
// Sizing big arrays so that the kernel backs them with huge pages, faulted in by all threads:
// touching a fresh 4 KiB page costs a page fault, and for arrays of hundreds of megabytes (a
// 6.6M-tet mesh's topology) those faults, taken one thread at a time, cost more than the work
// done in the arrays.
#include <cstddef>
#include <vector>

namespace vf {

// Prepares fresh, untouched storage [data, data + bytes) for use: advises transparent huge pages
// (best effort; no effect where unsupported) and writes one byte per page from all threads so
// that the page faults are taken in parallel. Small ranges are left alone.
void prefaultLargeStorage(void* data, std::size_t bytes);

// Resizes a vector of a trivial type to n elements (new ones value-initialized), preparing the
// storage past the current elements with prefaultLargeStorage first. Meant for fresh vectors.
template <class T>
void resizeLarge(std::vector<T>& v, std::size_t n) {
  if (n <= v.size()) {
    v.resize(n);
    return;
  }
  v.reserve(n);
  prefaultLargeStorage(v.data() + v.size(), (n - v.size()) * sizeof(T));
  v.resize(n);
}

}  // namespace vf
