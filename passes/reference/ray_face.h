#pragma once
// Watertight ray-triangle intersection in double precision (Woop, Benthin and Wald 2013,
// "Watertight Ray/Triangle Intersection"), with every edge function computed from its two vertices
// in ascending id order. A shared edge therefore has bit-identical edge functions (up to sign) in
// every face that contains it, so a ray crossing the edge hits exactly one side, or, when the
// edge function is exactly zero, every face around it; a ray through a vertex hits every
// (not edge-on) face around the vertex. Those ties are then grouped by depth (trace_rays.cpp).
#include <cmath>
#include <utility>

#include <glm/vec3.hpp>

namespace vf::detail {

// Per-ray constants of the shear that maps the ray onto the +z axis.
struct RayShear {
  glm::dvec3 origin;
  int kx = 0, ky = 1, kz = 2;
  double sx = 0, sy = 0, sz = 1;
};

inline RayShear makeRayShear(const glm::dvec3& origin, const glm::dvec3& direction) {
  RayShear r;
  r.origin = origin;
  const glm::dvec3 a(std::abs(direction.x), std::abs(direction.y), std::abs(direction.z));
  r.kz = a.x > a.y ? (a.x > a.z ? 0 : 2) : (a.y > a.z ? 1 : 2);
  r.kx = (r.kz + 1) % 3;
  r.ky = (r.kx + 1) % 3;
  if (direction[r.kz] < 0.0) std::swap(r.kx, r.ky);  // keeps the winding of the 2-D projection
  r.sx = direction[r.kx] / direction[r.kz];
  r.sy = direction[r.ky] / direction[r.kz];
  r.sz = 1.0 / direction[r.kz];
  return r;
}

struct FaceHit {
  double t;           // ray parameter (the view depth for View::pixelRay rays)
  double w0, w1, w2;  // barycentric weights of the face's vertices (ascending ids)
};

// p0, p1, p2 are the face's vertices in ascending id order. Returns false for a miss or an
// edge-on face (determinant zero).
inline bool intersectFace(const RayShear& r, const glm::dvec3& p0, const glm::dvec3& p1,
                          const glm::dvec3& p2, FaceHit& hit) {
  const glm::dvec3 a = p0 - r.origin;
  const glm::dvec3 b = p1 - r.origin;
  const glm::dvec3 c = p2 - r.origin;
  const double ax = a[r.kx] - r.sx * a[r.kz], ay = a[r.ky] - r.sy * a[r.kz];
  const double bx = b[r.kx] - r.sx * b[r.kz], by = b[r.ky] - r.sy * b[r.kz];
  const double cx = c[r.kx] - r.sx * c[r.kz], cy = c[r.ky] - r.sy * c[r.kz];
  // Edge functions, lower id first: e12 weighs vertex 0, e20 vertex 1, e01 vertex 2.
  const double e12 = bx * cy - by * cx;
  const double e20 = -(ax * cy - ay * cx);
  const double e01 = ax * by - ay * bx;
  if ((e12 < 0.0 || e20 < 0.0 || e01 < 0.0) && (e12 > 0.0 || e20 > 0.0 || e01 > 0.0)) return false;
  const double det = e12 + e20 + e01;
  if (det == 0.0) return false;
  const double az = r.sz * a[r.kz], bz = r.sz * b[r.kz], cz = r.sz * c[r.kz];
  const double inv = 1.0 / det;
  hit.w0 = e12 * inv;
  hit.w1 = e20 * inv;
  hit.w2 = e01 * inv;
  hit.t = (e12 * az + e20 * bz + e01 * cz) * inv;
  return true;
}

}  // namespace vf::detail
