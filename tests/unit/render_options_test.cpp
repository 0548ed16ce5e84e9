// The option table and the enum name tables: every option parses what it prints, every key is
// listed once, and an option set by key that the chosen method does not read is a usage error.
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "engine/error.h"
#include "engine/render_options.h"

namespace vf {
namespace {

template <NamedEnum E>
void expectNamesRoundTrip() {
  std::set<std::string> seen;
  for (const auto& entry : EnumNames<E>::table) {
    EXPECT_TRUE(seen.insert(entry.name).second) << "duplicate name " << entry.name;
    EXPECT_STREQ(toString(entry.value), entry.name);
    ASSERT_TRUE(enumFromName<E>(entry.name).has_value()) << entry.name;
    EXPECT_EQ(*enumFromName<E>(entry.name), entry.value);
  }
  EXPECT_FALSE(enumFromName<E>("no-such-name").has_value());
  EXPECT_FALSE(enumFromName<E>("").has_value());
}

TEST(EnumNames, EveryNameParsesToItsValueAndBack) {
  expectNamesRoundTrip<MethodKind>();
  expectNamesRoundTrip<IndexKind>();
  expectNamesRoundTrip<IntegratorKind>();
  expectNamesRoundTrip<BlendSchedule>();
  expectNamesRoundTrip<BvhQuality>();
  expectNamesRoundTrip<DataKind>();
  EXPECT_EQ(enumChoices<IndexKind>(), "octree | bvh | none");
}

// A value other than the default for every key; a key without one fails the coverage check, so
// that a new option comes with its own round trip.
const std::map<std::string, std::string> kSamples = {
    {"method", "raycast"},
    {"threads", "3"},
    {"max_memory", "2G"},
    {"tiles", "8x4"},
    {"tile_size", "32"},
    {"index", "bvh"},
    {"octree_leaf_capacity", "16"},
    {"octree_max_depth", "7"},
    {"bvh_quality", "high"},
    {"integrator", "preintegrated"},
    {"partial_table_size", "512"},
    {"preintegrated_table_size", "64"},
    {"early_compositing", "off"},
    {"skip_transparent", "false"},
    {"transparent_error", "0.001"},
    {"vector_spans", "0"},
    {"early_termination", "0.99"},
    {"bricks", "2x3x4"},
    {"step", "0.5"},
    {"blend", "tree"},
    {"brick_halo", "off"},
    {"distribute", "data"},
    {"composite", "sepia"},
};

TEST(RenderOptionTable, KeysAreUniqueAndEveryOneIsListed) {
  std::set<std::string> keys;
  for (const OptionSpec& spec : renderOptionTable()) {
    EXPECT_TRUE(keys.insert(spec.key).second) << "duplicate key " << spec.key;
    EXPECT_EQ(findRenderOption(spec.key), &spec);
    EXPECT_NE(std::string(spec.help), "");
    EXPECT_NE(std::string(spec.readBy), "");
    EXPECT_TRUE(kSamples.count(spec.key)) << "no sample value for " << spec.key;
  }
  EXPECT_EQ(keys.size(), kSamples.size());
  const auto values = renderOptionValues(RenderOptions{});
  ASSERT_EQ(values.size(), keys.size());
  for (const auto& [key, value] : values) EXPECT_TRUE(keys.count(key)) << key;
  EXPECT_EQ(findRenderOption("no_such_option"), nullptr);
}

TEST(RenderOptionTable, EveryOptionReadsBackWhatItPrints) {
  for (const OptionSpec& spec : renderOptionTable()) {
    SCOPED_TRACE(spec.key);
    // The default, printed and parsed again, is the default.
    RenderOptions fromDefault;
    const OptionValue defaultValue = spec.get(RenderOptions{});
    setRenderOption(fromDefault, spec.key, formatOptionValue(defaultValue), "test");
    EXPECT_EQ(spec.get(fromDefault), defaultValue);
    // A sample value changes the option, and its printed form parses to the same value.
    RenderOptions sample;
    setRenderOption(sample, spec.key, kSamples.at(spec.key), "test");
    const OptionValue sampleValue = spec.get(sample);
    EXPECT_NE(sampleValue, defaultValue);
    RenderOptions again;
    setRenderOption(again, spec.key, formatOptionValue(sampleValue), "test");
    EXPECT_EQ(spec.get(again), sampleValue);
  }
}

TEST(RenderOptionTable, SettingsReachTheTypedFields) {
  RenderOptions o;
  for (const auto& [key, text] : kSamples) setRenderOption(o, key, text, "test");
  EXPECT_EQ(o.method, MethodKind::Raycast);
  EXPECT_EQ(o.maxMemoryBytes, std::size_t{2} << 30);
  EXPECT_EQ(o.index.kind, IndexKind::Bvh);
  EXPECT_EQ(o.index.bvhQuality, BvhQuality::High);
  EXPECT_EQ(o.index.octree.leafCapacity, 16);
  EXPECT_EQ(o.integrator.kind, IntegratorKind::Preintegrated);
  EXPECT_EQ(o.integrator.preintegratedTableSize, 64);
  EXPECT_FALSE(o.zsweep.earlyCompositing);
  EXPECT_DOUBLE_EQ(o.raycast.earlyTerminationAlpha, 0.99);
  EXPECT_EQ(o.bricks.bricksY, 3);
  EXPECT_EQ(o.bricks.blend, BlendSchedule::Tree);
  EXPECT_FALSE(o.bricks.halo);
  EXPECT_EQ(o.given.size(), kSamples.size());
}

TEST(RenderOptionTable, TilesClearTileSizeSetBefore) {
  RenderOptions o;
  setRenderOption(o, "tile_size", "32", "test");
  setRenderOption(o, "tiles", "4x2", "test");
  EXPECT_EQ(o.tiles.tileSizePx, 0);
  EXPECT_EQ(o.tiles.tilesX, 4);
}

std::string errorOf(RenderOptions& o, const std::string& key, const std::string& value) {
  try {
    setRenderOption(o, key, value, "scene.json", "render." + key);
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

TEST(RenderOptionTable, BadKeysAndValuesNameTheSourceAndKeyPath) {
  RenderOptions o;
  EXPECT_EQ(errorOf(o, "no_such", "1"), "scene.json: key 'render.no_such': unknown render option");
  EXPECT_NE(errorOf(o, "integrator", "simpson").find("not one of: exact, partial"),
            std::string::npos);
  EXPECT_NE(errorOf(o, "tiles", "16").find("key 'render.tiles'"), std::string::npos);
  EXPECT_NE(errorOf(o, "bricks", "2x0x2").find("outside [1, 4096]"), std::string::npos);
  EXPECT_NE(errorOf(o, "threads", "-1").find("outside [0, 1024]"), std::string::npos);
  EXPECT_NE(errorOf(o, "early_termination", "0").find("(0, 1]"), std::string::npos);
  EXPECT_NE(errorOf(o, "step", "nan").find("not a finite number"), std::string::npos);
  EXPECT_NE(errorOf(o, "max_memory", "2Q").find("unknown unit"), std::string::npos);
  EXPECT_NE(errorOf(o, "brick_halo", "yes").find("not a boolean"), std::string::npos);
  EXPECT_TRUE(o.given.empty()) << "a rejected value is not recorded as given";
}

// The usage error checkOptionsRead throws, or "" when every given option is read.
std::string unreadOf(const RenderOptions& o, DataKind data) {
  try {
    checkOptionsRead(o, data);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

RenderOptions given(std::initializer_list<std::pair<const char*, const char*>> settings) {
  RenderOptions o;
  for (const auto& [key, value] : settings) setRenderOption(o, key, value, "command line");
  return o;
}

TEST(UnreadOptions, AnOptionTheMethodDoesNotReadIsAUsageErrorNamingKeyAndMethod) {
  EXPECT_EQ(unreadOf(given({{"method", "zsweep"}, {"bricks", "2x2x2"}}), DataKind::Mesh),
            "command line: key 'bricks': method 'zsweep' on a mesh does not read this option "
            "(read by bricks)");
  const std::string scene = [] {
    RenderOptions o;
    setRenderOption(o, "early_termination", "0.5", "s.json", "render.early_termination");
    return unreadOf(o, DataKind::Mesh);
  }();
  EXPECT_NE(scene.find("s.json: key 'render.early_termination': method 'zsweep'"),
            std::string::npos)
      << scene;
  // The reference integrates with its own quadrature: it reads neither an integrator nor a step.
  EXPECT_NE(unreadOf(given({{"method", "reference"}, {"integrator", "partial"}}), DataKind::Mesh),
            "");
  EXPECT_NE(unreadOf(given({{"method", "reference"}, {"step", "0.5"}}), DataKind::Volume), "");
  EXPECT_EQ(unreadOf(given({{"method", "raycast"}, {"integrator", "partial"}}), DataKind::Mesh),
            "");
  // Whether an option is read may depend on other options.
  EXPECT_NE(unreadOf(given({{"bvh_quality", "low"}}), DataKind::Mesh), "");  // octree
  EXPECT_EQ(unreadOf(given({{"index", "bvh"}, {"bvh_quality", "low"}}), DataKind::Mesh), "");
  EXPECT_EQ(unreadOf(given({{"method", "raycast"}, {"bvh_quality", "low"}}), DataKind::Mesh), "");
  EXPECT_NE(unreadOf(given({{"index", "bvh"}, {"octree_max_depth", "3"}}), DataKind::Mesh), "");
  EXPECT_NE(unreadOf(given({{"partial_table_size", "64"}}), DataKind::Mesh), "");  // exact
  EXPECT_NE(
      unreadOf(given({{"skip_transparent", "off"}, {"transparent_error", "0"}}), DataKind::Mesh),
      "");
  EXPECT_EQ(unreadOf(given({{"method", "bricks"}, {"threads", "2"}, {"max_memory", "1G"}}),
                     DataKind::Volume),
            "");
}

TEST(UnreadOptions, OnlyOptionsSetByKeyAreChecked) {
  RenderOptions o;
  o.method = MethodKind::Bricks;
  o.tiles.tilesX = 3;  // set in code, not by key: nothing to report
  EXPECT_EQ(unreadOf(o, DataKind::Volume), "");
  // A key set again keeps only its latest source.
  RenderOptions twice;
  setRenderOption(twice, "tiles", "2x2", "s.json", "render.tiles");
  setRenderOption(twice, "tiles", "4x4", "command line");
  setRenderOption(twice, "method", "bricks", "command line");
  ASSERT_EQ(twice.given.size(), 2u);
  EXPECT_EQ(unreadOf(twice, DataKind::Volume).rfind("command line: key 'tiles'", 0), 0u);
}

TEST(RenderOptionTable, HelpNamesChoicesDefaultAndReaders) {
  const std::string help = optionHelp(*findRenderOption("index"));
  EXPECT_NE(help.find("octree | bvh | none"), std::string::npos) << help;
  EXPECT_NE(help.find("default octree"), std::string::npos) << help;
  EXPECT_NE(help.find("read by zsweep"), std::string::npos) << help;
}

}  // namespace
}  // namespace vf
