#include "engine/image_io.h"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <system_error>
#include <vector>

#include <glm/common.hpp>

#include "engine/ascii_case.h"
#include "engine/atomic_file.h"
#include "engine/error.h"
#include "engine/image_io_module.h"

namespace vf {
namespace {

namespace io_module = image_io_module;

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what,
                       const std::string& detail) {
  throw DataError(path.string() + ": " + what + (detail.empty() ? "" : ": " + detail));
}

// Where the module may be: beside the program or the shared object this code is linked into (the
// Python extension), or in ../lib/volflow from there (the build tree keeps it in
// build/<preset>/lib/volflow for every executable of the build; `cmake --install` puts it in
// <prefix>/lib/volflow).
std::vector<std::filesystem::path> moduleCandidates() {
  std::vector<std::filesystem::path> folders;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) folders.push_back(exe.parent_path());
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&moduleCandidates), &info) != 0 && info.dli_fname &&
      info.dli_fname[0] != '\0') {
    const std::filesystem::path object =
        std::filesystem::weakly_canonical(std::filesystem::absolute(info.dli_fname, ec), ec);
    if (!ec && std::find(folders.begin(), folders.end(), object.parent_path()) == folders.end()) {
      folders.push_back(object.parent_path());
    }
  }
  std::vector<std::filesystem::path> candidates;
  for (const auto& folder : folders) {
    candidates.push_back(folder / io_module::kFileName);
    candidates.push_back(
        (folder / ".." / "lib" / "volflow" / io_module::kFileName).lexically_normal());
  }
  return candidates;
}

struct LoadedModule {
  const io_module::Entries* entries = nullptr;
  std::string error;  // why there is no module, when entries is null
};

LoadedModule loadModule() {
  std::string tried;
  for (const auto& candidate : moduleCandidates()) {
    std::error_code ec;
    if (!std::filesystem::exists(candidate, ec)) {
      tried += (tried.empty() ? "" : ", ") + candidate.string();
      continue;
    }
    // RTLD_LOCAL: OpenImageIO's symbols stay out of the program's namespace. The handle is kept
    // for the life of the process.
    void* handle = dlopen(candidate.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      return {nullptr, candidate.string() +
                           ": cannot load the image I/O module: " + (why ? why : "unknown error")};
    }
    using EntryFunction = const io_module::Entries* (*)();
    const auto entry = reinterpret_cast<EntryFunction>(dlsym(handle, io_module::kEntrySymbol));
    const io_module::Entries* entries = entry ? entry() : nullptr;
    if (!entries || entries->abiVersion != io_module::kAbiVersion) {
      return {nullptr,
              candidate.string() + ": not the image I/O module of this build (rebuild volflow)"};
    }
    return {entries, ""};
  }
  return {nullptr, std::string("image I/O module ") + io_module::kFileName +
                       " not found (looked for " + tried +
                       "): it is built and installed with volflow"};
}

// The module, loaded once per process on first use (a process-wide resource by nature, as the
// dynamic loader's state is); throws DataError with the reason when it cannot be loaded.
const io_module::Entries& imageIo() {
  static const LoadedModule loaded = loadModule();
  if (!loaded.entries) throw DataError(loaded.error);
  return *loaded.entries;
}

void requireSameSize(const Image& a, const Image& b, const std::string& nameA,
                     const std::string& nameB) {
  if (a.width != b.width || a.height != b.height) {
    throw DataError("images differ in size: " + nameA + " is " + std::to_string(a.width) + "x" +
                    std::to_string(a.height) + ", " + nameB + " is " + std::to_string(b.width) +
                    "x" + std::to_string(b.height));
  }
}

double psnrOf(double rmse) {
  return rmse > 0.0 ? -20.0 * std::log10(rmse) : std::numeric_limits<double>::infinity();
}

}  // namespace

bool isWritableImagePath(const std::filesystem::path& path) {
  const std::string ext = lowerExtension(path);
  return ext == ".png" || ext == ".exr";
}

void checkWritableImagePath(const std::filesystem::path& path) {
  if (!isWritableImagePath(path)) {
    throw UsageError(path.string() + ": output image must end in .png or .exr");
  }
}

void writeImageFile(const Image& image, const std::filesystem::path& path) {
  checkWritableImagePath(path);
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height) {
    fail(path, "cannot write an empty or malformed image", "");
  }
  std::string error;
  if (!imageIo().writeFile(image, path.string(), lowerExtension(path) == ".png", error)) {
    fail(path, "cannot write", error);
  }
}

void writeImage(const Image& image, const std::filesystem::path& path) {
  checkWritableImagePath(path);
  AtomicFile file(path);
  writeImageFile(image, file.temporaryPath());
  file.commit();
}

Image readImage(const std::filesystem::path& path) {
  Image image;
  std::string error;
  if (!imageIo().readFile(path.string(), image, error)) fail(path, "cannot read image", error);
  return image;
}

ImageComparison compareImages(const Image& a, const Image& b, double tolerance,
                              const std::string& nameA, const std::string& nameB) {
  requireSameSize(a, b, nameA, nameB);
  ImageComparison result;
  result.widthPx = a.width;
  result.heightPx = a.height;
  result.tolerance = tolerance;
  if (a.pixels.empty()) return result;
  const io_module::Entries& io = imageIo();
  const float threshold = static_cast<float>(tolerance);
  auto compareChannels = [&](int begin, int end) {
    io_module::CompareResult r;
    std::string error;
    if (!io.compare(a, b, threshold, begin, end, r, error)) {
      throw DataError("cannot compare " + nameA + " and " + nameB + ": " + error);
    }
    return r;
  };
  const io_module::CompareResult all = compareChannels(0, 4);
  result.overall = ChannelError{all.rmsError, psnrOf(all.rmsError), all.maxError};
  result.pixelsOverTolerance = all.failures;
  result.maxErrorX = all.maxX;
  result.maxErrorY = all.maxY;
  for (int c = 0; c < 4; ++c) {
    const io_module::CompareResult r = compareChannels(c, c + 1);
    result.channel[c] = ChannelError{r.rmsError, psnrOf(r.rmsError), r.maxError};
  }
  return result;
}

void writeDiffImage(const Image& a, const Image& b, const std::filesystem::path& path) {
  requireSameSize(a, b, "A", "B");
  checkWritableImagePath(path);
  Image magnitude(a.width, a.height);
  float largest = 0.0f;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    const glm::vec4 d = glm::abs(a.pixels[i] - b.pixels[i]);
    const float m = std::max(std::max(d.r, d.g), std::max(d.b, d.a));
    magnitude.pixels[i] = glm::vec4(m);
    largest = std::max(largest, m);
  }
  if (largest > 0.0f) {
    for (glm::vec4& p : magnitude.pixels) p /= largest;
  }
  std::vector<float> rgb;
  std::string error;
  if (!imageIo().infernoMap(magnitude, rgb, error)) {
    throw DataError(path.string() + ": cannot build diff: " + error);
  }
  Image out(a.width, a.height);
  for (std::size_t i = 0; i < out.pixels.size(); ++i) {
    out.pixels[i] = glm::vec4(rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2], 1.0f);
  }
  writeImage(out, path);
}

}  // namespace vf
