#include "datasets/volume_decode.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <climits>
#include <cstring>
#include <iterator>
#include <limits>
#include <system_error>
#include <type_traits>

#include <zlib.h>

#include "engine/error.h"

namespace vf::detail {
namespace {

// The unsigned integer of N bytes, which byte swaps operate on.
template <std::size_t N>
using UnsignedOfSize = std::conditional_t<
    N == 1, uint8_t,
    std::conditional_t<N == 2, uint16_t, std::conditional_t<N == 4, uint32_t, uint64_t>>>;

template <typename U>
U byteSwap(U v) {
  if constexpr (sizeof(U) == 1) {
    return v;
  } else if constexpr (sizeof(U) == 2) {
    return __builtin_bswap16(v);
  } else if constexpr (sizeof(U) == 4) {
    return __builtin_bswap32(v);
  } else {
    return __builtin_bswap64(v);
  }
}

// memcpy because file data has no alignment; the two loops keep the common case branch-free.
template <typename T>
void decodeAs(const unsigned char* bytes, std::size_t count, bool swap, float* out) {
  using U = UnsignedOfSize<sizeof(T)>;
  if (!swap) {
    for (std::size_t i = 0; i < count; ++i) {
      T value;
      std::memcpy(&value, bytes + i * sizeof(T), sizeof(T));
      out[i] = static_cast<float>(value);
    }
    return;
  }
  for (std::size_t i = 0; i < count; ++i) {
    U bits;
    std::memcpy(&bits, bytes + i * sizeof(T), sizeof(T));
    bits = byteSwap(bits);
    T value;
    std::memcpy(&value, &bits, sizeof(T));
    out[i] = static_cast<float>(value);
  }
}

bool isSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

}  // namespace

std::size_t sampleBytes(SampleType type) {
  return visitSampleType(type, [](auto tag) { return sizeof(typename decltype(tag)::type); });
}

const char* sampleTypeName(SampleType type) {
  static constexpr const char* kNames[] = {"int8",   "uint8", "int16",  "uint16",  "int32",
                                           "uint32", "int64", "uint64", "float32", "float64"};
  const auto index = static_cast<std::size_t>(type);
  return index < std::size(kNames) ? kNames[index] : "unknown";
}

ScalarType closestScalarType(SampleType type) {
  switch (type) {
    case SampleType::U8:
      return ScalarType::U8;
    case SampleType::I8:  // int8 fits in int16 without loss
    case SampleType::I16:
      return ScalarType::I16;
    case SampleType::U16:
      return ScalarType::U16;
    default:
      return ScalarType::F32;
  }
}

void decodeSamples(const unsigned char* bytes, std::size_t count, SampleType type, bool bigEndian,
                   float* out) {
  const bool swap = bigEndian != (std::endian::native == std::endian::big);
  visitSampleType(
      type, [&](auto tag) { decodeAs<typename decltype(tag)::type>(bytes, count, swap, out); });
}

std::size_t checkedVoxelCount(const std::array<long long, 3>& dims, std::size_t bytesPerSample,
                              const std::string& file, long long line) {
  std::size_t count = 1;
  for (int axis = 0; axis < 3; ++axis) {
    const long long n = dims[static_cast<std::size_t>(axis)];
    if (n < 1) {
      throwAtLine(file, line,
                  "size " + std::to_string(n) + " on axis " + std::to_string(axis) +
                      " (every size must be at least 1)");
    }
    if (n > INT_MAX) {
      throwAtLine(file, line,
                  "size " + std::to_string(n) + " on axis " + std::to_string(axis) +
                      " exceeds the largest supported size " + std::to_string(INT_MAX));
    }
    if (__builtin_mul_overflow(count, static_cast<std::size_t>(n), &count)) {
      throwAtLine(file, line, "the product of the sizes overflows");
    }
  }
  std::size_t byteCount = 0;
  if (__builtin_mul_overflow(count, bytesPerSample, &byteCount) ||
      count > std::vector<float>().max_size()) {
    throwAtLine(file, line, "the product of the sizes overflows");
  }
  return count;
}

std::vector<unsigned char> inflateExactly(const unsigned char* data, std::size_t size,
                                          std::size_t expectedBytes, DeflateWrapper wrapper,
                                          const std::string& file, long long baseOffset) {
  z_stream stream{};
  const int windowBits = wrapper == DeflateWrapper::Gzip ? 16 + MAX_WBITS : MAX_WBITS;
  if (inflateInit2(&stream, windowBits) != Z_OK) {
    throwAtOffset(file, baseOffset, "cannot initialise zlib");
  }
  struct StreamGuard {
    z_stream* stream;
    ~StreamGuard() { inflateEnd(stream); }
  } guard{&stream};

  const char* what = wrapper == DeflateWrapper::Gzip ? "gzip" : "zlib";
  // Deflate cannot expand by more than about 1032:1, so a larger claim is a lie about the sizes.
  constexpr std::size_t kMaxDeflateRatio = 1032;
  if (expectedBytes / kMaxDeflateRatio > size + 1024) {
    throwAtOffset(file, baseOffset,
                  "the header describes " + std::to_string(expectedBytes) + " bytes, more than " +
                      std::to_string(size) + " bytes of " + what + " data can hold");
  }
  // One byte of room past the expected size so that extra data is detected, not truncated.
  const std::size_t limit = expectedBytes + 1;
  std::vector<unsigned char> out;
  std::size_t produced = 0;
  std::size_t fed = 0;
  constexpr std::size_t kMaxChunk = std::size_t{1} << 30;  // zlib counts in 32-bit uInt
  while (true) {
    if (produced == out.size()) {
      if (out.size() >= limit) break;
      out.resize(std::min(limit, std::max<std::size_t>(out.size() * 2, std::size_t{1} << 16)));
    }
    if (stream.avail_in == 0 && fed < size) {
      const std::size_t chunk = std::min(size - fed, kMaxChunk);
      stream.next_in = const_cast<Bytef*>(data + fed);
      stream.avail_in = static_cast<uInt>(chunk);
      fed += chunk;
    }
    const std::size_t room = std::min(out.size() - produced, kMaxChunk);
    stream.next_out = out.data() + produced;
    stream.avail_out = static_cast<uInt>(room);
    const int status = inflate(&stream, Z_NO_FLUSH);
    produced += room - stream.avail_out;
    const long long at = baseOffset + static_cast<long long>(stream.total_in);
    if (status == Z_STREAM_END) break;
    if (status == Z_NEED_DICT || status == Z_DATA_ERROR || status == Z_MEM_ERROR ||
        status == Z_STREAM_ERROR) {
      const std::string reason = stream.msg != nullptr ? stream.msg : "corrupt stream";
      throwAtOffset(file, at, std::string("bad ") + what + " data: " + reason);
    }
    if (status == Z_BUF_ERROR && stream.avail_in == 0 && fed == size && produced < out.size()) {
      throwAtOffset(file, at,
                    std::string(what) + " data ends early (decompressed " +
                        std::to_string(produced) + " of " + std::to_string(expectedBytes) +
                        " bytes)");
    }
  }
  const long long at = baseOffset + static_cast<long long>(stream.total_in);
  if (produced > expectedBytes) {
    throwAtOffset(file, at,
                  std::string(what) + " data decompresses to more than the " +
                      std::to_string(expectedBytes) + " bytes the header describes");
  }
  if (produced < expectedBytes) {
    throwAtOffset(file, at,
                  std::string(what) + " data decompresses to " + std::to_string(produced) +
                      " bytes, the header describes " + std::to_string(expectedBytes));
  }
  out.resize(produced);
  return out;
}

std::size_t parseAsciiSamples(std::string_view text, std::size_t count, float* out,
                              const std::string& file, long long firstLine) {
  long long line = firstLine;
  std::size_t pos = 0;
  for (std::size_t i = 0; i < count; ++i) {
    while (pos < text.size() && isSpace(text[pos])) {
      if (text[pos] == '\n') ++line;
      ++pos;
    }
    if (pos == text.size()) {
      throwAtLine(
          file, line,
          "data ends after " + std::to_string(i) + " of " + std::to_string(count) + " values");
    }
    std::size_t end = pos;
    while (end < text.size() && !isSpace(text[end])) ++end;
    const char* first = text.data() + pos;
    const char* last = text.data() + end;
    if (*first == '+') ++first;  // from_chars refuses a leading '+', printf may write one
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec != std::errc() || ptr != last) {
      throwAtLine(file, line, "bad value '" + std::string(text.substr(pos, end - pos)) + "'");
    }
    out[i] = static_cast<float>(value);
    pos = end;
  }
  return pos;
}

bool formatNumberedName(std::string_view pattern, long long index, std::string& out) {
  out.clear();
  int conversions = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') {
      out += pattern[i];
      continue;
    }
    ++i;
    if (i < pattern.size() && pattern[i] == '%') {
      out += '%';
      continue;
    }
    bool zeroPad = false;
    if (i < pattern.size() && pattern[i] == '0') {
      zeroPad = true;
      ++i;
    }
    int width = 0;
    while (i < pattern.size() && pattern[i] >= '0' && pattern[i] <= '9') {
      width = width * 10 + (pattern[i] - '0');
      if (width > 64) return false;
      ++i;
    }
    if (i >= pattern.size() || (pattern[i] != 'd' && pattern[i] != 'i' && pattern[i] != 'u')) {
      return false;
    }
    // Formatted by hand: the pattern comes from a file and must never reach printf.
    const std::string digits = std::to_string(index < 0 ? -index : index);
    const std::size_t used = digits.size() + (index < 0 ? 1 : 0);
    const std::size_t fill =
        used < static_cast<std::size_t>(width) ? static_cast<std::size_t>(width) - used : 0;
    if (!zeroPad) out.append(fill, ' ');
    if (index < 0) out += '-';
    if (zeroPad) out.append(fill, '0');
    out += digits;
    ++conversions;
  }
  return conversions == 1;
}

long long lineOfOffset(std::string_view text, std::size_t offset) {
  offset = std::min(offset, text.size());
  return 1 + static_cast<long long>(std::count(text.begin(), text.begin() + offset, '\n'));
}

}  // namespace vf::detail
