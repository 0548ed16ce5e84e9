#pragma once
// Sort-last compositing across ranks: every rank holds premultiplied RGBA layers (sub-images on
// the global pixel lattice), each with its position in the global front-to-back order; the
// compositor folds them with the associative over (Sepia-2 section 3.2) into rank 0's frame.
// Schedules (one interface, one factory, chosen by the render option `composite`):
//  - exact: direct send. The frame is cut into strips of rows, strip s owned by rank s mod N;
//    every rank sends each owner the parts of its layers inside the owner's strips, the owner
//    folds its strips' parts front to back in the global order, rank 0 gathers the strips.
//  - sepia: the Sepia-2 pipeline over ranks. Strips travel through the ranks in visibility
//    order; each rank folds its layers onto the passing strip and forwards it, so that different
//    strips are at different ranks at once.
// Both give, pixel for pixel, the fold over the layers in global order that passes/bricks'
// pipeline blending computes on one node: bit for bit (the fold is one expression compiled
// without FMA contraction, engine/over_blend.cpp).
#include <algorithm>
#include <memory>
#include <vector>

#include <glm/vec4.hpp>

#include "distributed/communicator.h"
#include "engine/image.h"
#include "engine/render_options.h"

namespace vf::dist {

// Half-open pixel rectangle [x0, x1) x [y0, y1) in frame coordinates.
struct ScreenRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

struct Layer {
  int order = 0;  // position in the global front-to-back order, unique across ranks
  ScreenRect rect;
  const glm::vec4* pixels = nullptr;  // rect.width() x rect.height(), row-major
};

struct CompositeFrame {
  int widthPx = 0;
  int heightPx = 0;
  std::vector<Layer> layers;  // this rank's, any order
  // Every rank once, front to back (sepia). The schedule relies on it being a visibility order of
  // the ranks: along every pixel's ray, the layers that cover the pixel belong to ranks in this
  // order (convex, disjoint boxes per rank, as the k-d split gives).
  std::vector<int> rankOrder;
};

class Compositor {
 public:
  virtual ~Compositor() = default;
  // Collective: every rank calls it with its layers. Rank 0 returns the frame (transparent where
  // no layer reaches), the other ranks an empty Image.
  virtual Image composite(Communicator& comm, const CompositeFrame& frame) const = 0;
};

// The one factory of compositing schedules.
std::unique_ptr<Compositor> makeCompositor(CompositeSchedule schedule);

// The strips both schedules cut the frame into: rows [s * rows, min((s + 1) * rows, height)).
struct StripLayout {
  int heightPx = 0;
  int rowsPerStrip = 1;
  int count = 0;
  StripLayout(int heightPx, int ranks);
  int y0(int strip) const { return strip * rowsPerStrip; }
  int y1(int strip) const { return std::min((strip + 1) * rowsPerStrip, heightPx); }
};

}  // namespace vf::dist
