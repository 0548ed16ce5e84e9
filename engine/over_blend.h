#pragma once
// The premultiplied over for rows of RGBA pixels, the one blending expression that every sort-last
// compositor shares (bricks' pipeline stages, the distributed compositors): one definition,
// compiled with -ffp-contract=off (engine/CMakeLists.txt), so that no build and no rank rounds it
// differently.

namespace vf {

// acc = acc over src for n premultiplied RGBA pixels (4 floats each; acc in front). The arrays
// must not overlap.
void blendRowUnder(float* acc, const float* src, int n);

}  // namespace vf
