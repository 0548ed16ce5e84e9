// The compositing schedules on in-memory virtual ranks (1 to 17), odd frame shapes, empty layers
// and ranks without layers, bit for bit against the single-node pipeline blending of the same
// layers in the same order.
#include <algorithm>
#include <cstring>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "distributed/compositor.h"
#include "distributed/virtual_ranks.h"
#include "passes/bricks/bricks_types.h"

namespace vf::dist {
namespace {

struct TestLayer {
  ScreenRect rect;
  std::vector<glm::vec4> pixels;
};

// Random premultiplied layers: some cover the frame, some are empty, most are random rectangles.
std::vector<TestLayer> makeLayers(int count, int width, int height, std::mt19937& rng) {
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<TestLayer> layers(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    TestLayer& l = layers[static_cast<std::size_t>(i)];
    const int kind = i % 5;
    if (kind == 0) {
      l.rect = {0, 0, width, height};
    } else if (kind == 1) {
      l.rect = {};  // an empty sub-image
    } else {
      std::uniform_int_distribution<int> xs(0, width), ys(0, height);
      int x0 = xs(rng), x1 = xs(rng), y0 = ys(rng), y1 = ys(rng);
      if (x0 > x1) std::swap(x0, x1);
      if (y0 > y1) std::swap(y0, y1);
      l.rect = {x0, y0, x1, y1};
    }
    if (l.rect.empty()) continue;
    l.pixels.resize(static_cast<std::size_t>(l.rect.width()) * l.rect.height());
    for (glm::vec4& p : l.pixels) {
      // A few fully transparent and a few opaque pixels among translucent ones.
      const float r = unit(rng);
      const float a = r < 0.1f ? 0.0f : (r > 0.95f ? 1.0f : unit(rng));
      p = glm::vec4(a * unit(rng), a * unit(rng), a * unit(rng), a);
    }
  }
  return layers;
}

// The single-node image: passes/bricks' pipeline blending over the layers in order.
Image serialBlend(const std::vector<TestLayer>& layers, const std::vector<int>& orderOf, int width,
                  int height) {
  std::vector<int> byOrder(layers.size());
  for (std::size_t i = 0; i < layers.size(); ++i) {
    byOrder[static_cast<std::size_t>(orderOf[i])] = static_cast<int>(i);
  }
  std::vector<detail::SubImage> subs;
  for (const int i : byOrder) {
    const TestLayer& l = layers[static_cast<std::size_t>(i)];
    if (l.rect.empty()) continue;
    detail::SubImage s;
    s.brick = i;
    s.rect = {l.rect.x0, l.rect.y0, l.rect.x1, l.rect.y1};
    s.pixels.reset(new glm::vec4[l.pixels.size()]);
    std::copy(l.pixels.begin(), l.pixels.end(), s.pixels.get());
    subs.push_back(std::move(s));
  }
  std::vector<const detail::SubImage*> ordered;
  for (const auto& s : subs) ordered.push_back(&s);
  return detail::blendPipeline(ordered, width, height, nullptr);
}

bool sameBits(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height &&
         std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(glm::vec4)) == 0;
}

// Runs one schedule on `ranks` virtual ranks; rankOf gives each layer's rank.
Image runSchedule(CompositeSchedule schedule, int ranks, const std::vector<TestLayer>& layers,
                  const std::vector<int>& orderOf, const std::vector<int>& rankOf,
                  const std::vector<int>& rankOrder, int width, int height) {
  Image result;
  runVirtualRanks(ranks, [&](Communicator& comm) {
    CompositeFrame frame;
    frame.widthPx = width;
    frame.heightPx = height;
    frame.rankOrder = rankOrder;
    for (std::size_t i = 0; i < layers.size(); ++i) {
      if (rankOf[i] != comm.rank()) continue;
      frame.layers.push_back({orderOf[i], layers[i].rect, layers[i].pixels.data()});
    }
    Image image = makeCompositor(schedule)->composite(comm, frame);
    if (comm.rank() == 0) {
      result = std::move(image);
    } else {
      EXPECT_TRUE(image.pixels.empty());
    }
  });
  return result;
}

struct Shape {
  int width, height;
};
const Shape kShapes[] = {{1, 1}, {7, 3}, {33, 17}, {64, 1}, {1, 50}, {45, 70}};
const int kRankCounts[] = {1, 2, 3, 4, 5, 8, 13, 17};

TEST(Compositor, ExactEqualsSerialFoldForAnyLayerPlacement) {
  std::mt19937 rng(17);
  for (const Shape shape : kShapes) {
    for (const int ranks : kRankCounts) {
      const int count = 1 + static_cast<int>(rng() % 24);
      const auto layers = makeLayers(count, shape.width, shape.height, rng);
      std::vector<int> orderOf(layers.size());
      std::iota(orderOf.begin(), orderOf.end(), 0);
      std::shuffle(orderOf.begin(), orderOf.end(), rng);
      // Any rank may hold any layer (direct send sorts by the global order).
      std::vector<int> rankOf(layers.size());
      for (int& r : rankOf) r = static_cast<int>(rng() % static_cast<unsigned>(ranks));
      const Image expected = serialBlend(layers, orderOf, shape.width, shape.height);
      const Image got = runSchedule(CompositeSchedule::Exact, ranks, layers, orderOf, rankOf, {},
                                    shape.width, shape.height);
      EXPECT_TRUE(sameBits(got, expected)) << shape.width << "x" << shape.height << ", " << ranks
                                           << " ranks, " << count << " layers";
    }
  }
}

TEST(Compositor, SepiaEqualsSerialFoldWhenRanksHoldConsecutiveLayers) {
  std::mt19937 rng(23);
  for (const Shape shape : kShapes) {
    for (const int ranks : kRankCounts) {
      const int count = 1 + static_cast<int>(rng() % 24);
      const auto layers = makeLayers(count, shape.width, shape.height, rng);
      std::vector<int> orderOf(layers.size());
      std::iota(orderOf.begin(), orderOf.end(), 0);
      std::shuffle(orderOf.begin(), orderOf.end(), rng);
      // The ranks in a random visibility order, each holding a run of consecutive layers of
      // the global order (the k-d boxes' property); some ranks hold none.
      std::vector<int> rankOrder(static_cast<std::size_t>(ranks));
      std::iota(rankOrder.begin(), rankOrder.end(), 0);
      std::shuffle(rankOrder.begin(), rankOrder.end(), rng);
      std::vector<int> cuts;
      for (int r = 0; r + 1 < ranks; ++r) cuts.push_back(static_cast<int>(rng() % (count + 1)));
      std::sort(cuts.begin(), cuts.end());
      std::vector<int> rankOf(layers.size());
      for (std::size_t i = 0; i < layers.size(); ++i) {
        const int position =
            static_cast<int>(std::upper_bound(cuts.begin(), cuts.end(), orderOf[i]) - cuts.begin());
        rankOf[i] = rankOrder[static_cast<std::size_t>(position)];
      }
      const Image expected = serialBlend(layers, orderOf, shape.width, shape.height);
      const Image got = runSchedule(CompositeSchedule::Sepia, ranks, layers, orderOf, rankOf,
                                    rankOrder, shape.width, shape.height);
      EXPECT_TRUE(sameBits(got, expected)) << shape.width << "x" << shape.height << ", " << ranks
                                           << " ranks, " << count << " layers";
      // Direct send agrees on the same placement.
      const Image exact = runSchedule(CompositeSchedule::Exact, ranks, layers, orderOf, rankOf, {},
                                      shape.width, shape.height);
      EXPECT_TRUE(sameBits(exact, expected));
    }
  }
}

TEST(Compositor, NoLayersAnywhereGivesATransparentFrame) {
  for (const CompositeSchedule schedule : {CompositeSchedule::Exact, CompositeSchedule::Sepia}) {
    for (const int ranks : {1, 4, 17}) {
      const Image got = runSchedule(schedule, ranks, {}, {}, {}, {}, 9, 11);
      ASSERT_EQ(got.width, 9);
      ASSERT_EQ(got.height, 11);
      for (const glm::vec4& p : got.pixels) EXPECT_EQ(p, glm::vec4(0.0f));
    }
  }
}

TEST(Compositor, RefusesALayerOutsideTheFrame) {
  std::vector<glm::vec4> pixels(4, glm::vec4(0.5f));
  EXPECT_THROW(runVirtualRanks(1,
                               [&](Communicator& comm) {
                                 CompositeFrame frame{3, 3, {{0, {2, 2, 4, 4}, pixels.data()}}, {}};
                                 makeCompositor(CompositeSchedule::Exact)->composite(comm, frame);
                               }),
               std::logic_error);
}

TEST(Collectives, PhaseCheckNamesTheFirstFailedRankOnEveryRank) {
  std::vector<std::string> messages(5);
  std::vector<int> reporters(5, 0);
  runVirtualRanks(5, [&](Communicator& comm) {
    try {
      runPhase(comm, "load", [&] {
        if (comm.rank() == 3) throw DataError("scene.json: cannot open");
        if (comm.rank() == 4) throw UsageError("other");
      });
    } catch (const RankFailure& e) {
      messages[static_cast<std::size_t>(comm.rank())] = e.what();
      reporters[static_cast<std::size_t>(comm.rank())] = e.reportHere() ? 1 : 0;
    }
  });
  for (const std::string& m : messages) {
    EXPECT_EQ(m, "rank 3 of 5 failed in load: scene.json: cannot open (and 1 more ranks failed)");
  }
  EXPECT_EQ(std::accumulate(reporters.begin(), reporters.end(), 0), 1);
  EXPECT_EQ(reporters[0], 1);
}

TEST(Collectives, AllGatherAndTrafficCounts) {
  runVirtualRanks(4, [](Communicator& comm) {
    ByteWriter w;
    w.put<int>(10 * comm.rank());
    const std::vector<Bytes> all = allGather(comm, w.take());
    ASSERT_EQ(all.size(), 4u);
    for (int r = 0; r < 4; ++r) {
      ByteReader reader(all[static_cast<std::size_t>(r)]);
      EXPECT_EQ(reader.get<int>(), 10 * r);
      EXPECT_TRUE(reader.done());
    }
    // Gather (one message per non-root rank) then broadcast (three from the root).
    EXPECT_EQ(comm.traffic().messagesSent, comm.rank() == 0 ? 3 : 1);
  });
}

}  // namespace
}  // namespace vf::dist
