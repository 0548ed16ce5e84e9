// Tree blending: the second blending schedule, to compare with the pipeline. Because over is
// associative (Sepia-2 section 3.2), any parenthesization of the same front-to-back sequence
// gives the same image up to float rounding; this one is balanced, ((s0 s1)(s2 s3))..., so its
// depth is log2 of the brick count instead of the count. Parallel over strips; within a strip
// each tree node covers the union of its children's rectangles.
#include <algorithm>

#include "engine/flow_graph.h"
#include "engine/threads.h"
#include "passes/bricks/bricks_types.h"

namespace vf::detail {
namespace {

// A rectangle of premultiplied pixels (frame coordinates) with its storage.
struct Patch {
  PixelRect rect;
  const glm::vec4* data = nullptr;  // pixel (rect.x0, rect.y0)
  std::size_t stride = 0;

  // Row y from column rect.x0, or null when the patch does not cover row y.
  const glm::vec4* row(int y) const {
    if (rect.empty() || y < rect.y0 || y >= rect.y1) return nullptr;
    return data + static_cast<std::size_t>(y - rect.y0) * stride;
  }
};

PixelRect unite(const PixelRect& a, const PixelRect& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  return {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

// Two buffers per tree level: a node's children write to level + 1, sides 0 and 1.
using BlendTreeScratch = std::vector<std::vector<glm::vec4>>;

Patch reduce(const std::vector<const SubImage*>& subs, std::size_t lo, std::size_t hi, int y0,
             int y1, BlendTreeScratch& scratch, std::size_t level, std::size_t side) {
  if (hi - lo == 1) {
    const SubImage& s = *subs[lo];
    Patch p;
    p.rect = {s.rect.x0, std::max(y0, s.rect.y0), s.rect.x1, std::min(y1, s.rect.y1)};
    if (p.rect.empty()) return Patch{};
    p.data = s.row(p.rect.y0);
    p.stride = static_cast<std::size_t>(s.rect.width());
    return p;
  }
  const std::size_t mid = lo + (hi - lo) / 2;
  const Patch front = reduce(subs, lo, mid, y0, y1, scratch, level + 1, 0);
  const Patch back = reduce(subs, mid, hi, y0, y1, scratch, level + 1, 1);
  // Always into this node's own buffer: a child's patch may live in a buffer of a deeper level,
  // which the sibling subtree reuses.
  Patch out;
  out.rect = unite(front.rect, back.rect);
  if (out.rect.empty()) return Patch{};
  out.stride = static_cast<std::size_t>(out.rect.width());
  std::vector<glm::vec4>& buffer = scratch[2 * level + side];
  buffer.resize(out.stride * static_cast<std::size_t>(out.rect.height()));
  for (int y = out.rect.y0; y < out.rect.y1; ++y) {
    glm::vec4* row = buffer.data() + static_cast<std::size_t>(y - out.rect.y0) * out.stride;
    std::fill_n(row, out.rect.width(), glm::vec4(0.0f));
    // Outside a child the child is transparent: the back alone is 0 over back = back exactly,
    // the front alone is front over 0 = front exactly.
    if (const glm::vec4* b = back.row(y)) {
      std::copy_n(b, back.rect.width(), row + (back.rect.x0 - out.rect.x0));
    }
    if (const glm::vec4* f = front.row(y)) {
      glm::vec4* dst = row + (front.rect.x0 - out.rect.x0);
      for (int i = 0; i < front.rect.width(); ++i) dst[i] = over(f[i], dst[i]);
    }
  }
  out.data = buffer.data();
  return out;
}

void blendTreeStrip(const std::vector<const SubImage*>& here, int y0, int y1,
                    BlendTreeScratch& scratch, Image& frame) {
  if (here.empty()) return;
  std::size_t levels = 1;
  while ((std::size_t{1} << levels) < here.size()) ++levels;
  if (scratch.size() < 2 * (levels + 1)) scratch.resize(2 * (levels + 1));
  const Patch root = reduce(here, 0, here.size(), y0, y1, scratch, 0, 0);
  for (int y = root.rect.y0; y < root.rect.y1; ++y) {
    std::copy_n(root.data + static_cast<std::size_t>(y - root.rect.y0) * root.stride,
                root.rect.width(), &frame.at(root.rect.x0, y));
  }
}

}  // namespace

Image blendTree(const std::vector<const SubImage*>& ordered, int widthPx, int heightPx,
                RunStats* stats) {
  Image frame(widthPx, heightPx);
  if (ordered.empty()) return frame;
  PerThread<BlendTreeScratch> scratch;
  const std::size_t strips = static_cast<std::size_t>((heightPx + kStripRows - 1) / kStripRows);
  FlowGraph graph;
  auto firstRows =
      graph.source(strips, [](std::size_t strip) { return static_cast<int>(strip) * kStripRows; });
  graph.sink(firstRows, "blending", FlowGraph::kUnlimited, [&](int& y0) {
    const int y1 = std::min(y0 + kStripRows, heightPx);
    // Sub-images missing this strip are identities of over: leaving them out changes no value.
    std::vector<const SubImage*> here;
    for (const SubImage* s : ordered) {
      if (s->rect.y0 < y1 && s->rect.y1 > y0) here.push_back(s);
    }
    blendTreeStrip(here, y0, y1, scratch.local(), frame);
  });
  graph.run(stats);
  return frame;
}

}  // namespace vf::detail
