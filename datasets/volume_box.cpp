// Sub-boxes of volumes whose samples lie in one uncompressed run (volume_io.h VolumeBoxReader):
// the box is read as runs of consecutive samples (rows, or whole planes when the box spans the
// volume across), a few megabytes at a time, and converted to float.
#include <algorithm>
#include <stdexcept>

#include "datasets/file_read.h"
#include "datasets/volume_decode.h"
#include "datasets/volume_io.h"
#include "engine/ascii_case.h"
#include "engine/error.h"

namespace vf {
namespace detail {

std::vector<float> readRunBox(const RawSampleRun& run, glm::ivec3 lo, glm::ivec3 dims) {
  const glm::ivec3 whole = run.geometry.dims;
  for (int a = 0; a < 3; ++a) {
    if (lo[a] < 0 || dims[a] < 0 || lo[a] + dims[a] > whole[a]) {
      throw std::logic_error("readRunBox: the box lies outside the volume");
    }
  }
  const std::size_t count = static_cast<std::size_t>(dims.x) * static_cast<std::size_t>(dims.y) *
                            static_cast<std::size_t>(dims.z);
  std::vector<float> out(count);
  if (count == 0) return out;
  const std::size_t sample = sampleBytes(run.type);
  const auto nx = static_cast<std::size_t>(whole.x);
  const auto nxy = nx * static_cast<std::size_t>(whole.y);
  // Consecutive samples of the file that belong to the box: a row, a plane's rows or planes.
  const bool wholeRows = dims.x == whole.x;
  const bool wholePlanes = wholeRows && dims.y == whole.y;
  const std::size_t rowsPerRun = wholeRows ? static_cast<std::size_t>(dims.y) : 1;
  const std::size_t planesPerRun = wholePlanes ? static_cast<std::size_t>(dims.z) : 1;
  const std::size_t runSamples = static_cast<std::size_t>(dims.x) * rowsPerRun * planesPerRun;
  // Reads of at most ~4 MB, so that the bytes in flight stay small next to the floats.
  constexpr std::size_t kReadBytes = std::size_t{4} << 20;
  const std::size_t pieceSamples = std::max<std::size_t>(1, kReadBytes / sample);
  std::vector<unsigned char> bytes(std::min(runSamples, pieceSamples) * sample);
  const InputFile file(run.file);
  std::size_t written = 0;
  const int runs = static_cast<int>(count / runSamples);
  for (int r = 0; r < runs; ++r) {
    // The run's first sample: row j of plane k of the box.
    const std::size_t runsPerPlane = wholeRows ? 1 : static_cast<std::size_t>(dims.y);
    const std::size_t k = static_cast<std::size_t>(r) / runsPerPlane;
    const std::size_t j = static_cast<std::size_t>(r) % runsPerPlane;
    const std::size_t first = static_cast<std::size_t>(lo.x) +
                              nx * (static_cast<std::size_t>(lo.y) + j) +
                              nxy * (static_cast<std::size_t>(lo.z) + k);
    for (std::size_t done = 0; done < runSamples;) {
      const std::size_t n = std::min(pieceSamples, runSamples - done);
      file.readExactly(bytes.data(), n * sample, run.offset + (first + done) * sample);
      decodeSamples(bytes.data(), n, run.type, run.bigEndian, out.data() + written);
      written += n;
      done += n;
    }
  }
  return out;
}

}  // namespace detail

std::optional<VolumeBoxReader> VolumeBoxReader::open(const std::filesystem::path& path) {
  const std::string ext = lowerExtension(path);
  std::optional<detail::RawSampleRun> run;
  if (ext == ".nrrd" || ext == ".nhdr") {
    run = detail::nrrdSampleRun(path);
  } else if (ext == ".json") {
    run = detail::rawSidecarSampleRun(path);
  } else if (ext == ".vti") {
    run = detail::vtiSampleRun(path);
  }
  if (!run) return std::nullopt;
  VolumeBoxReader reader;
  reader.geometry_ = run->geometry;
  reader.sampleBytes_ = detail::sampleBytes(run->type);
  reader.run_ = std::make_shared<const detail::RawSampleRun>(std::move(*run));
  return reader;
}

std::vector<float> VolumeBoxReader::readBox(glm::ivec3 lo, glm::ivec3 dims) const {
  return detail::readRunBox(*run_, lo, dims);
}

}  // namespace vf
