#include "engine/flow_graph.h"

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "engine/threads.h"

namespace vf {
namespace {

struct Squared {
  std::size_t index;
  std::unique_ptr<long> value;  // move-only state travels in the message
};

TEST(FlowGraph, TypedMessagesPassEveryNodeAndArriveInOrderWhereAsked) {
  constexpr std::size_t kItems = 200;
  std::vector<std::size_t> writeOrder;
  std::vector<long> written(kItems, -1);
  FlowGraph graph;
  auto indices = graph.source(kItems, [](std::size_t i) { return i; });
  auto squares = graph.map(indices, "square", FlowGraph::kUnlimited, [](std::size_t& i) {
    return Squared{i, std::make_unique<long>(static_cast<long>(i * i))};
  });
  graph.sink(graph.inOrder(squares), "write", 1, [&](Squared& s) {
    writeOrder.push_back(s.index);
    written[s.index] = *s.value;
  });
  RunStats stats;
  graph.run(&stats);
  ASSERT_EQ(writeOrder.size(), kItems);
  for (std::size_t i = 0; i < kItems; ++i) {
    EXPECT_EQ(writeOrder[i], i);
    EXPECT_EQ(written[i], static_cast<long>(i * i));
  }
  EXPECT_TRUE(stats.seconds.count("square"));
  EXPECT_TRUE(stats.seconds.count("write"));
  EXPECT_FALSE(stats.threadBusySeconds.empty());
  EXPECT_TRUE(stats.workItemSeconds.empty());
}

TEST(FlowGraph, ExceptionInABodyIsRethrownAfterTheGraphDrains) {
  std::atomic<int> ran{0};
  FlowGraph graph;
  auto items = graph.source(100, [](std::size_t i) { return i; });
  graph.sink(items, "work", FlowGraph::kUnlimited, [&](std::size_t& i) {
    ++ran;
    if (i == 17) throw std::runtime_error("tile 17 failed");
  });
  EXPECT_THROW(graph.run(nullptr), std::runtime_error);
  EXPECT_GE(ran.load(), 1);
}

TEST(FlowGraph, ExceptionInAStepStopsWhatDependsOnIt) {
  std::atomic<int> later{0};
  FlowGraph graph;
  const FlowGraph::Step failing =
      graph.step("setup", [] { throw std::runtime_error("setup failed"); });
  graph.step("after", [&] { ++later; }, {failing});
  FlowGraph::SourceOptions options;
  options.after = {failing};
  auto items = graph.source(
      10, [](std::size_t i) { return i; }, options);
  graph.sink(items, "work", FlowGraph::kUnlimited, [&](std::size_t&) { ++later; });
  EXPECT_THROW(graph.run(nullptr), std::runtime_error);
  EXPECT_EQ(later.load(), 0);
}

TEST(FlowGraph, SerialSinkNeverRunsConcurrently) {
  std::atomic<int> inside{0};
  std::atomic<int> maxInside{0};
  FlowGraph graph;
  auto items = graph.source(500, [](std::size_t i) { return i; });
  auto passed = graph.map(items, "pass", FlowGraph::kUnlimited, [](std::size_t& i) { return i; });
  graph.sink(passed, "serial", 1, [&](std::size_t&) {
    const int now = ++inside;
    int seen = maxInside.load();
    while (now > seen && !maxInside.compare_exchange_weak(seen, now)) {
    }
    --inside;
  });
  graph.run(nullptr);
  EXPECT_EQ(maxInside.load(), 1);
}

TEST(FlowGraph, StepsRunAfterTheirDependenciesAndTheSourceAfterItsSteps) {
  // a -> {b, c} -> d, and the source waits for d.
  std::mutex mutex;
  std::vector<std::string> order;
  auto record = [&](const char* name) {
    return [&, name] {
      const std::lock_guard lock(mutex);
      order.emplace_back(name);
    };
  };
  FlowGraph graph;
  const FlowGraph::Step a = graph.step("a", record("a"));
  const FlowGraph::Step b = graph.step("b", record("b"), {a});
  const FlowGraph::Step c = graph.step("c", record("c"), {a});
  const FlowGraph::Step d = graph.step("d", record("d"), {b, c});
  FlowGraph::SourceOptions options;
  options.after = {d};
  std::atomic<int> seenBeforeD{0};
  auto items = graph.source(
      20,
      [&](std::size_t i) {
        const std::lock_guard lock(mutex);
        if (std::find(order.begin(), order.end(), "d") == order.end()) ++seenBeforeD;
        return i;
      },
      options);
  std::atomic<int> sunk{0};
  graph.sink(items, "work", FlowGraph::kUnlimited, [&](std::size_t&) { ++sunk; });
  RunStats stats;
  graph.run(&stats);
  ASSERT_EQ(order.size(), 4u);
  EXPECT_EQ(order.front(), "a");
  EXPECT_EQ(order.back(), "d");
  EXPECT_EQ(seenBeforeD.load(), 0);
  EXPECT_EQ(sunk.load(), 20);
  for (const char* name : {"a", "b", "c", "d", "work"}) EXPECT_TRUE(stats.seconds.count(name));
}

struct LaneMessage {
  std::size_t lane;
  std::size_t position;
};

TEST(FlowGraph, OrderedLanesDeliverEachLaneInPositionOrder) {
  // Messages come from the source in reverse position order, so every one but the last of each
  // lane has to wait for the earlier ones.
  constexpr std::size_t kLanes = 7, kPerLane = 40;
  std::vector<std::vector<std::size_t>> delivered(kLanes);
  std::vector<std::atomic<int>> insideLane(kLanes);
  std::atomic<bool> overlapped{false};
  FlowGraph graph;
  auto items = graph.source(kLanes * kPerLane, [&](std::size_t i) {
    return LaneMessage{i % kLanes, kPerLane - 1 - i / kLanes};
  });
  auto cast = graph.map(items, "cast", FlowGraph::kUnlimited, [](LaneMessage& m) { return m; });
  graph.orderedLanes(
      cast, "blend", kLanes, [](const LaneMessage& m) { return m.lane; },
      [](const LaneMessage& m) { return m.position; },
      [&](LaneMessage& m) {
        if (++insideLane[m.lane] > 1) overlapped = true;
        delivered[m.lane].push_back(m.position);
        --insideLane[m.lane];
      });
  graph.run(nullptr);
  EXPECT_FALSE(overlapped.load());
  for (std::size_t lane = 0; lane < kLanes; ++lane) {
    ASSERT_EQ(delivered[lane].size(), kPerLane) << "lane " << lane;
    for (std::size_t p = 0; p < kPerLane; ++p) EXPECT_EQ(delivered[lane][p], p);
  }
}

TEST(FlowGraph, MaxInFlightBoundsTheMessagesBetweenSourceAndSink) {
  constexpr std::size_t kLimit = 3;
  std::atomic<int> inFlight{0};
  std::atomic<int> most{0};
  FlowGraph graph;
  FlowGraph::SourceOptions options;
  options.maxInFlight = kLimit;
  options.recordItemSeconds = true;
  auto items = graph.source(
      300, [](std::size_t i) { return i; }, options);
  auto passed = graph.map(items, "pass", FlowGraph::kUnlimited, [&](std::size_t& i) {
    const int now = ++inFlight;
    int seen = most.load();
    while (now > seen && !most.compare_exchange_weak(seen, now)) {
    }
    return i;
  });
  graph.sink(passed, "end", FlowGraph::kUnlimited, [&](std::size_t&) { --inFlight; });
  RunStats stats;
  graph.run(&stats);
  EXPECT_GE(most.load(), 1);
  EXPECT_LE(most.load(), static_cast<int>(kLimit));
  EXPECT_EQ(stats.workItemSeconds.size(), 300u);
}

TEST(FlowGraph, ThreadLimitCapsConcurrency) {
  ThreadLimit limit(1);
  EXPECT_EQ(maxConcurrency(), 1);
}

}  // namespace
}  // namespace vf
