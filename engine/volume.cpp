#include "engine/volume.h"

#include <glm/common.hpp>

namespace vf {

const char* scalarTypeName(ScalarType type) {
  switch (type) {
    case ScalarType::U8:
      return "u8";
    case ScalarType::U16:
      return "u16";
    case ScalarType::I16:
      return "i16";
    case ScalarType::F32:
      return "f32";
  }
  return "unknown";
}

Bounds3 volumeBounds(const Volume& volume) {
  return {volume.origin,
          volume.origin + glm::dvec3(glm::max(volume.dims - 1, glm::ivec3(0))) * volume.spacing};
}

}  // namespace vf
