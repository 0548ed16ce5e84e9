#pragma once
// Cameras with vtkCamera semantics and the per-frame view derived from one.
//
// Pixel convention (every method follows it): pixel (column i, row j) of a W x H image, row 0 at
// the top; its ray goes through the pixel centre (i + 0.5, j + 0.5). Normalized device coordinates
// are ndcX = 2 (i + 0.5) / W - 1 (left to right) and ndcY = 1 - 2 (j + 0.5) / H (bottom to top).
// The view angle is the full vertical angle; the parallel scale is half the viewport height in
// world units (both as in VTK).
#include <span>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/bounds.h"

namespace vf {

struct Camera {
  glm::dvec3 position{0.0, 0.0, 1.0};
  glm::dvec3 focalPoint{0.0, 0.0, 0.0};
  glm::dvec3 viewUp{0.0, 1.0, 0.0};
  double viewAngleDeg = 30.0;
  bool parallelProjection = false;
  double parallelScale = 1.0;
  // Only what lies at view depth >= nearDepth is seen (0: everything in front of the camera).
  double nearDepth = 0.0;
};

// A camera that frames the bounds from the +z side, as VTK's ResetCamera does.
Camera frameBounds(const Bounds3& bounds, double viewAngleDeg = 30.0);

// The camera turned about its focal point as vtkCamera::Azimuth(azimuthDeg) then
// Elevation(elevationDeg) do: azimuth about the view-up (right-handed), elevation about the
// view's left axis (a positive angle raises the camera towards the view-up). Unlike VTK, the
// elevation turns the view-up along, so that it stays orthogonal to the view direction.
Camera orbitCamera(Camera camera, double azimuthDeg, double elevationDeg);

// Throws DataError naming the key ("camera.view_up", ...) for a degenerate camera.
void validateCamera(const Camera& camera, const char* sourceName);

// A ray with origin at view depth 0 (perspective: the eye) whose direction has unit component
// along the view direction, so that the ray parameter t is the view depth of the point reached.
struct Ray {
  glm::dvec3 origin;
  glm::dvec3 direction;  // not normalized: dot(direction, forward) == 1
};

// Orthonormal frame and projection for one image size. Cheap to copy; immutable.
class View {
 public:
  View(const Camera& camera, int widthPx, int heightPx);

  int widthPx() const { return width_; }
  int heightPx() const { return height_; }
  const Camera& camera() const { return camera_; }
  const glm::dvec3& eye() const { return eye_; }
  const glm::dvec3& forward() const { return forward_; }
  const glm::dvec3& right() const { return right_; }
  const glm::dvec3& up() const { return up_; }
  bool parallel() const { return camera_.parallelProjection; }
  double nearDepth() const { return camera_.nearDepth; }

  // The ray through the centre of pixel (column, row).
  Ray pixelRay(int column, int row) const { return rayAt(column + 0.5, row + 0.5); }
  // The ray through a continuous screen position in pixels (x right, y down).
  Ray rayAt(double xPx, double yPx) const;
  // View depth of a world point: its distance along the view direction from the eye plane.
  double depth(const glm::dvec3& world) const;
  // Screen position in pixels (x right, y down) of a world point with depth > 0 (any depth for
  // parallel views).
  glm::dvec2 project(const glm::dvec3& world) const;
  // Length in world units of the ray through screen point (xPx, yPx) per unit of view depth.
  double lengthPerDepth(double xPx, double yPx) const;
  // lengthPerDepth at the centres of the pixels [column0, column0 + columns) x [row0, row0 + rows),
  // row by row into out (columns * rows values), bit for bit as pixel by pixel.
  void lengthsPerDepth(int column0, int row0, int columns, int rows, std::span<double> out) const;

 private:
  Camera camera_;
  int width_;
  int height_;
  glm::dvec3 eye_, forward_, right_, up_;
  double halfHeight_;  // tan(angle / 2) for perspective, the parallel scale for parallel
  double aspect_;      // width / height
};

}  // namespace vf
