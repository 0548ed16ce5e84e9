#pragma once
// The flow-graph runtime: the only engine interface over oneTBB's flow graph (flow_graph.cpp is
// the only file that includes it).
//
// A linear graph carries items 0..count-1 from a source node through a chain of stages. Each
// stage body receives the item's sequence number and works on caller-owned per-item state (the
// item's message). Items are taken dynamically by the workers, as the paper's work queue.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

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

}  // namespace vf
