#include "tests/fuzz/fuzz_entries.h"

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "datasets/mesh_io.h"
#include "datasets/volume_io.h"
#include "engine/error.h"
#include "engine/scene.h"

namespace vf::fuzz {
namespace {

namespace fs = std::filesystem;

// Readers take paths (and pick formats by extension): inputs go to files in a folder private to
// this process, rewritten for every input and removed at exit.
struct WorkDir {
  fs::path path = fs::temp_directory_path() / ("vf_fuzz_" + std::to_string(::getpid()));
  WorkDir() { fs::create_directories(path); }
  ~WorkDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};

const fs::path& workDir() {
  static const WorkDir dir;
  return dir.path;
}

fs::path put(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const fs::path path = workDir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

// Splits an input into two files at its first "\n--\n" (or keeps it whole), for formats whose
// data lives beside a header.
std::pair<std::string_view, std::string_view> split(const std::uint8_t* data, std::size_t size) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  const std::size_t at = all.find("\n--\n");
  if (at == std::string_view::npos) return {all, {}};
  return {all.substr(0, at + 1), all.substr(at + 4)};
}

fs::path putText(const std::string& name, std::string_view text) {
  return put(name, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

void off(const std::uint8_t* d, std::size_t n) {
  readOffMesh(put("in.off", d, n));
}

void vtkLegacy(const std::uint8_t* d, std::size_t n) {
  const fs::path path = put("in.vtk", d, n);
  if (isVolumeFile(path)) {
    readVtkStructuredPoints(path);
  } else {
    readVtkLegacyMesh(path);
  }
}

void vtkXml(const std::uint8_t* d, std::size_t n) {
  // The first byte picks the flavour so that one corpus explores both.
  if (n == 0) return;
  if (d[0] & 1) {
    readVtiVolume(put("in.vti", d + 1, n - 1));
  } else {
    readVtuMesh(put("in.vtu", d + 1, n - 1));
  }
}

void pvtu(const std::uint8_t* d, std::size_t n) {
  const auto [index, piece] = split(d, n);
  putText("in_0.vtu", piece);
  readPvtuMesh(putText("in.pvtu", index));
}

void plot3d(const std::uint8_t* d, std::size_t n) {
  const auto [xyz, q] = split(d, n);
  readPlot3dMesh(putText("inxyz.bin", xyz), putText("inq.bin", q), "density");
}

void nrrd(const std::uint8_t* d, std::size_t n) {
  const auto [header, data] = split(d, n);
  putText("data.raw", data);
  if (data.empty()) {
    readNrrdVolume(put("in.nrrd", d, n));
  } else {
    readNrrdVolume(putText("in.nhdr", header));
  }
}

void metaImage(const std::uint8_t* d, std::size_t n) {
  const auto [header, data] = split(d, n);
  putText("data.raw", data);
  readMetaImageVolume(putText("in.mhd", header));
}

void slc(const std::uint8_t* d, std::size_t n) {
  readSlcVolume(put("in.slc", d, n));
}

void rawVolume(const std::uint8_t* d, std::size_t n) {
  const auto [sidecar, data] = split(d, n);
  putText("data.raw", data);
  readRawVolume(putText("in.json", sidecar));
}

void scene(const std::uint8_t* d, std::size_t n) {
  parseSceneText(std::string_view(reinterpret_cast<const char*>(d), n), "fuzz.json", workDir());
}

}  // namespace

const std::vector<Family>& families() {
  static const std::vector<Family> all = {
      {"off", off},        {"vtk_legacy", vtkLegacy},
      {"vtk_xml", vtkXml}, {"plot3d", plot3d},
      {"nrrd", nrrd},      {"metaimage", metaImage},
      {"slc", slc},        {"raw_volume", rawVolume},
      {"scene", scene},    {"pvtu", pvtu},
  };
  return all;
}

int runOne(Entry entry, const std::uint8_t* data, std::size_t size) {
  try {
    entry(data, size);
  } catch (const DataError&) {
    // The expected outcome for a bad input.
  }
  return 0;
}

}  // namespace vf::fuzz
