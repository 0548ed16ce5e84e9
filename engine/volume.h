#pragma once
// Rectilinear (image-data) volumes.
#include <cstddef>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/bounds.h"

namespace vf {

enum class ScalarType { U8, U16, I16, F32 };

// Point-sampled rectilinear volume; voxel (i, j, k) sits at origin + (i, j, k) * spacing and is
// stored at index i + dims.x * (j + dims.y * k). Values are kept as float whatever the file type.
struct Volume {
  glm::ivec3 dims{0};
  glm::dvec3 spacing{1.0};
  glm::dvec3 origin{0.0};
  ScalarType sourceType = ScalarType::F32;
  std::string fieldName = "scalars";
  std::vector<float> voxels;

  std::size_t voxelCount() const {
    return static_cast<std::size_t>(dims.x) * static_cast<std::size_t>(dims.y) *
           static_cast<std::size_t>(dims.z);
  }
  float at(int i, int j, int k) const {
    return voxels[static_cast<std::size_t>(i) +
                  static_cast<std::size_t>(dims.x) *
                      (static_cast<std::size_t>(j) + static_cast<std::size_t>(dims.y) * k)];
  }
  std::size_t bytes() const { return voxels.size() * sizeof(float); }
};

const char* scalarTypeName(ScalarType type);

// The box the voxel centres span: origin to origin + (dims - 1) * spacing.
Bounds3 volumeBounds(const Volume& volume);

}  // namespace vf
