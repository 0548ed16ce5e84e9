#pragma once
// Stopping a long run from another thread (an interrupted Python call, a closed viewer). The work
// runs under one oneTBB task context; the flow graphs and parallel loops it starts bind to it, so
// cancel() stops them at their next item (a tile, a brick band, a bin) and the run ends with
// Cancelled instead of an image.
#include <functional>
#include <memory>

namespace vf {

class CancellableRun {
 public:
  CancellableRun();
  ~CancellableRun();
  CancellableRun(const CancellableRun&) = delete;
  CancellableRun& operator=(const CancellableRun&) = delete;

  // Runs work on the calling thread. Rethrows what work throws; throws Cancelled when cancel()
  // was called before the work finished (its result is then partial and must be dropped).
  void run(const std::function<void()>& work);
  // Safe from any thread, at any time; a cancelled run stays cancelled.
  void cancel();
  bool cancelled() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vf
