#pragma once
// Private to datasets/: how every reader gets at its input files, through one POSIX path whose
// errors name the file: a whole file in memory (FileBuffer, mapped when large) for the parsers,
// or bytes copied out (readFileRange, readWholeFile, InputFile) for headers, detached data files
// and sub-boxes of raw samples.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace vf::detail {

// A file's bytes in memory. Large files are mapped (MAP_POPULATE) rather than copied: reading
// 150 MB into fresh pages costs more than parsing them. A mapped file that another process
// truncates during the load would fault (SIGBUS); inputs are not rewritten while being read, and
// small files, such as the fuzzers' inputs, are always copied.
class FileBuffer {
 public:
  explicit FileBuffer(const std::filesystem::path& path);
  // The first `maxBytes` bytes (all of a shorter file), copied: a header without its data.
  FileBuffer(const std::filesystem::path& path, std::size_t maxBytes);
  ~FileBuffer();
  FileBuffer(const FileBuffer&) = delete;
  FileBuffer& operator=(const FileBuffer&) = delete;

  const char* data() const { return mapped_ != nullptr ? mapped_ : copy_.get(); }
  const unsigned char* bytes() const { return reinterpret_cast<const unsigned char*>(data()); }
  std::size_t size() const { return size_; }
  std::string_view text() const { return {data(), size_}; }

 private:
  static constexpr std::size_t kMapBytes = std::size_t{8} << 20;

  std::unique_ptr<char[]> copy_;
  const char* mapped_ = nullptr;
  std::size_t size_ = 0;
};

// Size of a regular file; DataError naming `file` when it cannot be opened.
std::uintmax_t fileSizeOrThrow(const std::filesystem::path& path);
// Reads [offset, offset + size) of a file whose size the caller has checked.
std::vector<unsigned char> readFileRange(const std::filesystem::path& path, std::uintmax_t offset,
                                         std::size_t size);
// The whole file (for headers and small files).
std::vector<unsigned char> readWholeFile(const std::filesystem::path& path);
// Those bytes as text, for a header parsed as text in front of binary data.
inline std::string_view asText(const std::vector<unsigned char>& bytes) {
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

// A file open for reading, closed when this goes: for many ranges of one file (the rows of a
// sub-box) without opening it for each.
class InputFile {
 public:
  explicit InputFile(const std::filesystem::path& path);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  int fd() const { return fd_; }
  // Reads up to `size` bytes from `offset` into out; fewer only where the file ends first.
  std::size_t readAt(char* out, std::size_t size, std::uintmax_t offset) const;
  // Exactly `size` bytes, or a DataError naming the file and the offset where it ended.
  void readExactly(unsigned char* out, std::size_t size, std::uintmax_t offset) const;

 private:
  std::string name_;
  int fd_ = -1;
};

}  // namespace vf::detail
