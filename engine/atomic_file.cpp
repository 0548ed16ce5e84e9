#include "engine/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <system_error>

#include "engine/error.h"

namespace vf {
namespace {
std::atomic<unsigned> temporaryCounter{0};  // unique temporaries within one process
}

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  const std::string stem = target_.stem().string();
  temporary_ = target_.parent_path() /
               ("." + stem + ".tmp" + std::to_string(getpid()) + "-" +
                std::to_string(temporaryCounter.fetch_add(1)) + target_.extension().string());
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ignored;
    std::filesystem::remove(temporary_, ignored);
  }
}

void AtomicFile::commit() {
  std::error_code error;
  std::filesystem::rename(temporary_, target_, error);
  if (error) throw DataError(target_.string() + ": cannot write: " + error.message());
  committed_ = true;
}

void writeFileAtomically(const std::filesystem::path& path, std::string_view bytes) {
  AtomicFile file(path);
  std::FILE* stream = std::fopen(file.temporaryPath().c_str(), "wb");
  if (stream == nullptr) {
    throw DataError(path.string() + ": cannot write: " + std::strerror(errno));
  }
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), stream) == bytes.size();
  const bool closed = std::fclose(stream) == 0;
  if (!written || !closed) {
    throw DataError(path.string() + ": cannot write: " + std::strerror(errno));
  }
  file.commit();
}

}  // namespace vf
