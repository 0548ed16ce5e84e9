// Tile write (the last node of the graph): tiles are disjoint, so the frame is their union and
// tiles can be written in any order and concurrently.
#include <algorithm>

#include "passes/zsweep/zsweep_types.h"

namespace vf::detail {

void writeTile(const TileRect& tile, std::span<const glm::vec4> pixels, Image& image) {
  const int w = tile.width();
  for (int j = 0; j < tile.height(); ++j) {
    const auto row = pixels.subspan(static_cast<std::size_t>(j) * w, w);
    std::copy(row.begin(), row.end(), &image.at(tile.x0, tile.y0 + j));
  }
}

}  // namespace vf::detail
