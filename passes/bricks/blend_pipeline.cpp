// Pipeline blending (volume frame, step 4; Sepia-2 section 3.2.2): the frame is cut into strips
// of rows; strips flow through one serial stage per sub-image, in visibility order, as pixels flow
// through the chain of Sepia-2 boards. Each stage composites its sub-image under the strip with
// the premultiplied over (section 3.2), so a strip that has passed stages 0..i holds
// s_0 over s_1 over ... over s_i. Different strips are at different stages at once: that is the
// pipeline's parallelism. The frame starts transparent, the identity of over.
#include <algorithm>

#include "engine/flow_graph.h"
#include "passes/bricks/bricks_types.h"

namespace vf::detail {
namespace {

// acc = acc over src for n pixels, written on floats so that the compiler keeps a pixel in one
// vector register.
inline void overUnder(float* __restrict acc, const float* __restrict src, int n) {
  for (int i = 0; i < n; ++i, acc += 4, src += 4) {
    const float t = 1.0f - acc[3];
    acc[0] += t * src[0];
    acc[1] += t * src[1];
    acc[2] += t * src[2];
    acc[3] += t * src[3];
  }
}

}  // namespace

Image blendPipeline(const std::vector<const SubImage*>& ordered, int widthPx, int heightPx,
                    RunStats* stats) {
  Image frame(widthPx, heightPx);
  const std::size_t strips = static_cast<std::size_t>((heightPx + kStripRows - 1) / kStripRows);
  std::vector<StageSpec> stages;
  stages.reserve(ordered.size());
  for (const SubImage* sub : ordered) {
    stages.push_back(
        {"blending", 1, false, [&frame, sub, heightPx](std::size_t strip) {
           const int y0 = std::max(static_cast<int>(strip) * kStripRows, sub->rect.y0);
           const int y1 =
               std::min({static_cast<int>(strip + 1) * kStripRows, heightPx, sub->rect.y1});
           for (int y = y0; y < y1; ++y) {
             overUnder(&frame.at(sub->rect.x0, y).x, &sub->row(y)->x, sub->rect.width());
           }
         }});
  }
  runLinearGraph(strips, stages, GraphOptions{}, stats);
  return frame;
}

}  // namespace vf::detail
