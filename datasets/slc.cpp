// VolVis SLC, as vtkSLCReader reads it: an ASCII header (magic 11111; x y z sizes and bits per
// voxel; voxel sizes; units, source, modification, compression), an icon ("w h X" then three
// w*h colour planes), then one 8-bit plane per z slice, stored as is or run-length encoded
// ("<nbytes> X" then runs: byte c, n = c & 0x7f, n == 0 ends; c & 0x80 copies the next n bytes,
// otherwise the next byte repeats n times).
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "datasets/file_read.h"
#include "datasets/volume_decode.h"
#include "datasets/volume_io.h"
#include "engine/error.h"

namespace vf {
namespace {

// Reads whitespace-separated header values, keeping the line number for errors.
class HeaderCursor {
 public:
  HeaderCursor(const std::vector<unsigned char>& bytes, std::string file)
      : bytes_(bytes), file_(std::move(file)) {}

  long long integer(const char* what) { return number<long long>(what); }
  double real(const char* what) { return number<double>(what); }

  // The next token as a whole number (long long) or a real (double).
  template <typename T>
  T number(const char* what) {
    const std::string token = next(what);
    std::size_t used = 0;
    T value = 0;
    try {
      if constexpr (std::is_integral_v<T>) {
        value = std::stoll(token, &used);
      } else {
        value = std::stod(token, &used);
      }
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != token.size() || token.empty()) {
      fail(std::string("bad ") + what + " '" + token + "'");
    }
    return value;
  }

  // The 'X' that ends an icon or slice size; binary data starts right after it.
  void marker(const char* what) {
    skipSpace();
    if (pos_ >= bytes_.size() || bytes_[pos_] != 'X') {
      fail(std::string("expected 'X' after the ") + what);
    }
    ++pos_;
  }

  std::size_t position() const { return pos_; }
  void advance(std::size_t n) { pos_ += n; }
  std::size_t remaining() const { return bytes_.size() - pos_; }
  long long line() const { return line_; }
  // Past the icon the file is binary: errors name byte offsets instead of lines.
  void enterData() { inData_ = true; }

 private:
  [[noreturn]] void fail(const std::string& message) const {
    if (inData_) throwAtOffset(file_, static_cast<long long>(pos_), message);
    throwAtLine(file_, line_, message);
  }

  void skipSpace() {
    while (pos_ < bytes_.size() && std::isspace(bytes_[pos_])) {
      if (bytes_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }

  std::string next(const char* what) {
    skipSpace();
    if (pos_ >= bytes_.size()) {
      fail(std::string("file ends before the ") + what);
    }
    const std::size_t begin = pos_;
    while (pos_ < bytes_.size() && !std::isspace(bytes_[pos_]) && pos_ - begin < 64) ++pos_;
    return std::string(reinterpret_cast<const char*>(bytes_.data() + begin), pos_ - begin);
  }

  const std::vector<unsigned char>& bytes_;
  std::string file_;
  std::size_t pos_ = 0;
  long long line_ = 1;
  bool inData_ = false;
};

// Decodes one RLE slice from [begin, end) into exactly `plane` bytes at `out`.
void decodeRleSlice(const std::vector<unsigned char>& bytes, std::size_t begin, std::size_t end,
                    unsigned char* out, std::size_t plane, const std::string& file, long long z) {
  std::size_t in = begin;
  std::size_t written = 0;
  const auto overflow = [&](std::size_t at) {
    throwAtOffset(file, static_cast<long long>(at),
                  "slice " + std::to_string(z) + " decodes to more than its " +
                      std::to_string(plane) + " voxels");
  };
  while (in < end) {
    const unsigned char code = bytes[in++];
    const std::size_t n = code & 0x7fu;
    if (n == 0) break;
    if (written + n > plane) overflow(in - 1);
    if ((code & 0x80u) != 0) {
      if (end - in < n) {
        throwAtOffset(file, static_cast<long long>(end),
                      "slice " + std::to_string(z) + ": literal run passes the slice's end");
      }
      std::copy(bytes.begin() + static_cast<std::ptrdiff_t>(in),
                bytes.begin() + static_cast<std::ptrdiff_t>(in + n), out + written);
      in += n;
    } else {
      if (in >= end) {
        throwAtOffset(file, static_cast<long long>(end),
                      "slice " + std::to_string(z) + ": repeat run has no value");
      }
      std::fill(out + written, out + written + n, bytes[in++]);
    }
    written += n;
  }
  if (written != plane) {
    throwAtOffset(file, static_cast<long long>(in),
                  "slice " + std::to_string(z) + " decodes to " + std::to_string(written) +
                      " voxels, expected " + std::to_string(plane));
  }
}

}  // namespace

Volume readSlcVolume(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::vector<unsigned char> bytes = detail::readWholeFile(path);
  HeaderCursor cursor(bytes, file);

  if (cursor.integer("magic number") != 11111) {
    throwAtLine(file, cursor.line(), "not a VolVis SLC file (magic number 11111 expected)");
  }
  std::array<long long, 3> dims{};
  for (auto& n : dims) n = cursor.integer("size");
  const long long sizeLine = cursor.line();
  const long long bits = cursor.integer("bits per voxel");
  if (bits != 8) {
    throwAtLine(file, cursor.line(),
                std::to_string(bits) + " bits per voxel is not supported (8 is)");
  }
  const std::size_t count = detail::checkedVoxelCount(dims, 1, file, sizeLine);
  glm::dvec3 spacing;
  for (int axis = 0; axis < 3; ++axis) {
    spacing[axis] = cursor.real("voxel size");
    if (!(spacing[axis] > 0.0) || !std::isfinite(spacing[axis])) {
      throwAtLine(file, cursor.line(), "voxel sizes must be positive and finite");
    }
  }
  cursor.integer("units");
  cursor.integer("data source");
  cursor.integer("data modification");
  const long long compression = cursor.integer("compression");
  if (compression != 0 && compression != 1) {
    throwAtLine(file, cursor.line(),
                "compression " + std::to_string(compression) + " is not supported (0 or 1)");
  }
  const long long iconWidth = cursor.integer("icon width");
  const long long iconHeight = cursor.integer("icon height");
  cursor.marker("icon size");
  if (iconWidth < 0 || iconHeight < 0 || iconWidth > (1LL << 20) || iconHeight > (1LL << 20)) {
    throwAtLine(file, cursor.line(), "bad icon size");
  }
  const std::size_t iconBytes =
      3 * static_cast<std::size_t>(iconWidth) * static_cast<std::size_t>(iconHeight);
  if (cursor.remaining() < iconBytes) {
    throwAtOffset(file, static_cast<long long>(bytes.size()),
                  "file ends inside the " + std::to_string(iconBytes) + "-byte icon");
  }
  cursor.advance(iconBytes);
  cursor.enterData();

  // An RLE run of two bytes yields at most 127 voxels; refuse sizes the file cannot hold before
  // allocating them.
  const std::size_t maxVoxelsPerByte = compression == 1 ? 64 : 1;
  if (count / maxVoxelsPerByte > cursor.remaining()) {
    throwAtOffset(file, static_cast<long long>(bytes.size()),
                  "data truncated: " + std::to_string(cursor.remaining()) +
                      " bytes after the icon cannot hold " + std::to_string(count) + " voxels");
  }

  Volume volume;
  volume.dims =
      glm::ivec3(static_cast<int>(dims[0]), static_cast<int>(dims[1]), static_cast<int>(dims[2]));
  volume.spacing = spacing;
  volume.sourceType = ScalarType::U8;
  const std::size_t plane = static_cast<std::size_t>(dims[0]) * static_cast<std::size_t>(dims[1]);
  std::vector<unsigned char> planeBytes(plane);
  for (long long z = 0; z < dims[2]; ++z) {
    if (compression == 0) {
      if (cursor.remaining() < plane) {
        throwAtOffset(file, static_cast<long long>(bytes.size()),
                      "data truncated in slice " + std::to_string(z));
      }
      std::copy_n(bytes.begin() + static_cast<std::ptrdiff_t>(cursor.position()), plane,
                  planeBytes.begin());
      cursor.advance(plane);
    } else {
      const long long sliceBytes = cursor.integer("slice byte count");
      cursor.marker("slice byte count");
      if (sliceBytes < 0 || static_cast<unsigned long long>(sliceBytes) > cursor.remaining()) {
        throwAtOffset(file, static_cast<long long>(cursor.position()),
                      "slice " + std::to_string(z) + " claims " + std::to_string(sliceBytes) +
                          " bytes, the file has " + std::to_string(cursor.remaining()) + " left");
      }
      const std::size_t begin = cursor.position();
      const std::size_t end = begin + static_cast<std::size_t>(sliceBytes);
      decodeRleSlice(bytes, begin, end, planeBytes.data(), plane, file, z);
      cursor.advance(static_cast<std::size_t>(sliceBytes));
    }
    // Grown slice by slice, so memory follows the data actually decoded.
    const std::size_t base = volume.voxels.size();
    volume.voxels.resize(base + plane);
    std::copy(planeBytes.begin(), planeBytes.end(),
              volume.voxels.begin() + static_cast<std::ptrdiff_t>(base));
  }
  return volume;
}

}  // namespace vf
