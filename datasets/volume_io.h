#pragma once
// Rectilinear volume readers; errors name the file and the line, byte offset or key.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include "engine/volume.h"

namespace vf {

namespace detail {
struct RawSampleRun;
}

Volume readNrrdVolume(const std::filesystem::path& path);           // .nrrd / .nhdr, raw or gzip
Volume readRawVolume(const std::filesystem::path& jsonSidecar);     // .json describing a .raw
Volume readVtkStructuredPoints(const std::filesystem::path& path);  // legacy .vtk
Volume readVtiVolume(const std::filesystem::path& path);            // VTK XML .vti
Volume readMetaImageVolume(const std::filesystem::path& path);      // .mhd + raw
Volume readSlcVolume(const std::filesystem::path& path);            // VolVis .slc (RLE)
// By extension (a .vtk file is a volume when it holds STRUCTURED_POINTS).
Volume readVolume(const std::filesystem::path& path);
// True if the file holds a volume rather than a mesh (by extension, and for .vtk by its header).
bool isVolumeFile(const std::filesystem::path& path);

// A volume file whose samples lie uncompressed in one run (NRRD raw in one data file, a raw file
// with a JSON sidecar, a .vti of one piece with appended raw data): any sub-box is read without
// the rest of the file, by seeks and reads of its rows (distributed data mode reads each rank's
// box so).
class VolumeBoxReader {
 public:
  // Reads the header only. Nullopt when the file's samples cannot be read in part (compressed,
  // ASCII or hex, several files or pieces, other formats); a bad header throws as readVolume does.
  static std::optional<VolumeBoxReader> open(const std::filesystem::path& path);

  // The volume without its voxels: dims, spacing, origin, source type, field name.
  const Volume& geometry() const { return geometry_; }
  std::size_t sampleBytes() const { return sampleBytes_; }  // in the file
  // The voxels [lo, lo + dims) as floats, x fastest.
  std::vector<float> readBox(glm::ivec3 lo, glm::ivec3 dims) const;

 private:
  VolumeBoxReader() = default;
  Volume geometry_;
  std::size_t sampleBytes_ = 0;
  std::shared_ptr<const detail::RawSampleRun> run_;
};

}  // namespace vf
