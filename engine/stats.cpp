#include "engine/stats.h"

#include <sys/resource.h>

#include <algorithm>
#include <numeric>

namespace vf {

double RunStats::loadImbalance() const {
  if (threadBusySeconds.empty()) return 0.0;
  const double maxBusy = *std::max_element(threadBusySeconds.begin(), threadBusySeconds.end());
  if (!(maxBusy > 0.0)) return 0.0;
  const double avg = std::accumulate(threadBusySeconds.begin(), threadBusySeconds.end(), 0.0) /
                     static_cast<double>(threadBusySeconds.size());
  return 1.0 - avg / maxBusy;
}

void RunStats::merge(const RunStats& other) {
  for (const auto& [k, v] : other.seconds) seconds[k] += v;
  for (const auto& [k, v] : other.counts) counts[k] += v;
  for (const auto& [k, v] : other.values) values[k] = v;
  if (threadBusySeconds.size() < other.threadBusySeconds.size()) {
    threadBusySeconds.resize(other.threadBusySeconds.size(), 0.0);
  }
  for (std::size_t i = 0; i < other.threadBusySeconds.size(); ++i) {
    threadBusySeconds[i] += other.threadBusySeconds[i];
  }
  if (workItemSeconds.size() < other.workItemSeconds.size()) {
    workItemSeconds.resize(other.workItemSeconds.size(), 0.0);
  }
  for (std::size_t i = 0; i < other.workItemSeconds.size(); ++i) {
    workItemSeconds[i] += other.workItemSeconds[i];
  }
}

std::size_t peakResidentBytes() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0;
  return static_cast<std::size_t>(usage.ru_maxrss) * 1024;  // Linux reports KiB
}

}  // namespace vf
