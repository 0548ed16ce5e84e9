#pragma once
// Counters and timings a run reports (written as JSON by `--stats`).
#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace vf {

struct RunStats {
  std::map<std::string, double> seconds;  // per phase, e.g. "face_setup", "sweep"
  std::map<std::string, int64_t> counts;  // e.g. "faces_projected", "intersections"
  std::map<std::string, double> values;   // derived figures, e.g. "tets_per_second"
  std::vector<double> threadBusySeconds;  // per worker thread
  // Cost of each work item (tile or brick) in item order, summed over its stages; empty unless
  // the method records it (FlowGraph::SourceOptions::recordItemSeconds). The bench simulates
  // scheduling on it.
  std::vector<double> workItemSeconds;

  void add(const std::string& phase, double s) { seconds[phase] += s; }
  void count(const std::string& name, int64_t n) { counts[name] += n; }
  // 1 - t_avg / t_max over threadBusySeconds (Ma's metric), 0 when empty.
  double loadImbalance() const;
  // Adds every entry of other into this.
  void merge(const RunStats& other);
};

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

// Peak resident set size of this process in bytes (0 if unknown).
std::size_t peakResidentBytes();

}  // namespace vf
