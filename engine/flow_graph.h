#pragma once
// The flow-graph runtime: the only engine interface over oneTBB's flow graph (flow_graph.cpp is
// the only file that includes it).
//
// A linear graph carries items 0..count-1 from a source node through a chain of stages. Each
// stage body receives the item's sequence number and works on caller-owned per-item state (the
// item's message). Items are taken dynamically by the workers, as the paper's work queue.
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <oneapi/tbb/enumerable_thread_specific.h>

#include "engine/stats.h"

namespace vf {

struct StageSpec {
  std::string name;             // also the phase name in RunStats::seconds
  std::size_t concurrency = 0;  // 0: unlimited, 1: serial, n: at most n at once
  bool inOrder = false;         // a sequencer before the stage restores source order
  std::function<void(std::size_t item)> body;
};

struct GraphOptions {
  std::size_t maxInFlight = 0;  // items between source and the last stage (0: unlimited)
  // Adds each item's summed stage time to stats->workItemSeconds (per-tile costs for the bench).
  bool recordItemSeconds = false;
};

// Runs every item through every stage. Adds each stage's summed time to stats->seconds[name]
// and per-thread busy time to stats->threadBusySeconds. The first exception thrown by a body
// cancels the graph and is rethrown here after the graph has drained.
void runLinearGraph(std::size_t itemCount, const std::vector<StageSpec>& stages,
                    const GraphOptions& options, RunStats* stats);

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
