#pragma once
// Closed-form geometry the tests compute expected values with (header only: the engine-only
// tests use it too).
#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/camera.h"

namespace vf::test {

// [t0, t1] of the ray inside the box [lo, hi] by the slab method, t clipped to >= tMin; empty
// (t1 <= t0) when the ray misses.
inline std::pair<double, double> boxInterval(
    const Ray& ray, glm::dvec3 lo, glm::dvec3 hi,
    double tMin = -std::numeric_limits<double>::infinity()) {
  double t0 = tMin, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (ray.direction[k] == 0.0) {
      if (ray.origin[k] < lo[k] || ray.origin[k] > hi[k]) return {0.0, 0.0};
      continue;
    }
    double a = (lo[k] - ray.origin[k]) / ray.direction[k];
    double b = (hi[k] - ray.origin[k]) / ray.direction[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return {t0, t1};
}

// Separating-axis test of a convex polygon against the closed rectangle [x0,x1] x [y0,y1].
inline bool polygonTouchesRect(const std::vector<glm::dvec2>& poly, double x0, double y0, double x1,
                               double y1) {
  if (poly.empty()) return false;
  double minX = poly[0].x, maxX = poly[0].x, minY = poly[0].y, maxY = poly[0].y;
  for (const auto& p : poly) {
    minX = std::min(minX, p.x);
    maxX = std::max(maxX, p.x);
    minY = std::min(minY, p.y);
    maxY = std::max(maxY, p.y);
  }
  if (maxX < x0 || minX > x1 || maxY < y0 || minY > y1) return false;
  const std::array<glm::dvec2, 4> corners{glm::dvec2{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const glm::dvec2 a = poly[k], b = poly[(k + 1) % poly.size()];
    const glm::dvec2 n(-(b.y - a.y), b.x - a.x);
    if (n.x == 0 && n.y == 0) continue;
    double polyLo = std::numeric_limits<double>::infinity(), polyHi = -polyLo;
    double rectLo = polyLo, rectHi = -polyLo;
    for (const auto& p : poly) {
      polyLo = std::min(polyLo, glm::dot(n, p));
      polyHi = std::max(polyHi, glm::dot(n, p));
    }
    for (const auto& c : corners) {
      rectLo = std::min(rectLo, glm::dot(n, c));
      rectHi = std::max(rectHi, glm::dot(n, c));
    }
    if (polyHi < rectLo || rectHi < polyLo) return false;
  }
  return true;
}

// The part of a triangle at view depth >= zMin, projected: a convex polygon (maybe empty).
inline std::vector<glm::dvec2> visibleProjection(const View& view,
                                                 const std::array<glm::dvec3, 3>& tri,
                                                 double zMin) {
  std::vector<glm::dvec3> poly;
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3 a = tri[k], b = tri[(k + 1) % 3];
    const double za = view.depth(a), zb = view.depth(b);
    if (za >= zMin) poly.push_back(a);
    if ((za >= zMin) != (zb >= zMin)) poly.push_back(a + (zMin - za) / (zb - za) * (b - a));
  }
  std::vector<glm::dvec2> out;
  for (const glm::dvec3& p : poly) out.push_back(view.project(p));
  return out;
}

}  // namespace vf::test
