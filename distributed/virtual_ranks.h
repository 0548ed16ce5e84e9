#pragma once
// In-memory ranks for tests: runVirtualRanks runs one body per rank, each on its own thread with
// a Communicator whose messages go through shared mailboxes. The protocol code (compositors,
// collectives) is thereby tested inside one process, with any rank count.
#include <functional>

#include "distributed/communicator.h"

namespace vf::dist {

// Runs body(comm) on `ranks` threads, one Communicator each, and waits for all of them. The
// first exception a body throws is rethrown here (after every thread has ended; a body that
// waits for a message a failed body never sends would wait forever, so tests keep failures to
// bodies that fail before any exchange or run under a timeout).
void runVirtualRanks(int ranks, const std::function<void(Communicator&)>& body);

}  // namespace vf::dist
