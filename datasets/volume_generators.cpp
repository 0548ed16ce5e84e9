#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "datasets/generators.h"
#include "engine/error.h"

namespace vf {
namespace {

Volume emptyVolume(glm::ivec3 dims, const char* what) {
  std::size_t count = 1;
  for (int axis = 0; axis < 3; ++axis) {
    if (dims[axis] < 1) {
      throw UsageError(std::string(what) + ": every dimension must be at least 1, got " +
                       std::to_string(dims[axis]) + " on axis " + std::to_string(axis));
    }
    if (__builtin_mul_overflow(count, static_cast<std::size_t>(dims[axis]), &count) ||
        count > std::vector<float>().max_size()) {
      throw UsageError(std::string(what) + ": too many voxels");
    }
  }
  Volume volume;
  volume.dims = dims;
  volume.sourceType = ScalarType::F32;
  volume.voxels.resize(count);
  return volume;
}

}  // namespace

Volume makeMarschnerLobbVolume(int n) {
  if (n < 2) {
    throw UsageError("Marschner-Lobb volume: n must be at least 2 (got " + std::to_string(n) + ")");
  }
  // Marschner & Lobb (1994), "An evaluation of reconstruction filters for volume rendering".
  constexpr double kFrequency = 6.0;  // f_M
  constexpr double kAlpha = 0.25;
  constexpr double kPi = std::numbers::pi;
  Volume volume = emptyVolume(glm::ivec3(n), "Marschner-Lobb volume");
  volume.fieldName = "marschner_lobb";
  const double step = 2.0 / (n - 1);
  volume.spacing = glm::dvec3(step);
  volume.origin = glm::dvec3(-1.0);
  std::size_t index = 0;
  for (int k = 0; k < n; ++k) {
    const double z = -1.0 + k * step;
    for (int j = 0; j < n; ++j) {
      const double y = -1.0 + j * step;
      for (int i = 0; i < n; ++i) {
        const double x = -1.0 + i * step;
        const double r = std::sqrt(x * x + y * y);
        const double rho = std::cos(2.0 * kPi * kFrequency * std::cos(kPi * r / 2.0));
        const double value =
            (1.0 - std::sin(kPi * z / 2.0) + kAlpha * (1.0 + rho)) / (2.0 * (1.0 + kAlpha));
        volume.voxels[index++] = static_cast<float>(value);
      }
    }
  }
  return volume;
}

Volume makeRampVolume(glm::ivec3 dims) {
  Volume volume = emptyVolume(dims, "ramp volume");
  volume.fieldName = "ramp";
  // One sample along x has no extent to ramp over: it is 0.
  const double scale = dims.x > 1 ? 1.0 / (dims.x - 1) : 0.0;
  std::size_t index = 0;
  for (int k = 0; k < dims.z; ++k) {
    for (int j = 0; j < dims.y; ++j) {
      for (int i = 0; i < dims.x; ++i) volume.voxels[index++] = static_cast<float>(i * scale);
    }
  }
  return volume;
}

Volume makeConstantVolume(glm::ivec3 dims, float value) {
  Volume volume = emptyVolume(dims, "constant volume");
  volume.fieldName = "constant";
  std::fill(volume.voxels.begin(), volume.voxels.end(), value);
  return volume;
}

}  // namespace vf
