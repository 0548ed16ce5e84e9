#pragma once
// Worker threads: how many may run, which one is running, and per-thread scratch. Shared by the
// flow-graph runtime, the parallel loops of the derivation steps and the passes.
#include <functional>
#include <memory>

#include <oneapi/tbb/enumerable_thread_specific.h>

namespace vf {

// Limits the worker threads of everything run while it lives (0: all cores).
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads);
  ~ThreadLimit();
  ThreadLimit(const ThreadLimit&) = delete;
  ThreadLimit& operator=(const ThreadLimit&) = delete;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The number of threads that may run at once here, and the calling worker's index in [0, it).
int maxConcurrency();
int workerIndex();

// Per-thread scratch, created lazily by each thread and reused across items and frames.
template <class T>
class PerThread {
 public:
  PerThread() = default;
  explicit PerThread(std::function<T()> make) : local_(std::move(make)) {}
  T& local() { return local_.local(); }
  template <class F>
  void forEach(F&& f) {
    for (T& t : local_) f(t);
  }

 private:
  oneapi::tbb::enumerable_thread_specific<T> local_;
};

}  // namespace vf
