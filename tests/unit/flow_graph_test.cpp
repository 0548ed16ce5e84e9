#include "engine/flow_graph.h"
#include "engine/threads.h"

#include <atomic>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace vf {
namespace {

TEST(FlowGraph, EveryItemPassesEveryStageInOrderWhereAsked) {
  constexpr std::size_t kItems = 200;
  std::vector<int> stage1(kItems, 0);
  std::vector<std::size_t> writeOrder;
  std::vector<StageSpec> stages;
  stages.push_back(
      {"square", 0, false, [&](std::size_t i) { stage1[i] = static_cast<int>(i * i); }});
  stages.push_back({"write", 1, true, [&](std::size_t i) {
                      EXPECT_EQ(stage1[i], static_cast<int>(i * i));
                      writeOrder.push_back(i);
                    }});
  RunStats stats;
  runLinearGraph(kItems, stages, GraphOptions{8}, &stats);
  ASSERT_EQ(writeOrder.size(), kItems);
  for (std::size_t i = 0; i < kItems; ++i) EXPECT_EQ(writeOrder[i], i);
  EXPECT_TRUE(stats.seconds.count("square"));
  EXPECT_TRUE(stats.seconds.count("write"));
  EXPECT_FALSE(stats.threadBusySeconds.empty());
}

TEST(FlowGraph, ExceptionInABodyIsRethrownAfterTheGraphDrains) {
  std::atomic<int> ran{0};
  std::vector<StageSpec> stages;
  stages.push_back({"work", 0, false, [&](std::size_t i) {
                      ++ran;
                      if (i == 17) throw std::runtime_error("tile 17 failed");
                    }});
  EXPECT_THROW(runLinearGraph(100, stages, GraphOptions{}, nullptr), std::runtime_error);
  EXPECT_GE(ran.load(), 1);
}

TEST(FlowGraph, SerialStageNeverRunsConcurrently) {
  std::atomic<int> inside{0};
  std::atomic<int> maxInside{0};
  std::vector<StageSpec> stages;
  stages.push_back({"serial", 1, false, [&](std::size_t) {
                      const int now = ++inside;
                      int seen = maxInside.load();
                      while (now > seen && !maxInside.compare_exchange_weak(seen, now)) {
                      }
                      --inside;
                    }});
  runLinearGraph(500, stages, GraphOptions{}, nullptr);
  EXPECT_EQ(maxInside.load(), 1);
}

TEST(FlowGraph, ThreadLimitCapsConcurrency) {
  ThreadLimit limit(1);
  EXPECT_EQ(maxConcurrency(), 1);
}

}  // namespace
}  // namespace vf
