// Face setup (the paper's first, parallel phase): vertices transformed once, then per face its
// screen polygon, exact orientation, pixel bounds and perspective-correct depth and scalar
// interpolation. Faces crossing the near plane are clipped to it, and each cell cut by the near
// plane gets its cross-section as a pseudo-face, so that rays starting inside the mesh know their
// first cell. Faces and cross-sections of cells left out of the walk (walk_cells.cpp) are culled.
#include <algorithm>
#include <cmath>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_reduce.h>
#include <oneapi/tbb/parallel_sort.h>
#include <glm/geometric.hpp>

#include "engine/large_array.h"
#include "passes/zsweep/zsweep_types.h"

namespace vf::detail {
namespace {

// Below this fraction of the farthest vertex depth a perspective view cannot project points; a
// view with near depth 0 starts its rays there instead of at the eye (a length error of this
// relative size on the first segment only).
constexpr double kPerspectiveNearFraction = 1e-7;

// Error-free transformations for the exact orientation fallback.
inline void twoSum(double a, double b, double& sum, double& err) {
  sum = a + b;
  const double bb = sum - a;
  err = (a - (sum - bb)) + (b - bb);
}

inline void twoProduct(double a, double b, double& product, double& err) {
  product = a * b;
  err = std::fma(a, b, -product);
}

// Adds b to the nonoverlapping expansion e (increasing magnitude), dropping zero components.
int growExpansion(double* e, int length, double b) {
  double q = b;
  int out = 0;
  for (int i = 0; i < length; ++i) {
    double sum = 0, err = 0;
    twoSum(q, e[i], sum, err);
    q = sum;
    if (err != 0.0) e[out++] = err;
  }
  if (q != 0.0) e[out++] = q;
  return out;
}

// Storage kept from an earlier frame is reused as is (its values are all rewritten); new storage
// is advised onto huge pages before it is first touched.
template <class T>
void resizeReusing(std::vector<T>& v, std::size_t n) {
  if (v.capacity() >= n) {
    v.resize(n);
    return;
  }
  std::vector<T>().swap(v);
  resizeLarge(v, n);
}

struct Affine {
  double c, x, y;  // c + x * px + y * py
  double at(double px, double py) const { return c + x * px + y * py; }
};

// The pixel rays as affine functions of pixel coordinates: origin o0 + x ox + y oy, direction
// d0 + x dx + y dy (exact for View::rayAt, which is affine in x and y).
struct RayMaps {
  glm::dvec3 o0, ox, oy, d0, dx, dy;
  explicit RayMaps(const View& view) {
    const Ray r00 = view.rayAt(0.0, 0.0);
    const Ray r10 = view.rayAt(1.0, 0.0);
    const Ray r01 = view.rayAt(0.0, 1.0);
    o0 = r00.origin;
    ox = r10.origin - o0;
    oy = r01.origin - o0;
    d0 = r00.direction;
    dx = r10.direction - d0;
    dy = r01.direction - d0;
  }
};

// Depth (as 1/depth for perspective) and scalar (as scalar/depth) of the plane through three
// world points, as affine functions of pixel coordinates. Returns false when the plane contains
// the view direction (the face is seen edge-on).
[[gnu::always_inline]] inline bool planeInterpolation(const View& view, const RayMaps& rays,
                                                      const glm::dvec3 p[3], const double s[3],
                                                      Affine& a, Affine& b) {
  const glm::dvec3 e1 = p[1] - p[0];
  const glm::dvec3 e2 = p[2] - p[0];
  const glm::dvec3 n = glm::cross(e1, e2);
  const double d11 = glm::dot(e1, e1), d12 = glm::dot(e1, e2), d22 = glm::dot(e2, e2);
  const double det = d11 * d22 - d12 * d12;
  if (!(det > 0.0)) return false;
  const double ds1 = s[1] - s[0], ds2 = s[2] - s[0];
  // In-plane gradient of the linear scalar.
  const glm::dvec3 g = ((ds1 * d22 - ds2 * d12) / det) * e1 + ((ds2 * d11 - ds1 * d12) / det) * e2;

  if (!view.parallel()) {
    const glm::dvec3& d0 = rays.d0;
    const glm::dvec3& dx = rays.dx;
    const glm::dvec3& dy = rays.dy;
    const double denom = glm::dot(n, p[0] - view.eye());
    if (denom == 0.0 || !std::isfinite(denom)) return false;
    a = {glm::dot(n, d0) / denom, glm::dot(n, dx) / denom, glm::dot(n, dy) / denom};
    const double k = s[0] + glm::dot(g, view.eye() - p[0]);
    b = {k * a.c + glm::dot(g, d0), k * a.x + glm::dot(g, dx), k * a.y + glm::dot(g, dy)};
  } else {
    const glm::dvec3& o0 = rays.o0;
    const glm::dvec3& ox = rays.ox;
    const glm::dvec3& oy = rays.oy;
    const glm::dvec3 f = view.forward();
    const double denom = glm::dot(n, f);
    if (denom == 0.0 || !std::isfinite(denom)) return false;
    a = {glm::dot(n, p[0] - o0) / denom, -glm::dot(n, ox) / denom, -glm::dot(n, oy) / denom};
    const double gf = glm::dot(g, f);
    b = {s[0] + glm::dot(g, o0 - p[0]) + gf * a.c, glm::dot(g, ox) + gf * a.x,
         glm::dot(g, oy) + gf * a.y};
  }
  return std::isfinite(a.c + a.x + a.y + b.c + b.x + b.y);
}

// Pixel index range [lo, hi) whose centres lie in [minX, maxX], clamped to [0, size).
[[gnu::always_inline]] inline void centreRange(double minX, double maxX, int size, float& lo,
                                               float& hi) {
  const double clampLo = std::clamp(minX, -1.0, size + 1.0);
  const double clampHi = std::clamp(maxX, -1.0, size + 1.0);
  const double first = std::max(0.0, firstCentreAtOrAfter(clampLo));
  const double last = std::min(size - 1.0, lastCentreAtOrBefore(clampHi));
  lo = static_cast<float>(first);
  hi = static_cast<float>(last + 1.0);
}

constexpr ScreenRect kEmptyRect{0.f, 0.f, 0.f, 0.f};

// An aggregate without default member initializers: `Polygon3 p{}` is empty (count 0), while
// the per-face path fills its three points into a `Polygon3 p;` without zeroing 200 bytes first
// (only the first `count` points are ever read).
struct Polygon3 {
  int count;
  std::array<glm::dvec3, 4> world;
  std::array<double, 4> scalar;
  std::array<double, 4> x, y, depth;
};

class Setup {
 public:
  Setup(const FaceSetupInput& in, FrameSetup& out) : in_(in), out_(out), rays_(in.view) {}

  void vertexDepths() {
    const std::size_t nv = in_.mesh.vertexCount();
    const std::size_t nf = in_.topology.faces.size();
    out_.perspective = !in_.view.parallel();
    out_.widthPx = in_.view.widthPx();
    out_.heightPx = in_.view.heightPx();
    out_.faceCount = nf;
    resizeReusing(out_.vertexDepth, nv);
    resizeReusing(out_.screenX, nv);
    resizeReusing(out_.screenY, nv);
    resizeReusing(out_.vertexKey, nv);
    // Every face's entries are written by faceGeometry and faceKeys, which run side by side.
    resizeReusing(out_.rects, nf);
    resizeReusing(out_.rasters, nf);
    resizeReusing(out_.sweepKey, nf);
    out_.polygons.clear();
    out_.pseudoCell.clear();

    const double maxDepth = oneapi::tbb::parallel_reduce(
        oneapi::tbb::blocked_range<std::size_t>(0, nv, 4096), 0.0,
        [&](const oneapi::tbb::blocked_range<std::size_t>& r, double m) {
          for (std::size_t v = r.begin(); v < r.end(); ++v) {
            depth_[v] = in_.view.depth(glm::dvec3(in_.mesh.positions[v]));
            out_.vertexKey[v] =
                vertexSortKey(static_cast<float>(depth_[v]), static_cast<int32_t>(v));
            m = std::max(m, std::fabs(depth_[v]));
          }
          return m;
        },
        [](double x, double y) { return std::max(x, y); });
    near_ = in_.view.nearDepth();
    if (out_.perspective) near_ = std::max(near_, kPerspectiveNearFraction * maxDepth);
    if (!(near_ > 0.0) && out_.perspective) near_ = std::numeric_limits<double>::min();
    out_.nearDepth = near_;
  }

  void vertexProjection() {
    const std::size_t nv = in_.mesh.vertexCount();
    anyBehind_ = oneapi::tbb::parallel_reduce(
        oneapi::tbb::blocked_range<std::size_t>(0, nv, 4096), false,
        [&](const oneapi::tbb::blocked_range<std::size_t>& r, bool any) {
          for (std::size_t v = r.begin(); v < r.end(); ++v) {
            const double z = depth_[v];
            if (z >= near_ || !out_.perspective) {
              const glm::dvec2 s = in_.view.project(glm::dvec3(in_.mesh.positions[v]));
              out_.screenX[v] = s.x;
              out_.screenY[v] = s.y;
            } else {
              out_.screenX[v] = out_.screenY[v] = std::numeric_limits<double>::quiet_NaN();
            }
            any = any || z < near_;
          }
          return any;
        },
        [](bool x, bool y) { return x || y; });
  }

  // The sweep order of the vertices, (float depth, id), as ranks from 1 (0 is kept for the
  // pseudo-faces, which come first): a face's sweep key is its nearest vertex's rank.
  void vertexRanks() {
    const std::size_t nv = in_.mesh.vertexCount();
    resizeReusing(sortedKeys_, nv);
    std::copy(out_.vertexKey.begin(), out_.vertexKey.end(), sortedKeys_.begin());
    oneapi::tbb::parallel_sort(sortedKeys_.begin(), sortedKeys_.end());
    resizeReusing(out_.vertexRank, nv);
    resizeReusing(out_.rankDepth, nv + 1);
    out_.rankDepth[0] = -std::numeric_limits<float>::infinity();
    oneapi::tbb::parallel_for(std::size_t{0}, nv, [&](std::size_t k) {
      out_.vertexRank[sortedKeys_[k] & 0xffffffffu] = static_cast<uint32_t>(k + 1);
      out_.rankDepth[k + 1] = sortKeyDepth(sortedKeys_[k]);
    });
  }

  void faceGeometry() {
    const std::size_t nf = in_.topology.faces.size();
    clipped_.assign(anyBehind_ ? nf : 0, 0);
    oneapi::tbb::parallel_for(oneapi::tbb::blocked_range<std::size_t>(0, nf, 1024),
                              [&](const oneapi::tbb::blocked_range<std::size_t>& r) {
                                for (std::size_t f = r.begin(); f < r.end(); ++f) {
                                  if (!setupFace(f)) clipped_[f] = 1;
                                }
                              });
  }

  void faceKeys() {
    const std::size_t nf = in_.topology.faces.size();
    oneapi::tbb::parallel_for(oneapi::tbb::blocked_range<std::size_t>(0, nf, 4096),
                              [&](const oneapi::tbb::blocked_range<std::size_t>& r) {
                                for (std::size_t f = r.begin(); f < r.end(); ++f) {
                                  const TriFace& tri = in_.topology.faces[f];
                                  out_.sweepKey[f] =
                                      std::min({out_.vertexRank[tri[0]], out_.vertexRank[tri[1]],
                                                out_.vertexRank[tri[2]]});
                                }
                              });
  }

  // Faces and cells cut by the near plane are few (a surface's worth); handled serially so that
  // polygon and pseudo-face ids are deterministic.
  void nearPlane() {
    if (!anyBehind_) return;
    const std::size_t nf = in_.topology.faces.size();
    for (std::size_t f = 0; f < nf; ++f) {
      if (clipped_[f]) setupClippedFace(f);
    }
    setupPseudoFaces();
  }

 private:
  // Returns false when the face needs near-plane clipping.
  bool setupFace(std::size_t f) {
    const TriFace& tri = in_.topology.faces[f];
    int behind = 0;
    for (int k = 0; k < 3; ++k) behind += depth_[tri[k]] < near_ ? 1 : 0;
    out_.rects[f] = kEmptyRect;
    if (behind == 3 || in_.walk.faceCells[f][0] < 0) return true;
    if (behind > 0) return false;
    Polygon3 poly;
    poly.count = 3;
    for (int k = 0; k < 3; ++k) {
      const int32_t v = tri[k];
      poly.world[k] = glm::dvec3(in_.mesh.positions[v]);
      poly.scalar[k] = in_.scalars[v];
      poly.x[k] = out_.screenX[v];
      poly.y[k] = out_.screenY[v];
      poly.depth[k] = depth_[v];
    }
    finish(f, poly, poly, -1);
    return true;
  }

  // The point where the near plane cuts edge (u, v), computed the same way by every face and
  // cell that has the edge, so that clipped polygons share their cut edges bit for bit.
  void crossing(int32_t u, int32_t v, glm::dvec3& world, double& scalar, double& x,
                double& y) const {
    if (u > v) std::swap(u, v);
    for (int32_t w : {u, v}) {
      if (depth_[w] == near_) {
        world = glm::dvec3(in_.mesh.positions[w]);
        scalar = in_.scalars[w];
        x = out_.screenX[w];
        y = out_.screenY[w];
        return;
      }
    }
    const glm::dvec3 pu(in_.mesh.positions[u]), pv(in_.mesh.positions[v]);
    const double t = (near_ - depth_[u]) / (depth_[v] - depth_[u]);
    world = pu + t * (pv - pu);
    scalar = in_.scalars[u] + t * (static_cast<double>(in_.scalars[v]) - in_.scalars[u]);
    const glm::dvec2 s = in_.view.project(world);
    x = s.x;
    y = s.y;
  }

  void addCrossing(Polygon3& poly, int32_t u, int32_t v) const {
    glm::dvec3 w;
    double s = 0, x = 0, y = 0;
    crossing(u, v, w, s, x, y);
    addPoint(poly, w, s, x, y, near_);
  }

  static void addPoint(Polygon3& poly, const glm::dvec3& w, double s, double x, double y,
                       double depth) {
    if (poly.count > 0 && poly.x[poly.count - 1] == x && poly.y[poly.count - 1] == y) return;
    if (poly.count >= 4) return;
    poly.world[poly.count] = w;
    poly.scalar[poly.count] = s;
    poly.x[poly.count] = x;
    poly.y[poly.count] = y;
    poly.depth[poly.count] = depth;
    ++poly.count;
  }

  // Sutherland-Hodgman against depth >= near, keeping the cyclic order.
  void setupClippedFace(std::size_t f) {
    const TriFace& tri = in_.topology.faces[f];
    Polygon3 poly{};
    for (int k = 0; k < 3; ++k) {
      const int32_t a = tri[k], b = tri[(k + 1) % 3];
      const bool aIn = depth_[a] >= near_, bIn = depth_[b] >= near_;
      if (aIn) {
        addPoint(poly, glm::dvec3(in_.mesh.positions[a]), in_.scalars[a], out_.screenX[a],
                 out_.screenY[a], depth_[a]);
      }
      if (aIn != bIn) addCrossing(poly, a, b);
    }
    dropClosingDuplicate(poly);
    Polygon3 plane{};
    plane.count = 3;
    for (int k = 0; k < 3; ++k) {
      plane.world[k] = glm::dvec3(in_.mesh.positions[tri[k]]);
      plane.scalar[k] = in_.scalars[tri[k]];
    }
    finish(f, poly, plane, static_cast<int32_t>(out_.polygons.size()));
  }

  static void dropClosingDuplicate(Polygon3& poly) {
    if (poly.count > 1 && poly.x[0] == poly.x[poly.count - 1] &&
        poly.y[0] == poly.y[poly.count - 1]) {
      --poly.count;
    }
  }

  // The near-plane cross-section of every cell cut by it, in cyclic order.
  void setupPseudoFaces() {
    const auto& tets = in_.mesh.tets;
    for (std::size_t c = 0; c < tets.size(); ++c) {
      if (in_.walk.cellLeftOut(c)) continue;
      const Tet& t = tets[c];
      std::array<int32_t, 4> behind{}, front{};
      int nb = 0, nfr = 0;
      for (int32_t v : t) {
        if (depth_[v] < near_) {
          behind[nb++] = v;
        } else {
          front[nfr++] = v;
        }
      }
      if (nb == 0 || nfr == 0) continue;
      Polygon3 poly{};
      if (nb == 2) {
        addCrossing(poly, behind[0], front[0]);
        addCrossing(poly, behind[0], front[1]);
        addCrossing(poly, behind[1], front[1]);
        addCrossing(poly, behind[1], front[0]);
      } else if (nb == 1) {
        for (int k = 0; k < 3; ++k) addCrossing(poly, behind[0], front[k]);
      } else {
        for (int k = 0; k < 3; ++k) addCrossing(poly, behind[k], front[0]);
      }
      dropClosingDuplicate(poly);
      if (poly.count < 3) continue;
      // The plane of the cross-section is the near plane: use its largest-area corner triangle.
      Polygon3 plane{};
      plane.count = 3;
      double best = -1;
      for (int skip = 0; skip < poly.count; ++skip) {
        int idx[3], m = 0;
        for (int k = 0; k < poly.count && m < 3; ++k) {
          if (k != skip || poly.count == 3) idx[m++] = k;
        }
        const double area = glm::length(glm::cross(poly.world[idx[1]] - poly.world[idx[0]],
                                                   poly.world[idx[2]] - poly.world[idx[0]]));
        if (area > best) {
          best = area;
          for (int k = 0; k < 3; ++k) {
            plane.world[k] = poly.world[idx[k]];
            plane.scalar[k] = poly.scalar[idx[k]];
          }
        }
        if (poly.count == 3) break;
      }
      const std::size_t id = out_.rects.size();
      out_.rects.push_back(kEmptyRect);
      out_.rasters.push_back(FaceRaster{});
      out_.sweepKey.push_back(0);
      out_.pseudoCell.push_back(static_cast<int32_t>(c));
      finish(id, poly, plane, static_cast<int32_t>(out_.polygons.size()));
      if (out_.rects[id].empty()) {
        out_.rects.pop_back();
        out_.rasters.pop_back();
        out_.sweepKey.pop_back();
        out_.pseudoCell.pop_back();
      }
    }
  }

  // Orientation, bounds and interpolation of a screen polygon; `plane` gives the world triangle
  // whose plane and linear scalar the polygon lies in. polygonSlot >= 0 stores the polygon.
  void finish(std::size_t f, const Polygon3& poly, const Polygon3& plane, int32_t polygonSlot) {
    out_.rects[f] = kEmptyRect;
    if (poly.count < 3) return;
    int orientation = 0;
    for (int k = 2; k < poly.count && orientation == 0; ++k) {
      orientation =
          orientSign(poly.x[0], poly.y[0], poly.x[k - 1], poly.y[k - 1], poly.x[k], poly.y[k]);
    }
    if (orientation == 0) return;  // seen edge-on: zero projected area, covers no pixel
    double minX = poly.x[0], maxX = poly.x[0], minY = poly.y[0], maxY = poly.y[0];
    double minZ = poly.depth[0], maxZ = poly.depth[0];
    for (int k = 1; k < poly.count; ++k) {
      minX = std::min(minX, poly.x[k]);
      maxX = std::max(maxX, poly.x[k]);
      minY = std::min(minY, poly.y[k]);
      maxY = std::max(maxY, poly.y[k]);
      minZ = std::min(minZ, poly.depth[k]);
      maxZ = std::max(maxZ, poly.depth[k]);
    }
    ScreenRect rect{};
    centreRange(minX, maxX, out_.widthPx, rect.x0, rect.x1);
    centreRange(minY, maxY, out_.heightPx, rect.y0, rect.y1);
    if (rect.empty()) return;  // wholly outside the view or between pixel centres
    if (!std::isfinite(minX + maxX + minY + maxY)) return;
    Affine a{}, b{};
    const double s[3] = {plane.scalar[0], plane.scalar[1], plane.scalar[2]};
    const bool edgeOn = !planeInterpolation(in_.view, rays_, plane.world.data(), s, a, b);
    if (edgeOn) a = b = Affine{};
    // The scalar range of the polygon's own points (a pseudo-face's plane triangle may omit
    // one of its four) and of the plane triangle (a clipped face lies inside its triangle).
    double minS = plane.scalar[0], maxS = plane.scalar[0];
    for (int k = 1; k < plane.count; ++k) {
      minS = std::min(minS, plane.scalar[k]);
      maxS = std::max(maxS, plane.scalar[k]);
    }
    for (int k = 0; k < poly.count; ++k) {
      minS = std::min(minS, poly.scalar[k]);
      maxS = std::max(maxS, poly.scalar[k]);
    }
    FaceRaster& r = out_.rasters[f];
    const float anchorX = anchorOf(rect.x0, rect.x1);
    const float anchorY = anchorOf(rect.y0, rect.y1);
    r.a0 = static_cast<float>(a.at(anchorX, anchorY));
    r.ax = static_cast<float>(a.x);
    r.ay = static_cast<float>(a.y);
    r.b0 = static_cast<float>(b.at(anchorX, anchorY));
    r.bx = static_cast<float>(b.x);
    r.by = static_cast<float>(b.y);
    r.depthMin = static_cast<float>(minZ);
    r.depthMax = static_cast<float>(maxZ);
    r.scalarMin = static_cast<float>(minS);
    r.scalarMax = static_cast<float>(maxS);
    r.orientation = static_cast<int8_t>(orientation);
    r.polygon = polygonSlot;
    // Edge-on in 3D (the plane contains the rays) yet with a nonzero exact projected area, as
    // rounded screen positions make it: it covers a sliver of pixels, so keep it (its
    // neighbours rely on it), interpolated along the sliver per pixel.
    r.edgeOn = edgeOn ? 1 : 0;
    std::array<float, 4> pa{}, pb{};
    for (int k = 0; k < poly.count && edgeOn; ++k) {
      const double z = poly.depth[k], sc = poly.scalar[k];
      pa[k] = static_cast<float>(out_.perspective ? 1.0 / z : z);
      pb[k] = static_cast<float>(out_.perspective ? sc / z : sc);
    }
    if (edgeOn && polygonSlot < 0) {
      r.a0 = pa[0];
      r.ax = pa[1];
      r.ay = pa[2];
      r.b0 = pb[0];
      r.bx = pb[1];
      r.by = pb[2];
    }
    if (polygonSlot >= 0) {
      ScreenPolygon sp;
      sp.count = poly.count;
      for (int k = 0; k < poly.count; ++k) {
        sp.x[k] = poly.x[k];
        sp.y[k] = poly.y[k];
      }
      sp.a = pa;
      sp.b = pb;
      out_.polygons.push_back(sp);
    }
    out_.rects[f] = rect;
  }

  const FaceSetupInput& in_;
  FrameSetup& out_;
  const RayMaps rays_;
  std::vector<double>& depth_ = out_.vertexDepth;
  std::vector<uint64_t>& sortedKeys_ = out_.sortedVertexKeys;
  double near_ = 0;
  bool anyBehind_ = false;
  std::vector<uint8_t> clipped_;  // per face when anyBehind_: 1 when it needs near-plane clipping
};

}  // namespace

int exactOrientSign(double ax, double ay, double bx, double by, double cx, double cy) {
  // det = (bx - ax)(cy - ay) - (by - ay)(cx - ax), every difference split into an exact
  // (hi, lo) pair and every product into an exact (product, error) pair: 16 exact terms.
  double d[4][2];
  twoSum(bx, -ax, d[0][0], d[0][1]);
  twoSum(cy, -ay, d[1][0], d[1][1]);
  twoSum(by, -ay, d[2][0], d[2][1]);
  twoSum(cx, -ax, d[3][0], d[3][1]);
  double e[40];
  int n = 0;
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      double p = 0, err = 0;
      twoProduct(d[0][i], d[1][j], p, err);
      n = growExpansion(e, n, p);
      n = growExpansion(e, n, err);
      twoProduct(d[2][i], d[3][j], p, err);
      n = growExpansion(e, n, -p);
      n = growExpansion(e, n, -err);
    }
  }
  if (n == 0) return 0;
  return e[n - 1] > 0 ? 1 : -1;
}

struct FaceSetup::Impl : Setup {
  using Setup::Setup;
};

FaceSetup::FaceSetup(const FaceSetupInput& input, FrameSetup& out)
    : impl_(std::make_unique<Impl>(input, out)) {}
FaceSetup::~FaceSetup() = default;
void FaceSetup::vertexDepths() {
  impl_->vertexDepths();
}
void FaceSetup::vertexProjection() {
  impl_->vertexProjection();
}
void FaceSetup::vertexRanks() {
  impl_->vertexRanks();
}
void FaceSetup::faceGeometry() {
  impl_->faceGeometry();
}
void FaceSetup::faceKeys() {
  impl_->faceKeys();
}
void FaceSetup::nearPlane() {
  impl_->nearPlane();
}

}  // namespace vf::detail
