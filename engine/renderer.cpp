#include "engine/renderer.h"

#include <algorithm>

namespace vf {

std::vector<ImageTile> frameTileGrid(int widthPx, int heightPx, const TileOptions& options) {
  std::vector<int> xs, ys;
  if (options.tileSizePx > 0) {
    for (int x = 0; x < widthPx; x += options.tileSizePx) xs.push_back(x);
    for (int y = 0; y < heightPx; y += options.tileSizePx) ys.push_back(y);
    xs.push_back(widthPx);
    ys.push_back(heightPx);
  } else {
    const int nx = std::clamp(options.tilesX, 1, std::max(widthPx, 1));
    const int ny = std::clamp(options.tilesY, 1, std::max(heightPx, 1));
    for (int k = 0; k <= nx; ++k) {
      xs.push_back(static_cast<int>(static_cast<long long>(k) * widthPx / nx));
    }
    for (int k = 0; k <= ny; ++k) {
      ys.push_back(static_cast<int>(static_cast<long long>(k) * heightPx / ny));
    }
  }
  std::vector<ImageTile> tiles;
  for (std::size_t ty = 0; ty + 1 < ys.size(); ++ty) {
    for (std::size_t tx = 0; tx + 1 < xs.size(); ++tx) {
      tiles.push_back(ImageTile{xs[tx], ys[ty], xs[tx + 1], ys[ty + 1]});
    }
  }
  return tiles;
}

}  // namespace vf
