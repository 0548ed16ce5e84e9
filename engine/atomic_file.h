#pragma once
// Output files written to a temporary beside the target and renamed into place on commit, so that
// a failed run never leaves a partial file or clobbers an existing one.
#include <filesystem>
#include <string>
#include <string_view>

namespace vf {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();  // removes the temporary unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Where to write; same folder and extension as the target so writers pick the right format.
  const std::filesystem::path& temporaryPath() const { return temporary_; }
  // Renames the temporary onto the target; throws DataError on failure.
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temporary_;
  bool committed_ = false;
};

// Writes `bytes` to path through an AtomicFile; DataError naming the path (and errno's reason)
// when it cannot be written. The target is untouched on failure.
void writeFileAtomically(const std::filesystem::path& path, std::string_view bytes);

}  // namespace vf
