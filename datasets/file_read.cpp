// Reading input files (file_read.h): one POSIX path for the mapped or copied whole files of the
// parsers and the byte ranges of headers and detached data files.
#include "datasets/file_read.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <string>
#include <system_error>

#include "engine/error.h"

namespace vf::detail {
InputFile::InputFile(const std::filesystem::path& path) : name_(path.string()) {
  fd_ = ::open(name_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw DataError(name_ + ": cannot open (" + std::strerror(errno) + ")");
}

InputFile::~InputFile() {
  ::close(fd_);
}

std::size_t InputFile::readAt(char* out, std::size_t size, std::uintmax_t offset) const {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::pread(fd_, out + done, size - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw DataError(name_ + ": cannot read (" + std::strerror(errno) + ")");
    if (n == 0) break;  // the file ends (or shrank while being read)
    done += static_cast<std::size_t>(n);
  }
  return done;
}

void InputFile::readExactly(unsigned char* out, std::size_t size, std::uintmax_t offset) const {
  const std::size_t got = readAt(reinterpret_cast<char*>(out), size, offset);
  if (got != size) {
    throwAtOffset(name_, static_cast<long long>(offset + got),
                  "unexpected end of file while reading " + std::to_string(size) + " bytes");
  }
}

FileBuffer::FileBuffer(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    throw DataError(name + ": cannot open (is a directory)");
  }
  const InputFile file(path);
  const auto size = std::filesystem::file_size(path, error);
  if (error) throw DataError(name + ": cannot open (" + error.message() + ")");
  size_ = static_cast<std::size_t>(size);
  if (size_ >= kMapBytes) {
    void* mapped = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, file.fd(), 0);
    if (mapped != MAP_FAILED) {
      mapped_ = static_cast<const char*>(mapped);
      return;
    }
  }
  copy_.reset(new char[size_ + 1]);
  size_ = file.readAt(copy_.get(), size_, 0);
}

FileBuffer::FileBuffer(const std::filesystem::path& path, std::size_t maxBytes) {
  const std::uintmax_t size = fileSizeOrThrow(path);
  const InputFile file(path);
  size_ = static_cast<std::size_t>(std::min<std::uintmax_t>(size, maxBytes));
  copy_.reset(new char[size_ + 1]);
  size_ = file.readAt(copy_.get(), size_, 0);
}

FileBuffer::~FileBuffer() {
  if (mapped_ != nullptr) ::munmap(const_cast<char*>(mapped_), size_);
}

std::uintmax_t fileSizeOrThrow(const std::filesystem::path& path) {
  std::error_code error;
  const auto status = std::filesystem::status(path, error);
  if (error || !std::filesystem::exists(status)) {
    throw DataError(path.string() + ": cannot open (no such file)");
  }
  if (!std::filesystem::is_regular_file(status)) {
    throw DataError(path.string() + ": cannot open (not a regular file)");
  }
  const auto size = std::filesystem::file_size(path, error);
  if (error) throw DataError(path.string() + ": cannot open (" + error.message() + ")");
  return size;
}

std::vector<unsigned char> readFileRange(const std::filesystem::path& path, std::uintmax_t offset,
                                         std::size_t size) {
  const InputFile file(path);
  std::vector<unsigned char> bytes(size);
  file.readExactly(bytes.data(), size, offset);
  return bytes;
}

std::vector<unsigned char> readWholeFile(const std::filesystem::path& path) {
  const std::uintmax_t size = fileSizeOrThrow(path);
  if (size > std::numeric_limits<std::size_t>::max() / 2) {
    throw DataError(path.string() + ": file too large to read");
  }
  return readFileRange(path, 0, static_cast<std::size_t>(size));
}

}  // namespace vf::detail
