#include "engine/camera.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>

#include "engine/error.h"

namespace vf {

namespace {

// Rodrigues' rotation of v about axis by the given angle.
glm::dvec3 rotateAbout(const glm::dvec3& v, const glm::dvec3& axis, double radians) {
  const glm::dvec3 k = glm::normalize(axis);
  return v * std::cos(radians) + glm::cross(k, v) * std::sin(radians) +
         k * glm::dot(k, v) * (1.0 - std::cos(radians));
}

}  // namespace

Camera orbitCamera(Camera camera, double azimuthDeg, double elevationDeg) {
  glm::dvec3 offset = camera.position - camera.focalPoint;
  if (azimuthDeg != 0.0) {
    offset = rotateAbout(offset, camera.viewUp, azimuthDeg * std::numbers::pi / 180.0);
  }
  if (elevationDeg != 0.0) {
    // vtkCamera::Elevation turns about minus the view's right axis, so that a positive angle
    // raises the camera towards the view-up.
    const glm::dvec3 left = glm::cross(offset, camera.viewUp);
    offset = rotateAbout(offset, left, elevationDeg * std::numbers::pi / 180.0);
    camera.viewUp = rotateAbout(camera.viewUp, left, elevationDeg * std::numbers::pi / 180.0);
  }
  camera.position = camera.focalPoint + offset;
  return camera;
}

Camera frameBounds(const Bounds3& bounds, double viewAngleDeg) {
  const glm::dvec3 center = 0.5 * (bounds.lo + bounds.hi);
  double radius = 0.5 * glm::length(bounds.hi - bounds.lo);
  if (!(radius > 0.0)) radius = 0.5;
  Camera camera;
  camera.focalPoint = center;
  camera.viewAngleDeg = viewAngleDeg;
  // As VTK's ResetCamera: the bounding sphere fits the vertical view angle.
  const double distance = radius / std::sin(0.5 * viewAngleDeg * std::numbers::pi / 180.0);
  camera.position = center + glm::dvec3(0.0, 0.0, distance);
  camera.viewUp = {0.0, 1.0, 0.0};
  camera.parallelScale = radius;
  return camera;
}

void validateCamera(const Camera& camera, const char* sourceName) {
  const std::string where = sourceName;
  auto finite = [](const glm::dvec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
  };
  if (!finite(camera.position)) throwAtKey(where, "camera.position", "must be finite");
  if (!finite(camera.focalPoint)) throwAtKey(where, "camera.focal_point", "must be finite");
  if (!finite(camera.viewUp)) throwAtKey(where, "camera.view_up", "must be finite");
  const glm::dvec3 direction = camera.focalPoint - camera.position;
  const double distance = glm::length(direction);
  if (!(distance > 0.0)) {
    throwAtKey(where, "camera.focal_point", "equals camera.position (no view direction)");
  }
  const double upLength = glm::length(camera.viewUp);
  if (!(upLength > 0.0)) throwAtKey(where, "camera.view_up", "is the zero vector");
  const double sine = glm::length(glm::cross(direction / distance, camera.viewUp / upLength));
  if (sine < 1e-9) throwAtKey(where, "camera.view_up", "is parallel to the view direction");
  if (!camera.parallelProjection && !(camera.viewAngleDeg > 0.0 && camera.viewAngleDeg < 180.0)) {
    throwAtKey(where, "camera.view_angle", "must be in (0, 180) degrees");
  }
  if (camera.parallelProjection &&
      !(camera.parallelScale > 0.0 && std::isfinite(camera.parallelScale))) {
    throwAtKey(where, "camera.parallel_scale", "must be positive and finite");
  }
  if (!(camera.nearDepth >= 0.0) || !std::isfinite(camera.nearDepth)) {
    throwAtKey(where, "camera.near_depth", "must be finite and >= 0");
  }
}

View::View(const Camera& camera, int widthPx, int heightPx)
    : camera_(camera), width_(widthPx), height_(heightPx), eye_(camera.position) {
  forward_ = glm::normalize(camera.focalPoint - camera.position);
  right_ = glm::normalize(glm::cross(forward_, camera.viewUp));
  up_ = glm::cross(right_, forward_);
  halfHeight_ = camera.parallelProjection
                    ? camera.parallelScale
                    : std::tan(0.5 * camera.viewAngleDeg * std::numbers::pi / 180.0);
  aspect_ = static_cast<double>(widthPx) / static_cast<double>(heightPx);
}

Ray View::rayAt(double xPx, double yPx) const {
  const double ndcX = 2.0 * xPx / width_ - 1.0;
  const double ndcY = 1.0 - 2.0 * yPx / height_;
  const glm::dvec3 offset = (ndcX * halfHeight_ * aspect_) * right_ + (ndcY * halfHeight_) * up_;
  if (camera_.parallelProjection) return Ray{eye_ + offset, forward_};
  return Ray{eye_, forward_ + offset};
}

double View::depth(const glm::dvec3& world) const {
  return glm::dot(world - eye_, forward_);
}

glm::dvec2 View::project(const glm::dvec3& world) const {
  const glm::dvec3 rel = world - eye_;
  double cx = glm::dot(rel, right_);
  double cy = glm::dot(rel, up_);
  if (!camera_.parallelProjection) {
    const double z = glm::dot(rel, forward_);
    cx /= z;
    cy /= z;
  }
  const double ndcX = cx / (halfHeight_ * aspect_);
  const double ndcY = cy / halfHeight_;
  return {0.5 * (ndcX + 1.0) * width_, 0.5 * (1.0 - ndcY) * height_};
}

double View::lengthPerDepth(double xPx, double yPx) const {
  return glm::length(rayAt(xPx, yPx).direction);
}

void View::lengthsPerDepth(int column0, int row0, int columns, int rows,
                           std::span<double> out) const {
  if (camera_.parallelProjection) {
    std::fill(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(columns) * rows,
              glm::length(forward_));
    return;
  }
  // rayAt's terms, the column and the row parts each computed once.
  std::vector<glm::dvec3> columnTerms(static_cast<std::size_t>(columns));
  for (int i = 0; i < columns; ++i) {
    const double ndcX = 2.0 * (column0 + i + 0.5) / width_ - 1.0;
    columnTerms[i] = (ndcX * halfHeight_ * aspect_) * right_;
  }
  for (int j = 0; j < rows; ++j) {
    const double ndcY = 1.0 - 2.0 * (row0 + j + 0.5) / height_;
    const glm::dvec3 rowTerm = (ndcY * halfHeight_) * up_;
    double* row = out.data() + static_cast<std::ptrdiff_t>(j) * columns;
    for (int i = 0; i < columns; ++i) row[i] = glm::length(forward_ + (columnTerms[i] + rowTerm));
  }
}

}  // namespace vf
