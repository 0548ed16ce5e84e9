#include "engine/render_options.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <system_error>
#include <vector>

#include "engine/error.h"
#include "engine/memory_budget.h"

namespace vf {

long long OptionText::integer(long long lo, long long hi) const {
  long long v = 0;
  const char* end = text_.data() + text_.size();
  const auto [ptr, ec] = std::from_chars(text_.data(), end, v);
  if (ec != std::errc() || ptr != end) fail("'" + std::string(text_) + "' is not an integer");
  if (v < lo || v > hi) {
    fail(std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) +
         "]");
  }
  return v;
}

double OptionText::number(double lo, double hi, const char* rangeText) const {
  const std::string s(text_);
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (...) {
    used = 0;
  }
  if (used != s.size() || s.empty() || !std::isfinite(v))
    fail("'" + s + "' is not a finite number");
  if (!(v >= lo && v <= hi)) fail(std::string("must be in ") + rangeText);
  return v;
}

bool OptionText::boolean() const {
  if (text_ == "true" || text_ == "on" || text_ == "1") return true;
  if (text_ == "false" || text_ == "off" || text_ == "0") return false;
  fail("'" + std::string(text_) + "' is not a boolean (true/false)");
}

std::vector<int> OptionText::grid(int parts) const {
  std::vector<int> out;
  std::size_t start = 0;
  while (start <= text_.size()) {
    const std::size_t x = text_.find('x', start);
    const std::string_view part =
        text_.substr(start, x == std::string_view::npos ? text_.npos : x - start);
    out.push_back(static_cast<int>(OptionText(part, where_, keyPath_).integer(1, 4096)));
    if (x == std::string_view::npos) break;
    start = x + 1;
  }
  if (static_cast<int>(out.size()) != parts) {
    fail("'" + std::string(text_) + "' must have " + std::to_string(parts) + " parts like " +
         (parts == 2 ? "16x16" : "2x2x2"));
  }
  return out;
}

std::size_t OptionText::byteSize() const {
  return parseByteSize(text_, where_, keyPath_);
}

void OptionText::fail(const std::string& why) const {
  throwAtKey(where_, keyPath_, why);
}

namespace {

// The reference integrates with its own quadrature (passes/reference/README.md).
bool readsIntegrator(const RenderOptions& o, DataKind) {
  return o.method == MethodKind::ZSweep || o.method == MethodKind::Raycast;
}
bool tiled(const RenderOptions& o) {
  // --distribute image deals the tile grid to the ranks, whatever the method.
  return o.method == MethodKind::ZSweep || o.method == MethodKind::Raycast ||
         o.distribute == DistributeMode::Image;
}

template <NamedEnum E>
std::string choicesOf() {
  return enumChoices<E>();
}

std::string gridText(std::initializer_list<int> parts) {
  std::string out;
  for (const int p : parts) out += (out.empty() ? "" : "x") + std::to_string(p);
  return out;
}

// The table. Rows are in the order `--stats` lists them; a later row may depend on an earlier one
// when set in order (tile_size after tiles: "tiles" clears tile_size).
constexpr OptionSpec kRenderOptions[] = {
    {"method", "--method", "Render method", choicesOf<MethodKind>, "every method",
     [](const RenderOptions&, DataKind) { return true; },
     [](RenderOptions& o, const OptionText& t) { o.method = t.choice<MethodKind>(); },
     [](const RenderOptions& o) -> OptionValue { return std::string(toString(o.method)); }},
    {"threads", "--threads", "Worker threads (0: all cores)", nullptr, "every method",
     [](const RenderOptions&, DataKind) { return true; },
     [](RenderOptions& o, const OptionText& t) {
       o.threads = static_cast<int>(t.integer(0, 1024));
     },
     [](const RenderOptions& o) -> OptionValue { return o.threads; }},
    {"max_memory", "--max-memory",
     "Memory limit in bytes, e.g. 2G or 512M (0: none): loading and rendering refuse to need more",
     nullptr, "every method", [](const RenderOptions&, DataKind) { return true; },
     [](RenderOptions& o, const OptionText& t) { o.maxMemoryBytes = t.byteSize(); },
     [](const RenderOptions& o) -> OptionValue {
       return static_cast<long long>(o.maxMemoryBytes);
     }},
    {"tiles", "--tiles", "Tile grid, e.g. 16x16 (clears tile_size)", nullptr,
     "zsweep, raycast, --distribute image",
     [](const RenderOptions& o, DataKind) { return tiled(o); },
     [](RenderOptions& o, const OptionText& t) {
       const std::vector<int> g = t.grid(2);
       o.tiles = TileOptions{g[0], g[1], 0};
     },
     [](const RenderOptions& o) -> OptionValue {
       return gridText({o.tiles.tilesX, o.tiles.tilesY});
     }},
    {"tile_size", "--tile-size", "Square tiles of N pixels, overriding the grid (0: the grid)",
     nullptr, "zsweep, raycast, --distribute image",
     [](const RenderOptions& o, DataKind) { return tiled(o); },
     [](RenderOptions& o, const OptionText& t) {
       o.tiles.tileSizePx = static_cast<int>(t.integer(0, 16384));
     },
     [](const RenderOptions& o) -> OptionValue { return o.tiles.tileSizePx; }},
    {"index", "--index", "Spatial index of the faces", choicesOf<IndexKind>, "zsweep",
     [](const RenderOptions& o, DataKind) { return o.method == MethodKind::ZSweep; },
     [](RenderOptions& o, const OptionText& t) { o.index.kind = t.choice<IndexKind>(); },
     [](const RenderOptions& o) -> OptionValue { return std::string(toString(o.index.kind)); }},
    {"octree_leaf_capacity", nullptr, "Vertices per octree leaf before it splits", nullptr,
     "zsweep with index octree",
     [](const RenderOptions& o, DataKind) {
       return o.method == MethodKind::ZSweep && o.index.kind == IndexKind::Octree;
     },
     [](RenderOptions& o, const OptionText& t) {
       o.index.octree.leafCapacity = static_cast<int>(t.integer(1, 1 << 20));
     },
     [](const RenderOptions& o) -> OptionValue { return o.index.octree.leafCapacity; }},
    {"octree_max_depth", nullptr, "Deepest octree level", nullptr, "zsweep with index octree",
     [](const RenderOptions& o, DataKind) {
       return o.method == MethodKind::ZSweep && o.index.kind == IndexKind::Octree;
     },
     [](RenderOptions& o, const OptionText& t) {
       o.index.octree.maxDepth = static_cast<int>(t.integer(0, 30));
     },
     [](const RenderOptions& o) -> OptionValue { return o.index.octree.maxDepth; }},
    {"bvh_quality", nullptr, "Embree BVH build quality (Morton, binned SAH, spatial splits)",
     choicesOf<BvhQuality>, "zsweep with index bvh, raycast",
     [](const RenderOptions& o, DataKind) {
       return o.method == MethodKind::Raycast ||
              (o.method == MethodKind::ZSweep && o.index.kind == IndexKind::Bvh);
     },
     [](RenderOptions& o, const OptionText& t) { o.index.bvhQuality = t.choice<BvhQuality>(); },
     [](const RenderOptions& o) -> OptionValue {
       return std::string(toString(o.index.bvhQuality));
     }},
    {"integrator", "--integrator", "Ray-segment integrator", choicesOf<IntegratorKind>,
     "zsweep, raycast", readsIntegrator,
     [](RenderOptions& o, const OptionText& t) { o.integrator.kind = t.choice<IntegratorKind>(); },
     [](const RenderOptions& o) -> OptionValue {
       return std::string(toString(o.integrator.kind));
     }},
    {"partial_table_size", nullptr, "Psi table entries per axis", nullptr,
     "the mesh methods with integrator partial",
     [](const RenderOptions& o, DataKind d) {
       return readsIntegrator(o, d) && o.integrator.kind == IntegratorKind::Partial;
     },
     [](RenderOptions& o, const OptionText& t) {
       o.integrator.partialTableSize = static_cast<int>(t.integer(2, 1 << 16));
     },
     [](const RenderOptions& o) -> OptionValue { return o.integrator.partialTableSize; }},
    {"preintegrated_table_size", nullptr, "Entries per axis of the 3-D preintegration table",
     nullptr, "the mesh methods with integrator preintegrated",
     [](const RenderOptions& o, DataKind d) {
       return readsIntegrator(o, d) && o.integrator.kind == IntegratorKind::Preintegrated;
     },
     [](RenderOptions& o, const OptionText& t) {
       o.integrator.preintegratedTableSize = static_cast<int>(t.integer(2, 1024));
     },
     [](const RenderOptions& o) -> OptionValue { return o.integrator.preintegratedTableSize; }},
    {"early_compositing", "--early-compositing", "Composite pixel entries as the sweep passes them",
     nullptr, "zsweep",
     [](const RenderOptions& o, DataKind) { return o.method == MethodKind::ZSweep; },
     [](RenderOptions& o, const OptionText& t) { o.zsweep.earlyCompositing = t.boolean(); },
     [](const RenderOptions& o) -> OptionValue { return o.zsweep.earlyCompositing; }},
    {"skip_transparent", "--skip-transparent",
     "Leave out the cells the transfer function makes transparent", nullptr, "zsweep",
     [](const RenderOptions& o, DataKind) { return o.method == MethodKind::ZSweep; },
     [](RenderOptions& o, const OptionText& t) { o.zsweep.skipTransparentCells = t.boolean(); },
     [](const RenderOptions& o) -> OptionValue { return o.zsweep.skipTransparentCells; }},
    {"transparent_error", nullptr,
     "Largest change of any pixel channel a left-out cell may cause (0: exact zeros only)", nullptr,
     "zsweep with skip_transparent on",
     [](const RenderOptions& o, DataKind) {
       return o.method == MethodKind::ZSweep && o.zsweep.skipTransparentCells;
     },
     [](RenderOptions& o, const OptionText& t) {
       o.zsweep.transparentError = t.number(0.0, 1e-2, "[0, 0.01]");
     },
     [](const RenderOptions& o) -> OptionValue { return o.zsweep.transparentError; }},
    {"vector_spans", nullptr, "AVX2 row spans (off: scalar, for tests)", nullptr, "zsweep",
     [](const RenderOptions& o, DataKind) { return o.method == MethodKind::ZSweep; },
     [](RenderOptions& o, const OptionText& t) { o.zsweep.vectorSpans = t.boolean(); },
     [](const RenderOptions& o) -> OptionValue { return o.zsweep.vectorSpans; }},
    {"early_termination", nullptr, "Accumulated alpha at which a ray stops, in (0, 1]", nullptr,
     "raycast", [](const RenderOptions& o, DataKind) { return o.method == MethodKind::Raycast; },
     [](RenderOptions& o, const OptionText& t) {
       // The lower bound is open: the smallest positive double stands for it.
       o.raycast.earlyTerminationAlpha = t.number(0x1p-1074, 1.0, "(0, 1]");
     },
     [](const RenderOptions& o) -> OptionValue { return o.raycast.earlyTerminationAlpha; }},
    {"bricks", "--bricks", "Brick grid for volumes, e.g. 2x2x2", nullptr, "bricks",
     [](const RenderOptions& o, DataKind) { return o.method == MethodKind::Bricks; },
     [](RenderOptions& o, const OptionText& t) {
       const std::vector<int> g = t.grid(3);
       o.bricks.bricksX = g[0];
       o.bricks.bricksY = g[1];
       o.bricks.bricksZ = g[2];
     },
     [](const RenderOptions& o) -> OptionValue {
       return gridText({o.bricks.bricksX, o.bricks.bricksY, o.bricks.bricksZ});
     }},
    {"step", "--step", "Volume sample step in voxels", nullptr, "bricks",
     [](const RenderOptions& o, DataKind) { return o.method == MethodKind::Bricks; },
     [](RenderOptions& o, const OptionText& t) {
       o.bricks.stepVoxels = t.number(1e-3, 100.0, "[0.001, 100] voxels");
     },
     [](const RenderOptions& o) -> OptionValue { return o.bricks.stepVoxels; }},
    {"blend", "--blend", "Brick blending schedule", choicesOf<BlendSchedule>, "bricks",
     [](const RenderOptions& o, DataKind) { return o.method == MethodKind::Bricks; },
     [](RenderOptions& o, const OptionText& t) { o.bricks.blend = t.choice<BlendSchedule>(); },
     [](const RenderOptions& o) -> OptionValue { return std::string(toString(o.bricks.blend)); }},
    {"brick_halo", nullptr, "One voxel of overlap between bricks (off: for tests)", nullptr,
     "bricks", [](const RenderOptions& o, DataKind) { return o.method == MethodKind::Bricks; },
     [](RenderOptions& o, const OptionText& t) { o.bricks.halo = t.boolean(); },
     [](const RenderOptions& o) -> OptionValue { return o.bricks.halo; }},
    {"distribute", "--distribute",
     "Across MPI ranks under mpirun: image (each rank renders a share of the tiles), data (each "
     "rank holds a box of a volume's bricks); without mpirun, the one-node image",
     choicesOf<DistributeMode>, "every method (data: bricks)",
     [](const RenderOptions&, DataKind) { return true; },
     [](RenderOptions& o, const OptionText& t) { o.distribute = t.choice<DistributeMode>(); },
     [](const RenderOptions& o) -> OptionValue { return std::string(toString(o.distribute)); }},
    {"composite", "--composite",
     "How the ranks composite: exact (direct send), sepia (a pipeline through the ranks)",
     choicesOf<CompositeSchedule>, "--distribute data",
     [](const RenderOptions& o, DataKind) { return o.distribute == DistributeMode::Data; },
     [](RenderOptions& o, const OptionText& t) { o.composite = t.choice<CompositeSchedule>(); },
     [](const RenderOptions& o) -> OptionValue { return std::string(toString(o.composite)); }},
};

}  // namespace

std::span<const OptionSpec> renderOptionTable() {
  return kRenderOptions;
}

const OptionSpec* findRenderOption(std::string_view key) {
  for (const OptionSpec& spec : kRenderOptions) {
    if (key == spec.key) return &spec;
  }
  return nullptr;
}

void setRenderOption(RenderOptions& options, std::string_view key, std::string_view value,
                     const std::string& where, const std::string& keyPath) {
  const std::string path = keyPath.empty() ? std::string(key) : keyPath;
  const OptionSpec* spec = findRenderOption(key);
  if (spec == nullptr) throwAtKey(where, path, "unknown render option");
  spec->set(options, OptionText(value, where, path));
  std::erase_if(options.given, [&](const GivenOption& g) { return g.key == key; });
  options.given.push_back(GivenOption{std::string(key), where, path});
}

std::vector<std::pair<std::string, OptionValue>> renderOptionValues(const RenderOptions& options) {
  std::vector<std::pair<std::string, OptionValue>> out;
  for (const OptionSpec& spec : kRenderOptions) out.emplace_back(spec.key, spec.get(options));
  return out;
}

std::string formatOptionValue(const OptionValue& value) {
  struct Format {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(long long v) const { return std::to_string(v); }
    std::string operator()(double v) const {
      char text[32];
      const auto [end, ec] = std::to_chars(text, text + sizeof text, v);  // shortest round trip
      return ec == std::errc() ? std::string(text, end) : std::to_string(v);
    }
    std::string operator()(const std::string& s) const { return s; }
  };
  return std::visit(Format{}, value);
}

std::string optionHelp(const OptionSpec& spec) {
  std::string out = spec.help;
  out += " (";
  if (spec.choices != nullptr) out += spec.choices() + "; ";
  out += "default " + formatOptionValue(spec.get(RenderOptions{}));
  out += std::string("; read by ") + spec.readBy + ")";
  return out;
}

void checkOptionsRead(const RenderOptions& options, DataKind data) {
  for (const GivenOption& given : options.given) {
    const OptionSpec* spec = findRenderOption(given.key);
    if (spec == nullptr || spec->isRead(options, data)) continue;
    throw UsageError(given.where + ": key '" + given.keyPath + "': method '" +
                     toString(options.method) + "' on a " + toString(data) +
                     " does not read this option (read by " + spec->readBy + ")");
  }
}

}  // namespace vf
