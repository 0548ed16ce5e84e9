#include "engine/stats_json.h"

namespace vf {

nlohmann::json runStatsJson(const RunStats& stats) {
  nlohmann::json j;
  j["seconds"] = stats.seconds;
  j["counts"] = stats.counts;
  j["values"] = stats.values;
  j["thread_busy_seconds"] = stats.threadBusySeconds;
  j["load_imbalance"] = stats.loadImbalance();
  return j;
}

}  // namespace vf
