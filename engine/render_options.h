#pragma once
// Typed render options, and the one table of their textual keys that scene "render" blocks, CLI
// flags, `--option KEY=VALUE`, `--stats`, bench records and the CLI help all read. Strings become
// enums only here (the config boundary). Each extension point takes only its own part: an index
// its IndexOptions, an integrator its IntegratorOptions, bricks their BrickOptions.
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace vf {

enum class MethodKind { ZSweep, Reference, Raycast, Bricks };
enum class IndexKind { Octree, Bvh, None };
enum class IntegratorKind { Exact, Partial, Preintegrated, Midpoint };
enum class BlendSchedule { Pipeline, Tree };
enum class BvhQuality { Low, Medium, High };
// What a scene holds; whether a method reads an option may depend on it (the reference reads
// `step` for volumes and `integrator` for meshes).
enum class DataKind { Mesh, Volume };
// Across MPI ranks (distributed/): off, every rank renders a share of the tiles (image), or every
// rank holds a box of the volume's bricks (data).
enum class DistributeMode { Off, Image, Data };
// How ranks composite their sub-images in data mode (distributed/compositor.h).
enum class CompositeSchedule { Exact, Sepia };

// One name table per enum: parsing, toString and the help's list of choices read it. Adding a
// value to an enum is one row here (and its case in the enum's factory).
template <class E>
struct EnumName {
  E value;
  const char* name;
};
template <class E>
struct EnumNames;
template <>
struct EnumNames<MethodKind> {
  static constexpr EnumName<MethodKind> table[] = {{MethodKind::ZSweep, "zsweep"},
                                                   {MethodKind::Reference, "reference"},
                                                   {MethodKind::Raycast, "raycast"},
                                                   {MethodKind::Bricks, "bricks"}};
};
template <>
struct EnumNames<IndexKind> {
  static constexpr EnumName<IndexKind> table[] = {
      {IndexKind::Octree, "octree"}, {IndexKind::Bvh, "bvh"}, {IndexKind::None, "none"}};
};
template <>
struct EnumNames<IntegratorKind> {
  static constexpr EnumName<IntegratorKind> table[] = {
      {IntegratorKind::Exact, "exact"},
      {IntegratorKind::Partial, "partial"},
      {IntegratorKind::Preintegrated, "preintegrated"},
      {IntegratorKind::Midpoint, "midpoint"}};
};
template <>
struct EnumNames<BlendSchedule> {
  static constexpr EnumName<BlendSchedule> table[] = {{BlendSchedule::Pipeline, "pipeline"},
                                                      {BlendSchedule::Tree, "tree"}};
};
template <>
struct EnumNames<BvhQuality> {
  static constexpr EnumName<BvhQuality> table[] = {
      {BvhQuality::Low, "low"}, {BvhQuality::Medium, "medium"}, {BvhQuality::High, "high"}};
};
template <>
struct EnumNames<DistributeMode> {
  static constexpr EnumName<DistributeMode> table[] = {{DistributeMode::Off, "off"},
                                                       {DistributeMode::Image, "image"},
                                                       {DistributeMode::Data, "data"}};
};
template <>
struct EnumNames<CompositeSchedule> {
  static constexpr EnumName<CompositeSchedule> table[] = {{CompositeSchedule::Exact, "exact"},
                                                          {CompositeSchedule::Sepia, "sepia"}};
};
template <>
struct EnumNames<DataKind> {
  static constexpr EnumName<DataKind> table[] = {{DataKind::Mesh, "mesh"},
                                                 {DataKind::Volume, "volume"}};
};

template <class E>
concept NamedEnum = requires {
  EnumNames<E>::table;
};

template <NamedEnum E>
const char* toString(E value) {
  for (const auto& entry : EnumNames<E>::table) {
    if (entry.value == value) return entry.name;
  }
  return "?";
}

template <NamedEnum E>
std::optional<E> enumFromName(std::string_view name) {
  for (const auto& entry : EnumNames<E>::table) {
    if (name == entry.name) return entry.value;
  }
  return std::nullopt;
}

// "zsweep | reference | raycast | bricks".
template <NamedEnum E>
std::string enumChoices(std::string_view separator = " | ") {
  std::string out;
  for (const auto& entry : EnumNames<E>::table) {
    if (!out.empty()) out += separator;
    out += entry.name;
  }
  return out;
}

struct IntegratorOptions {
  IntegratorKind kind = IntegratorKind::Exact;
  int partialTableSize = 256;        // Psi table entries per axis (partial)
  int preintegratedTableSize = 128;  // entries per axis of the 3-D table (preintegrated)
};

struct OctreeOptions {
  int leafCapacity = 64;  // vertices per leaf before it splits
  int maxDepth = 12;
};

// ZSWEEP's face index; the ray caster's Embree scene reads bvhQuality too.
struct IndexOptions {
  IndexKind kind = IndexKind::Octree;
  OctreeOptions octree;
  BvhQuality bvhQuality = BvhQuality::Medium;
};

// The screen tiles of the tile-parallel mesh methods (ZSWEEP, raycast).
struct TileOptions {
  int tilesX = 16;
  int tilesY = 16;
  int tileSizePx = 0;  // when > 0, overrides the grid: square tiles of this size
};

struct ZSweepOptions {
  bool earlyCompositing = true;
  // ZSWEEP leaves out the cells whose light moves no pixel channel by more than
  // transparentError in all (0: only cells of exactly zero extinction, which move no bit).
  bool skipTransparentCells = true;
  double transparentError = 1e-6;
  bool vectorSpans = true;  // debug switch: false keeps the row spans scalar
};

struct RaycastOptions {
  double earlyTerminationAlpha = 1.0;  // a ray stops at this accumulated alpha
};

// Sepia-2 bricks; the volume reference samples stepVoxels finer.
struct BrickOptions {
  int bricksX = 2, bricksY = 2, bricksZ = 2;
  double stepVoxels = 1.0;  // volume sample step in voxels
  BlendSchedule blend = BlendSchedule::Pipeline;
  bool halo = true;  // debug switch for the stability tests
};

// An option set by its key (scene "render" block, CLI flag, bench point), kept so that one the
// chosen method does not read is reported (checkOptionsRead) naming where it was set.
struct GivenOption {
  std::string key;
  std::string where;    // the scene file, "command line", "bench point ..."
  std::string keyPath;  // as the source names it, e.g. "render.tiles" in a scene file
};

struct RenderOptions {
  MethodKind method = MethodKind::ZSweep;
  int threads = 0;                 // 0: all cores
  std::size_t maxMemoryBytes = 0;  // max_memory: loaders and renderers refuse more (0: no limit)
  TileOptions tiles;
  IndexOptions index;
  IntegratorOptions integrator;
  ZSweepOptions zsweep;
  RaycastOptions raycast;
  BrickOptions bricks;
  DistributeMode distribute = DistributeMode::Off;  // acts only under an MPI launcher
  CompositeSchedule composite = CompositeSchedule::Exact;
  std::vector<GivenOption> given;  // in the order set; a key set again keeps its latest source
};

// An option's value as `--stats` and bench records print it (JSON scalars).
using OptionValue = std::variant<bool, long long, double, std::string>;

// Parses one option's value text; throws DataError "<where>: key '<keyPath>': ...".
class OptionText {
 public:
  OptionText(std::string_view text, const std::string& where, const std::string& keyPath)
      : text_(text), where_(where), keyPath_(keyPath) {}
  std::string_view text() const { return text_; }
  long long integer(long long lo, long long hi) const;
  double number(double lo, double hi, const char* rangeText) const;  // finite, in [lo, hi]
  bool boolean() const;                                              // true/on/1, false/off/0
  std::vector<int> grid(int parts) const;  // "16x16" (2 parts), "2x2x2" (3 parts)
  std::size_t byteSize() const;            // "512M", "2G" (engine/memory_budget.h)
  template <NamedEnum E>
  E choice() const {
    if (const auto v = enumFromName<E>(text_)) return *v;
    fail("'" + std::string(text_) + "' is not one of: " + enumChoices<E>(", "));
  }
  [[noreturn]] void fail(const std::string& why) const;

 private:
  std::string_view text_;
  const std::string& where_;
  const std::string& keyPath_;
};

// One row per option. To add an option: a field in RenderOptions (or the part an extension point
// reads), then one row in kRenderOptions (render_options.cpp) with its key, CLI flag (or none),
// help, who reads it, and how it is set from text and printed; parsing, `--stats`, bench records,
// the CLI help and the unread-option check follow from the row. The default is the value a
// default-constructed RenderOptions prints.
struct OptionSpec {
  const char* key;
  const char* flag;  // CLI flag such as "--tiles"; nullptr: only `--option KEY=VALUE`
  const char* help;
  std::string (*choices)();  // the allowed names of an enum option, else nullptr
  const char* readBy;        // who reads it, for help and errors
  bool (*isRead)(const RenderOptions&, DataKind);
  void (*set)(RenderOptions&, const OptionText&);
  OptionValue (*get)(const RenderOptions&);
};

std::span<const OptionSpec> renderOptionTable();
// The row of a key, or nullptr.
const OptionSpec* findRenderOption(std::string_view key);

// Sets one option from its key and value text and records it in options.given. keyPath names the
// key in errors (empty: the key itself). Throws DataError "<where>: key '<keyPath>': ..." for an
// unknown key or a bad value.
void setRenderOption(RenderOptions& options, std::string_view key, std::string_view value,
                     const std::string& where, const std::string& keyPath = "");

// Every option's current value in table order (the `--stats` "options" object, bench records).
std::vector<std::pair<std::string, OptionValue>> renderOptionValues(const RenderOptions& options);
// The value as text that setRenderOption reads back to the same value.
std::string formatOptionValue(const OptionValue& value);
// "help (one of: a | b; default x; read by: y)" for the CLI help.
std::string optionHelp(const OptionSpec& spec);

// A usage error (exit 2) naming where and by which key the first option in options.given was set
// that the chosen method does not read for this kind of data, and who does read it: the option
// would be silently ignored otherwise.
void checkOptionsRead(const RenderOptions& options, DataKind data);

}  // namespace vf
