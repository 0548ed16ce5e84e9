#pragma once
// Premultiplied float RGBA images.
#include <cstddef>
#include <vector>

#include <glm/vec4.hpp>

namespace vf {

// Row 0 is the top row (see camera.h for the pixel convention). Colors are premultiplied.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<glm::vec4> pixels;

  Image() = default;
  Image(int w, int h)
      : width(w), height(h), pixels(static_cast<std::size_t>(w) * h, glm::vec4(0)) {}
  glm::vec4& at(int column, int row) {
    return pixels[static_cast<std::size_t>(row) * width + column];
  }
  const glm::vec4& at(int column, int row) const {
    return pixels[static_cast<std::size_t>(row) * width + column];
  }
};

}  // namespace vf
