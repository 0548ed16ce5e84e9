#pragma once
// What `volflow bench` prints while it runs: a progress bar with an ETA on a terminal, and one
// summary line per finished point.
#include <cstddef>
#include <string>

#include "bench/harness/config.h"
#include "bench/harness/results.h"
#include "engine/stats.h"

namespace vf::bench {

// "42s", "3m05s", "1h20m" ("?" for a negative or non-finite time).
std::string formatDuration(double seconds);

// "scene WxH key=value ...": what --filter matches and --dry-run lists.
std::string describePoint(const BenchConfig& config, const BenchPoint& point);

// One line for a finished point: status, scene, size, method, and its time and accuracy.
std::string summaryOf(const Record& record);

class Progress {
 public:
  Progress(std::size_t total, bool tty) : total_(total), tty_(tty) {}

  // The bar for `done` finished points with the running one's label (terminals only).
  void begin(std::size_t done, const std::string& label);
  // Clears the bar and prints the point's summary line.
  void end(std::size_t done, const std::string& summary);

 private:
  std::size_t total_;
  bool tty_;
  Stopwatch watch_;
};

}  // namespace vf::bench
