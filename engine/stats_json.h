#pragma once
// RunStats as JSON, one layout for `--stats`, the Python module's stats dicts and anything else
// that reports a run: seconds, counts, values, per-thread busy seconds and the load imbalance.
#include <nlohmann/json.hpp>

#include "engine/stats.h"

namespace vf {

nlohmann::json runStatsJson(const RunStats& stats);

}  // namespace vf
