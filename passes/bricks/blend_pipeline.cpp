// Pipeline blending (volume frame, step 4; Sepia-2 section 3.2.2): the frame is cut into strips
// of rows; strips flow through one serial stage per sub-image, in visibility order, as pixels flow
// through the chain of Sepia-2 boards. Each stage composites its sub-image under the strip with
// the premultiplied over (section 3.2), so a strip that has passed stages 0..i holds
// s_0 over s_1 over ... over s_i. Different strips are at different stages at once: that is the
// pipeline's parallelism. The frame starts transparent, the identity of over.
#include <algorithm>

#include "engine/flow_graph.h"
#include "engine/over_blend.h"
#include "passes/bricks/bricks_types.h"

namespace vf::detail {
void blendUnder(const SubImage& sub, int y0, int y1, Image& frame) {
  const int from = std::max(y0, sub.rect.y0);
  const int to = std::min({y1, frame.height, sub.rect.y1});
  for (int y = from; y < to; ++y) {
    blendRowUnder(&frame.at(sub.rect.x0, y).x, &sub.row(y)->x, sub.rect.width());
  }
}

Image blendPipeline(const std::vector<const SubImage*>& ordered, int widthPx, int heightPx,
                    RunStats* stats) {
  Image frame(widthPx, heightPx);
  const std::size_t strips = static_cast<std::size_t>((heightPx + kStripRows - 1) / kStripRows);
  // A strip's message is its first row; one serial stage per sub-image, in order.
  FlowGraph graph;
  FlowGraph::Stream<int> flowing =
      graph.source(strips, [](std::size_t strip) { return static_cast<int>(strip) * kStripRows; });
  for (const SubImage* sub : ordered) {
    flowing = graph.map(flowing, "blending", 1, [&frame, sub](int& y0) {
      blendUnder(*sub, y0, y0 + kStripRows, frame);
      return y0;
    });
  }
  graph.sink(flowing, "blending", 1, [](int&) {});
  graph.run(stats);
  return frame;
}

}  // namespace vf::detail
