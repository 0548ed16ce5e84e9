#include "engine/render_options.h"

#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/memory_budget.h"

namespace vf {
namespace {

[[noreturn]] void bad(const std::string& where, std::string_view key, const std::string& why) {
  throwAtKey(where, std::string(key), why);
}

long long parseInt(std::string_view text, const std::string& where, std::string_view key,
                   long long lo, long long hi) {
  long long v = 0;
  const auto* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || ptr != end)
    bad(where, key, "'" + std::string(text) + "' is not an integer");
  if (v < lo || v > hi) {
    bad(where, key,
        std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return v;
}

double parseDouble(std::string_view text, const std::string& where, std::string_view key) {
  std::string s(text);
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (...) {
    used = 0;
  }
  if (used != s.size() || s.empty() || !std::isfinite(v))
    bad(where, key, "'" + s + "' is not a finite number");
  return v;
}

bool parseBool(std::string_view text, const std::string& where, std::string_view key) {
  if (text == "true" || text == "on" || text == "1") return true;
  if (text == "false" || text == "off" || text == "0") return false;
  bad(where, key, "'" + std::string(text) + "' is not a boolean (true/false)");
}

// "16x16" or "2x2x2": exactly `parts` positive integers.
std::vector<int> parseGrid(std::string_view text, int parts, const std::string& where,
                           std::string_view key) {
  std::vector<int> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t x = text.find('x', start);
    const std::string_view part =
        text.substr(start, x == std::string_view::npos ? text.npos : x - start);
    out.push_back(static_cast<int>(parseInt(part, where, key, 1, 4096)));
    if (x == std::string_view::npos) break;
    start = x + 1;
  }
  if (static_cast<int>(out.size()) != parts) {
    bad(where, key,
        "'" + std::string(text) + "' must have " + std::to_string(parts) + " parts like " +
            (parts == 2 ? "16x16" : "2x2x2"));
  }
  return out;
}

template <class E>
E parseEnum(std::string_view text, std::initializer_list<std::pair<const char*, E>> choices,
            const std::string& where, std::string_view key) {
  std::string names;
  for (const auto& [name, value] : choices) {
    if (text == name) return value;
    names += names.empty() ? name : std::string(", ") + name;
  }
  bad(where, key, "'" + std::string(text) + "' is not one of: " + names);
}

}  // namespace

void setRenderOption(RenderOptions& o, std::string_view key, std::string_view value,
                     const std::string& where) {
  if (key == "method") {
    o.method = parseEnum<MethodKind>(value,
                                     {{"zsweep", MethodKind::ZSweep},
                                      {"reference", MethodKind::Reference},
                                      {"raycast", MethodKind::Raycast},
                                      {"bricks", MethodKind::Bricks}},
                                     where, key);
  } else if (key == "index") {
    o.index = parseEnum<IndexKind>(
        value, {{"octree", IndexKind::Octree}, {"bvh", IndexKind::Bvh}, {"none", IndexKind::None}},
        where, key);
  } else if (key == "integrator") {
    o.integrator.kind = parseEnum<IntegratorKind>(value,
                                                  {{"exact", IntegratorKind::Exact},
                                                   {"partial", IntegratorKind::Partial},
                                                   {"preintegrated", IntegratorKind::Preintegrated},
                                                   {"midpoint", IntegratorKind::Midpoint}},
                                                  where, key);
  } else if (key == "tiles") {
    const auto g = parseGrid(value, 2, where, key);
    o.tilesX = g[0];
    o.tilesY = g[1];
    o.tileSizePx = 0;
  } else if (key == "tile_size") {
    o.tileSizePx = static_cast<int>(parseInt(value, where, key, 1, 16384));
  } else if (key == "threads") {
    o.threads = static_cast<int>(parseInt(value, where, key, 0, 1024));
  } else if (key == "early_compositing") {
    o.earlyCompositing = parseBool(value, where, key);
  } else if (key == "skip_transparent") {
    o.skipTransparentCells = parseBool(value, where, key);
  } else if (key == "transparent_error") {
    o.transparentError = parseDouble(value, where, key);
    if (!(o.transparentError >= 0.0 && o.transparentError <= 1e-2)) {
      bad(where, key, "must be in [0, 0.01]");
    }
  } else if (key == "early_termination") {
    o.earlyTerminationAlpha = parseDouble(value, where, key);
    if (!(o.earlyTerminationAlpha > 0.0 && o.earlyTerminationAlpha <= 1.0)) {
      bad(where, key, "must be in (0, 1]");
    }
  } else if (key == "bricks") {
    const auto g = parseGrid(value, 3, where, key);
    o.bricksX = g[0];
    o.bricksY = g[1];
    o.bricksZ = g[2];
  } else if (key == "step") {
    o.stepVoxels = parseDouble(value, where, key);
    if (!(o.stepVoxels >= 1e-3 && o.stepVoxels <= 100.0))
      bad(where, key, "must be in [0.001, 100] voxels");
  } else if (key == "blend") {
    o.blend = parseEnum<BlendSchedule>(
        value, {{"pipeline", BlendSchedule::Pipeline}, {"tree", BlendSchedule::Tree}}, where, key);
  } else if (key == "bvh_quality") {
    o.bvhQuality = parseEnum<BvhQuality>(
        value,
        {{"low", BvhQuality::Low}, {"medium", BvhQuality::Medium}, {"high", BvhQuality::High}},
        where, key);
  } else if (key == "octree_leaf_capacity") {
    o.octree.leafCapacity = static_cast<int>(parseInt(value, where, key, 1, 1 << 20));
  } else if (key == "octree_max_depth") {
    o.octree.maxDepth = static_cast<int>(parseInt(value, where, key, 0, 30));
  } else if (key == "partial_table_size") {
    o.integrator.partialTableSize = static_cast<int>(parseInt(value, where, key, 2, 1 << 16));
  } else if (key == "preintegrated_table_size") {
    o.integrator.preintegratedTableSize = static_cast<int>(parseInt(value, where, key, 2, 1024));
  } else if (key == "brick_halo") {
    o.brickHalo = parseBool(value, where, key);
  } else if (key == "vector_spans") {
    o.vectorSpans = parseBool(value, where, key);
  } else if (key == "max_memory") {
    o.maxMemoryBytes = parseByteSize(value, where, key);
  } else {
    bad(where, key, "unknown render option");
  }
}

const char* toString(MethodKind kind) {
  switch (kind) {
    case MethodKind::ZSweep:
      return "zsweep";
    case MethodKind::Reference:
      return "reference";
    case MethodKind::Raycast:
      return "raycast";
    case MethodKind::Bricks:
      return "bricks";
  }
  return "?";
}
const char* toString(IndexKind kind) {
  switch (kind) {
    case IndexKind::Octree:
      return "octree";
    case IndexKind::Bvh:
      return "bvh";
    case IndexKind::None:
      return "none";
  }
  return "?";
}
const char* toString(IntegratorKind kind) {
  switch (kind) {
    case IntegratorKind::Exact:
      return "exact";
    case IntegratorKind::Partial:
      return "partial";
    case IntegratorKind::Preintegrated:
      return "preintegrated";
    case IntegratorKind::Midpoint:
      return "midpoint";
  }
  return "?";
}
const char* toString(BlendSchedule kind) {
  return kind == BlendSchedule::Pipeline ? "pipeline" : "tree";
}

}  // namespace vf
