// A run cancelled from another thread stops its graphs between items and ends with Cancelled;
// an uncancelled run behaves as if it were not wrapped.
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

#include "engine/cancellation.h"
#include "engine/error.h"
#include "engine/flow_graph.h"

namespace vf {
namespace {

constexpr std::size_t kItems = 2000;

// A graph of `items` messages whose sink counts them and takes a millisecond each.
void runSlowGraph(std::size_t items, std::atomic<int>& ran) {
  FlowGraph graph;
  auto source = graph.source(items, [](std::size_t i) { return i; });
  graph.sink(source, "work", FlowGraph::kUnlimited, [&ran](std::size_t&) {
    ran.fetch_add(1);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  graph.run(nullptr);
}

TEST(Cancellation, CancelFromAnotherThreadStopsTheGraphBetweenItems) {
  std::atomic<int> ran{0};
  CancellableRun run;
  std::thread canceller([&] {
    while (ran.load() < 20) std::this_thread::yield();
    run.cancel();
  });
  EXPECT_THROW(run.run([&] { runSlowGraph(kItems, ran); }), Cancelled);
  canceller.join();
  EXPECT_TRUE(run.cancelled());
  EXPECT_GE(ran.load(), 20);
  EXPECT_LT(ran.load(), static_cast<int>(kItems));
  // A cancelled run stays cancelled.
  EXPECT_THROW(run.run([] {}), Cancelled);
}

TEST(Cancellation, UncancelledRunsFinishAndPassErrorsThrough) {
  std::atomic<int> ran{0};
  CancellableRun run;
  run.run([&] { runSlowGraph(50, ran); });
  EXPECT_EQ(ran.load(), 50);
  EXPECT_FALSE(run.cancelled());
  EXPECT_THROW(run.run([] { throw DataError("bad"); }), DataError);
  // Without a CancellableRun a graph is never cancelled from outside.
  runSlowGraph(10, ran);
  EXPECT_EQ(ran.load(), 60);
}

}  // namespace
}  // namespace vf
