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

// Relative rounding bound of the edge functions and the determinant, against the magnitudes of
// the terms they are computed from: a few dozen roundings of 2^-53 (1.1e-16), with a wide margin.
inline constexpr double kEdgeRounding = 1e-13;

// The edge functions of a face, lower id first (e12 weighs vertex 0, e20 vertex 1, e01 vertex
// 2), and the bound on their rounding error.
struct EdgeFunctions {
  double e12, e20, e01;
  double bound;
  double az, bz, cz;
};

inline EdgeFunctions edgeFunctions(const RayShear& r, const glm::dvec3& p0, const glm::dvec3& p1,
                                   const glm::dvec3& p2) {
  const glm::dvec3 a = p0 - r.origin;
  const glm::dvec3 b = p1 - r.origin;
  const glm::dvec3 c = p2 - r.origin;
  const double ax = a[r.kx] - r.sx * a[r.kz], ay = a[r.ky] - r.sy * a[r.kz];
  const double bx = b[r.kx] - r.sx * b[r.kz], by = b[r.ky] - r.sy * b[r.kz];
  const double cx = c[r.kx] - r.sx * c[r.kz], cy = c[r.ky] - r.sy * c[r.kz];
  // Magnitudes before cancellation: the sheared coordinates are differences of terms this large.
  const auto mx = [&](const glm::dvec3& p) {
    return std::abs(p[r.kx]) + std::abs(r.origin[r.kx]) +
           std::abs(r.sx) * (std::abs(p[r.kz]) + std::abs(r.origin[r.kz]));
  };
  const auto my = [&](const glm::dvec3& p) {
    return std::abs(p[r.ky]) + std::abs(r.origin[r.ky]) +
           std::abs(r.sy) * (std::abs(p[r.kz]) + std::abs(r.origin[r.kz]));
  };
  const double mAx = mx(p0), mAy = my(p0), mBx = mx(p1), mBy = my(p1);
  const double mCx = mx(p2), mCy = my(p2);
  EdgeFunctions e;
  e.e12 = bx * cy - by * cx;
  e.e20 = -(ax * cy - ay * cx);
  e.e01 = ax * by - ay * bx;
  // A product u * v of coordinates rounded by about 2^-53 of their magnitudes m(u), m(v) is off by
  // about 2^-53 (m(u) |v| + |u| m(v)).
  const auto product = [](double mu, double u, double mv, double v) {
    return mu * std::abs(v) + std::abs(u) * mv;
  };
  e.bound = kEdgeRounding *
            (product(mBx, bx, mCy, cy) + product(mBy, by, mCx, cx) + product(mAx, ax, mCy, cy) +
             product(mAy, ay, mCx, cx) + product(mAx, ax, mBy, by) + product(mAy, ay, mBx, bx));
  e.az = r.sz * a[r.kz];
  e.bz = r.sz * b[r.kz];
  e.cz = r.sz * c[r.kz];
  return e;
}

// Whether the face's plane holds the ray up to rounding (every edge function within its rounding
// bound): the ray runs along the face, or along one of its edges, or through its plane outside it.
inline bool faceHoldsRay(const RayShear& r, const glm::dvec3& p0, const glm::dvec3& p1,
                         const glm::dvec3& p2) {
  const EdgeFunctions e = edgeFunctions(r, p0, p1, p2);
  return std::abs(e.e12) <= e.bound && std::abs(e.e20) <= e.bound && std::abs(e.e01) <= e.bound;
}

struct FaceHit {
  double t;           // ray parameter (the view depth for View::pixelRay rays)
  double w0, w1, w2;  // barycentric weights of the face's vertices (ascending ids)
};

// p0, p1, p2 are the face's vertices in ascending id order. Returns false for a miss or a face
// edge-on up to rounding (the determinant within its rounding bound): the ray is then parallel
// to its plane, and when it passes through the face it lies in the plane (faceHoldsRay), where
// the face's depth would be rounding noise over rounding noise.
inline bool intersectFace(const RayShear& r, const glm::dvec3& p0, const glm::dvec3& p1,
                          const glm::dvec3& p2, FaceHit& hit) {
  const EdgeFunctions e = edgeFunctions(r, p0, p1, p2);
  if ((e.e12 < 0.0 || e.e20 < 0.0 || e.e01 < 0.0) && (e.e12 > 0.0 || e.e20 > 0.0 || e.e01 > 0.0)) {
    return false;
  }
  const double det = e.e12 + e.e20 + e.e01;
  if (!(std::abs(det) > e.bound)) return false;
  const double inv = 1.0 / det;
  hit.w0 = e.e12 * inv;
  hit.w1 = e.e20 * inv;
  hit.w2 = e.e01 * inv;
  hit.t = (e.e12 * e.az + e.e20 * e.bz + e.e01 * e.cz) * inv;
  return true;
}

}  // namespace vf::detail
