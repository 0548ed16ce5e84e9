// The one blending expression of the distributed compositors. CMake compiles this file (and
// passes/bricks/blend_pipeline.cpp, whose stage it must equal bit for bit) with
// -ffp-contract=off, so that no build and no rank turns `acc + t * src` into a fused
// multiply-add that rounds differently.
#include "distributed/compositor.h"

namespace vf::dist {

void foldUnder(float* __restrict acc, const float* __restrict src, int n) {
  for (int i = 0; i < n; ++i, acc += 4, src += 4) {
    const float t = 1.0f - acc[3];
    acc[0] += t * src[0];
    acc[1] += t * src[1];
    acc[2] += t * src[2];
    acc[3] += t * src[3];
  }
}

}  // namespace vf::dist
