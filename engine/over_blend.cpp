#include "engine/over_blend.h"

namespace vf {

// Written on floats so that the compiler keeps a pixel in one vector register.
void blendRowUnder(float* __restrict acc, const float* __restrict src, int n) {
  for (int i = 0; i < n; ++i, acc += 4, src += 4) {
    const float t = 1.0f - acc[3];
    acc[0] += t * src[0];
    acc[1] += t * src[1];
    acc[2] += t * src[2];
    acc[3] += t * src[3];
  }
}

}  // namespace vf
