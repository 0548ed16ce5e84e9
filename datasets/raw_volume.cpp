// A headerless raw volume described by a JSON sidecar:
// {"file": "x.raw", "dims": [nx, ny, nz], "type": "u8|u16|i16|f32", "spacing": [sx, sy, sz],
//  "origin": [ox, oy, oz], "endian": "little|big", "field": "name"}
// file, dims and type are required; the raw file must hold exactly the voxels, x fastest.
#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <string>

#include "datasets/file_read.h"
#include "datasets/volume_decode.h"
#include "datasets/volume_io.h"
#include "engine/error.h"
#include "engine/json_text.h"

namespace vf {
namespace {

using detail::SampleType;
using nlohmann::json;

glm::dvec3 vec3Key(const json& root, const char* key, const std::string& file, bool positive,
                   glm::dvec3 fallback) {
  if (!root.contains(key)) return fallback;
  const json& v = root.at(key);
  if (!v.is_array() || v.size() != 3) throwAtKey(file, key, "expected an array of 3 numbers");
  glm::dvec3 out;
  for (int i = 0; i < 3; ++i) {
    const json& c = v.at(static_cast<std::size_t>(i));
    if (!c.is_number()) throwAtKey(file, key, "expected an array of 3 numbers");
    out[i] = c.get<double>();
    if (!std::isfinite(out[i]) || (positive && !(out[i] > 0.0))) {
      throwAtKey(file, key, positive ? "values must be positive" : "values must be finite");
    }
  }
  return out;
}

std::string stringKey(const json& root, const char* key, const std::string& file) {
  const json& v = root.at(key);
  if (!v.is_string()) throwAtKey(file, key, "expected a string");
  return v.get<std::string>();
}

}  // namespace

namespace detail {

RawSampleRun rawSidecarSampleRun(const std::filesystem::path& jsonSidecar) {
  const std::string file = jsonSidecar.string();
  const std::vector<unsigned char> bytes = detail::readWholeFile(jsonSidecar);
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const json root = parseJsonText(text, file);
  if (!root.is_object()) throwAtLine(file, 1, "expected a JSON object");
  static constexpr const char* kKeys[] = {"file",   "dims",   "type", "spacing",
                                          "origin", "endian", "field"};
  for (const auto& item : root.items()) {
    if (std::find_if(std::begin(kKeys), std::end(kKeys),
                     [&](const char* k) { return item.key() == k; }) == std::end(kKeys)) {
      throwAtKey(file, item.key(),
                 "unknown key (expected file, dims, type, spacing, origin, endian, field)");
    }
  }
  for (const char* required : {"file", "dims", "type"}) {
    if (!root.contains(required)) throwAtKey(file, required, "missing");
  }

  const json& dimsJson = root.at("dims");
  if (!dimsJson.is_array() || dimsJson.size() != 3) {
    throwAtKey(file, "dims", "expected an array of 3 integers");
  }
  std::array<long long, 3> dims{};
  for (std::size_t i = 0; i < 3; ++i) {
    const json& d = dimsJson.at(i);
    if (!d.is_number_integer()) throwAtKey(file, "dims", "expected an array of 3 integers");
    if (d.is_number_unsigned() && d.get<unsigned long long>() > INT_MAX) {
      throwAtKey(
          file, "dims",
          "size " + d.dump() + " exceeds the largest supported size " + std::to_string(INT_MAX));
    }
    dims[i] = d.get<long long>();
    if (dims[i] < 1) throwAtKey(file, "dims", "every size must be at least 1, got " + d.dump());
  }

  const std::string typeName = stringKey(root, "type", file);
  SampleType type = SampleType::U8;
  if (typeName == "u8") {
    type = SampleType::U8;
  } else if (typeName == "u16") {
    type = SampleType::U16;
  } else if (typeName == "i16") {
    type = SampleType::I16;
  } else if (typeName == "f32") {
    type = SampleType::F32;
  } else {
    throwAtKey(file, "type", "unsupported type '" + typeName + "' (u8, u16, i16 or f32)");
  }

  bool bigEndian = false;
  if (root.contains("endian")) {
    const std::string endian = stringKey(root, "endian", file);
    if (endian == "big") {
      bigEndian = true;
    } else if (endian != "little") {
      throwAtKey(file, "endian", "expected little or big, got '" + endian + "'");
    }
  }

  std::size_t count = 0;
  try {
    count = detail::checkedVoxelCount(dims, detail::sampleBytes(type), file, 0);
  } catch (const DataError&) {
    throwAtKey(file, "dims", "the product of the sizes overflows");
  }

  const std::string rawName = stringKey(root, "file", file);
  if (rawName.empty()) throwAtKey(file, "file", "empty file name");
  std::filesystem::path rawPath{rawName};
  if (rawPath.is_relative()) rawPath = jsonSidecar.parent_path() / rawPath;
  std::error_code error;
  if (!std::filesystem::is_regular_file(rawPath, error)) {
    throwAtKey(file, "file", "data file '" + rawPath.string() + "' not found");
  }

  const std::size_t needBytes = count * detail::sampleBytes(type);
  const std::uintmax_t size = detail::fileSizeOrThrow(rawPath);
  if (size < needBytes) {
    throwAtOffset(rawPath.string(), static_cast<long long>(size),
                  "data truncated: dims " + dimsJson.dump() + " of " + typeName + " need " +
                      std::to_string(needBytes) + " bytes, the file has " + std::to_string(size));
  }
  if (size > needBytes) {
    throwAtOffset(rawPath.string(), static_cast<long long>(needBytes),
                  std::to_string(size - needBytes) + " bytes past the end of the dims " +
                      dimsJson.dump() + " of " + typeName + " (file size must match exactly)");
  }

  RawSampleRun run;
  Volume& volume = run.geometry;
  volume.dims =
      glm::ivec3(static_cast<int>(dims[0]), static_cast<int>(dims[1]), static_cast<int>(dims[2]));
  volume.spacing = vec3Key(root, "spacing", file, true, glm::dvec3(1.0));
  volume.origin = vec3Key(root, "origin", file, false, glm::dvec3(0.0));
  volume.sourceType = detail::closestScalarType(type);
  if (root.contains("field")) {
    volume.fieldName = stringKey(root, "field", file);
    if (volume.fieldName.empty()) throwAtKey(file, "field", "empty field name");
  }
  run.file = rawPath;
  run.type = type;
  run.bigEndian = bigEndian;
  return run;
}

}  // namespace detail

Volume readRawVolume(const std::filesystem::path& jsonSidecar) {
  detail::RawSampleRun run = detail::rawSidecarSampleRun(jsonSidecar);
  Volume volume = std::move(run.geometry);
  volume.voxels = detail::readRunBox(run, glm::ivec3(0), volume.dims);
  return volume;
}

}  // namespace vf
