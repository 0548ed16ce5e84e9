#pragma once
// A one-line progress report on stderr for long runs: frames done, time so far and the estimated
// time left, redrawn in place. Only when stderr is a terminal and the run has lasted a moment, so
// that logs and pipes see nothing.
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace vf::app {

class ProgressLine {
 public:
  explicit ProgressLine(int frames);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  void frameDone() { framesDone_.fetch_add(1, std::memory_order_relaxed); }
  // Stops redrawing and clears the line (if one was drawn).
  void finish();

 private:
  void run();

  int frames_;
  std::atomic<int> framesDone_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  bool drawn_ = false;
  std::thread thread_;
};

}  // namespace vf::app
