#pragma once
// Rectilinear volume readers; errors name the file and the line, byte offset or key.
#include <filesystem>

#include "engine/volume.h"

namespace vf {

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

}  // namespace vf
