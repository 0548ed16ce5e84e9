#include "engine/volume.h"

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

}  // namespace vf
