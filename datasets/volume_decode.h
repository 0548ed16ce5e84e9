#pragma once
// Private to datasets/: the pieces the volume readers share (sample decoding, checked sizes,
// inflate, ASCII samples, numbered file names; file reads are file_read.h).
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "engine/volume.h"

namespace vf::detail {

// Sample types as stored in files; every one is converted to float on read.
enum class SampleType { I8, U8, I16, U16, I32, U32, I64, U64, F32, F64 };

// The C++ types of the samples, in SampleType's order.
template <class... T>
struct SampleTypeList {};
using SampleCppTypes = SampleTypeList<int8_t, uint8_t, int16_t, uint16_t, int32_t, uint32_t,
                                      int64_t, uint64_t, float, double>;

// Calls visit(std::type_identity<T>{}) for the index-th type of the list, and returns its result.
template <class Visit, class First, class... Rest>
decltype(auto) visitSampleTypeAt(std::size_t index, Visit&& visit, SampleTypeList<First, Rest...>) {
  if constexpr (sizeof...(Rest) > 0) {
    if (index != 0) return visitSampleTypeAt(index - 1, visit, SampleTypeList<Rest...>{});
  }
  return visit(std::type_identity<First>{});
}

// Calls visit(std::type_identity<T>{}), T the C++ type of the samples, and returns its result.
template <class Visit>
decltype(auto) visitSampleType(SampleType type, Visit&& visit) {
  return visitSampleTypeAt(static_cast<std::size_t>(type), visit, SampleCppTypes{});
}

std::size_t sampleBytes(SampleType type);
const char* sampleTypeName(SampleType type);
// The engine type that holds the file's values best (wider integers and doubles become f32).
ScalarType closestScalarType(SampleType type);

// Converts `count` samples stored from `bytes` (no alignment needed) in the given byte order.
void decodeSamples(const unsigned char* bytes, std::size_t count, SampleType type, bool bigEndian,
                   float* out);

// dims[0]*dims[1]*dims[2] for dims in [1, INT_MAX], refusing zero, negative and products whose
// byte count (times `bytesPerSample`) overflows; errors name `file` and `line` (0: whole file).
std::size_t checkedVoxelCount(const std::array<long long, 3>& dims, std::size_t bytesPerSample,
                              const std::string& file, long long line);

enum class DeflateWrapper { Gzip, Zlib };
// Inflates one stream into exactly `expectedBytes`; the output grows only as data really
// decompresses, so a header that lies about sizes cannot make it allocate. Errors name `file` and
// the byte offset (baseOffset + position in `data`) where the stream went wrong or ended.
std::vector<unsigned char> inflateExactly(const unsigned char* data, std::size_t size,
                                          std::size_t expectedBytes, DeflateWrapper wrapper,
                                          const std::string& file, long long baseOffset);

// Parses `count` whitespace-separated numbers from text; `firstLine` is the line number of
// text[0] in `file`, so errors say where a value is bad or missing. Returns the bytes consumed.
std::size_t parseAsciiSamples(std::string_view text, std::size_t count, float* out,
                              const std::string& file, long long firstLine);

// Expands a printf-like pattern holding one %d (optionally %0Nd or %Nd, and %% for '%') for
// `index`; returns false when the pattern is not of that form.
bool formatNumberedName(std::string_view pattern, long long index, std::string& out);

// Where a file keeps a volume's samples as one uncompressed run, x fastest, so that a sub-box can
// be read without the rest (VolumeBoxReader).
struct RawSampleRun {
  Volume geometry;  // dims, spacing, origin, source type and field name; no voxels
  std::filesystem::path file;
  std::uintmax_t offset = 0;  // of the first sample; the file holds all of them from there
  SampleType type = SampleType::F32;
  bool bigEndian = false;
};
// Per format, from the header alone: the run, or nullopt when the samples are not one raw run
// (compressed, ascii or hex, several files or pieces). A bad header throws as the whole-volume
// reader does.
std::optional<RawSampleRun> nrrdSampleRun(const std::filesystem::path& path);
std::optional<RawSampleRun> vtiSampleRun(const std::filesystem::path& path);
RawSampleRun rawSidecarSampleRun(const std::filesystem::path& jsonSidecar);
// The samples [lo, lo + dims) of a run as floats, x fastest.
std::vector<float> readRunBox(const RawSampleRun& run, glm::ivec3 lo, glm::ivec3 dims);

// Line number (1-based) of byte `offset` in text.
long long lineOfOffset(std::string_view text, std::size_t offset);

}  // namespace vf::detail
