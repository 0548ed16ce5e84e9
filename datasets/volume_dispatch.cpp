#include <algorithm>
#include <array>
#include <cctype>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "datasets/file_read.h"
#include "datasets/volume_io.h"
#include "engine/ascii_case.h"
#include "engine/error.h"

namespace vf {
namespace {

// A legacy VTK header is a version line, a title of at most 256 characters, ASCII|BINARY and the
// DATASET line (blank lines may come between), so the first kilobyte tells the dataset type.
bool vtkHeaderSaysStructuredPoints(const std::filesystem::path& path) {
  constexpr std::size_t kHeadBytes = 1024;
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  if (error) return false;  // the reader chosen by the extension reports it
  std::vector<unsigned char> bytes;
  try {
    bytes = detail::readFileRange(
        path, 0, static_cast<std::size_t>(std::min<std::uintmax_t>(size, kHeadBytes)));
  } catch (const DataError&) {
    return false;
  }
  const bool wholeFile = size < kHeadBytes;
  const std::string_view head(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  std::size_t pos = 0;
  int line = 0;
  while (pos < head.size()) {
    std::size_t newline = head.find('\n', pos);
    if (newline == std::string_view::npos) {
      if (!wholeFile) break;  // a line cut off by the buffer proves nothing
      newline = head.size();
    }
    std::string_view text = head.substr(pos, newline - pos);
    pos = newline + 1;
    ++line;
    if (line <= 2) continue;  // the version line and the title, which may say anything
    while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front()))) {
      text.remove_prefix(1);
    }
    const std::string word = asciiUpper(text.substr(0, text.find_first_of(" \t\r")));
    if (word != "DATASET") continue;
    std::string_view rest = text.substr(word.size());
    while (!rest.empty() && std::isspace(static_cast<unsigned char>(rest.front()))) {
      rest.remove_prefix(1);
    }
    return asciiUpper(rest.substr(0, rest.find_first_of(" \t\r"))) == "STRUCTURED_POINTS";
  }
  return false;
}

}  // namespace

Volume readVolume(const std::filesystem::path& path) {
  const std::string ext = lowerExtension(path);
  if (ext == ".nrrd" || ext == ".nhdr") return readNrrdVolume(path);
  if (ext == ".json") return readRawVolume(path);
  if (ext == ".mhd" || ext == ".mha") return readMetaImageVolume(path);
  if (ext == ".slc") return readSlcVolume(path);
  if (ext == ".vti") return readVtiVolume(path);
  if (ext == ".vtk") return readVtkStructuredPoints(path);
  throw DataError(path.string() +
                  ": unknown volume format (expected .nrrd, .nhdr, .json raw sidecar, .mhd, "
                  ".mha, .slc, .vti or a STRUCTURED_POINTS .vtk)");
}

bool isVolumeFile(const std::filesystem::path& path) {
  const std::string ext = lowerExtension(path);
  if (ext == ".vtk") return vtkHeaderSaysStructuredPoints(path);
  return ext == ".nrrd" || ext == ".nhdr" || ext == ".json" || ext == ".mhd" || ext == ".mha" ||
         ext == ".slc" || ext == ".vti";
}

}  // namespace vf
