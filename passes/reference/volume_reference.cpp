// The volume reference (passes/reference/README.md "Definition"): the continuous emission-
// absorption integral through the trilinear field, independent of any sample step. Each ray is
// cut at the voxel-cell boundaries it crosses; inside a cell the trilinear field along the ray is
// a cubic, cut again at its extrema and where it crosses a transfer-function breakpoint (or where
// the opacity reaches 1), so that color and opacity are smooth on every piece. A piece is
// integrated by Gauss-Legendre collocation (the optical depth at every node from the interpolant
// of the extinction through all nodes), bisected until the whole and its two halves agree.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/parallel_for.h>
#include <glm/geometric.hpp>

#include "engine/error.h"
#include "engine/stats.h"
#include "passes/methods.h"
#include "passes/reference/optics.h"

namespace vf {
namespace {

constexpr int kNodes = 6;
// A piece is accepted when the whole and its halves agree within this (per channel and in
// transmittance), halved with every split; pieces are never split below kMaxDepth levels.
constexpr long double kPieceTolerance = 1e-12L;
constexpr int kMaxDepth = 30;
// The tolerance is never halved below this: long double rounding (1e-19 of values up to 1) would
// fail every split beyond and grow a full tree of depth kMaxDepth.
constexpr long double kToleranceFloor = 1e-16L;

// Gauss-Legendre nodes and weights on [-1, 1] and the integration matrix of the interpolant:
// integral[k][j] = the integral from -1 to node k of the Lagrange basis polynomial of node j.
struct CollocationRule {
  std::array<long double, kNodes> node{}, weight{};
  std::array<std::array<long double, kNodes>, kNodes> integral{};
};

CollocationRule makeCollocationRule() {
  CollocationRule rule;
  constexpr long double kPi = 3.141592653589793238462643383279502884L;
  for (int i = 0; i < kNodes; ++i) {
    long double x = std::cos(kPi * (i + 0.75L) / (kNodes + 0.5L));
    long double derivative = 0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      long double p0 = 1, p1 = x;  // Legendre recurrence up to P_n
      for (int n = 2; n <= kNodes; ++n) {
        const long double p2 = ((2 * n - 1) * x * p1 - (n - 1) * p0) / n;
        p0 = p1;
        p1 = p2;
      }
      derivative = kNodes * (x * p1 - p0) / (x * x - 1);
      const long double step = p1 / derivative;
      x -= step;
      if (std::abs(step) < 1e-19L) break;
    }
    rule.node[i] = x;
    rule.weight[i] = 2 / ((1 - x * x) * derivative * derivative);
  }
  const auto lagrange = [&](int j, long double x) {
    long double value = 1;
    for (int m = 0; m < kNodes; ++m) {
      if (m != j) value *= (x - rule.node[m]) / (rule.node[j] - rule.node[m]);
    }
    return value;
  };
  // The rule itself on [-1, node k] integrates the degree n-1 basis exactly.
  for (int k = 0; k < kNodes; ++k) {
    const long double half = 0.5L * (rule.node[k] + 1);
    for (int j = 0; j < kNodes; ++j) {
      long double sum = 0;
      for (int q = 0; q < kNodes; ++q)
        sum += rule.weight[q] * lagrange(j, -1 + half * (rule.node[q] + 1));
      rule.integral[k][j] = half * sum;
    }
  }
  return rule;
}

// Light of one stretch relative to the light entering it: rgb emitted and its optical depth.
struct Stretch {
  long double rgb[3] = {0, 0, 0};
  long double depth = 0;
};

Stretch followedBy(const Stretch& front, const Stretch& back) {
  Stretch out;
  const long double t = std::exp(-front.depth);
  for (int c = 0; c < 3; ++c) out.rgb[c] = front.rgb[c] + t * back.rgb[c];
  out.depth = front.depth + back.depth;
  return out;
}

long double difference(const Stretch& a, const Stretch& b) {
  long double d = std::abs(std::exp(-a.depth) - std::exp(-b.depth));
  for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(a.rgb[c] - b.rgb[c]));
  return d;
}

// The trilinear field of one voxel cell along a stretch of ray, as a cubic in x in [0, 3]
// (x = 3 (t - t0) / (t1 - t0)), found from its values at x = 0, 1, 2, 3 by forward differences.
struct CellCubic {
  double c0, c1, c2, c3;
  double at(double x) const { return c0 + x * (c1 + x * (c2 + x * c3)); }
  double slope(double x) const { return c1 + x * (2 * c2 + x * 3 * c3); }
};

CellCubic cubicThrough(double f0, double f1, double f2, double f3) {
  const double d1 = f1 - f0;
  const double d2 = f2 - 2 * f1 + f0;
  const double d3 = f3 - 3 * f2 + 3 * f1 - f0;
  // f0 + d1 x + d2 x (x - 1) / 2 + d3 x (x - 1) (x - 2) / 6, expanded.
  return {f0, d1 - d2 / 2 + d3 / 3, d2 / 2 - d3 / 2, d3 / 6};
}

class VolumeReferenceRenderer final : public Renderer {
 public:
  VolumeReferenceRenderer(std::shared_ptr<const Volume> volume, const TransferFunction& tf)
      : volume_(std::move(volume)), transfer_(tf), rule_(makeCollocationRule()) {
    const glm::ivec3 d = volume_->dims;
    empty_ = d.x < 2 || d.y < 2 || d.z < 2;
    hi_ = volume_->origin + glm::dvec3(d - 1) * volume_->spacing;
    // Color and opacity are linear in the scalar between breakpoints; the clamped opacity is
    // smooth between them once the points where it reaches 1 are breakpoints too.
    breaks_ = transfer_.breakpoints();
    for (const double s : transfer_.opacityCrossings(1.0)) breaks_.push_back(s);
    std::sort(breaks_.begin(), breaks_.end());
    breaks_.erase(std::unique(breaks_.begin(), breaks_.end()), breaks_.end());
  }

  Image renderFrame(const View& view, RunStats& stats) const override {
    const Stopwatch watch;
    Image image(view.widthPx(), view.heightPx());
    oneapi::tbb::enumerable_thread_specific<std::int64_t> pieces(0);
    if (!empty_) {
      oneapi::tbb::parallel_for(oneapi::tbb::blocked_range<int>(0, view.heightPx()),
                                [&](const oneapi::tbb::blocked_range<int>& rows) {
                                  std::int64_t& local = pieces.local();
                                  std::vector<double> cuts;
                                  for (int y = rows.begin(); y < rows.end(); ++y) {
                                    for (int x = 0; x < view.widthPx(); ++x) {
                                      image.at(x, y) =
                                          pixel(view.pixelRay(x, y), view.nearDepth(), cuts, local);
                                    }
                                  }
                                });
    }
    std::int64_t total = 0;
    for (std::int64_t n : pieces) total += n;
    stats.count("pieces", total);
    stats.add("reference", watch.seconds());
    return image;
  }

  // It samples the volume in place; only the transfer function's breakpoints are its own.
  std::size_t setupBytes() const override { return breaks_.size() * sizeof(double); }

 private:
  // The field at a point of the closed cell (i, j, k), trilinear from its corners.
  double trilinear(const double corner[8], const glm::dvec3& local) const {
    const double c00 = corner[0] + local.x * (corner[1] - corner[0]);
    const double c10 = corner[2] + local.x * (corner[3] - corner[2]);
    const double c01 = corner[4] + local.x * (corner[5] - corner[4]);
    const double c11 = corner[6] + local.x * (corner[7] - corner[6]);
    const double c0 = c00 + local.y * (c10 - c00);
    const double c1 = c01 + local.y * (c11 - c01);
    return c0 + local.z * (c1 - c0);
  }

  // Collocation on the stretch [x0, x1] of a cell's cubic; worldPerX converts x to world length.
  Stretch collocate(const CellCubic& field, double x0, double x1, double worldPerX) const {
    const long double half = 0.5L * (static_cast<long double>(x1) - x0);
    const long double centre = 0.5L * (static_cast<long double>(x0) + x1);
    const long double scale = half * worldPerX;
    long double tau[kNodes];
    glm::dvec3 color[kNodes];
    const double invUnit = 1.0 / transfer_.unitDistance();
    for (int k = 0; k < kNodes; ++k) {
      const double s = field.at(static_cast<double>(centre + half * rule_.node[k]));
      const double a = std::clamp(transfer_.opacity(s), 0.0, 1.0);
      tau[k] = a < 1.0 ? -std::log1p(-a) * invUnit : std::numeric_limits<double>::max();
      color[k] = transfer_.color(s);
    }
    Stretch out;
    for (int k = 0; k < kNodes; ++k) {
      long double depth = 0;
      for (int j = 0; j < kNodes; ++j) depth += rule_.integral[k][j] * tau[j];
      const long double w = rule_.weight[k] * scale * tau[k] * std::exp(-scale * depth);
      for (int c = 0; c < 3; ++c) out.rgb[c] += w * color[k][c];
      out.depth += rule_.weight[k] * tau[k];
    }
    out.depth *= scale;
    return out;
  }

  Stretch adaptive(const CellCubic& field, double x0, double x1, double worldPerX,
                   const Stretch& whole, long double tolerance, int depth) const {
    const double mid = 0.5 * (x0 + x1);
    const Stretch left = collocate(field, x0, mid, worldPerX);
    const Stretch right = collocate(field, mid, x1, worldPerX);
    const Stretch halves = followedBy(left, right);
    if (depth >= kMaxDepth || !(mid > x0 && mid < x1) || difference(whole, halves) <= tolerance) {
      return halves;
    }
    const long double half = std::max(0.5L * tolerance, kToleranceFloor);
    return followedBy(adaptive(field, x0, mid, worldPerX, left, half, depth + 1),
                      adaptive(field, mid, x1, worldPerX, right, half, depth + 1));
  }

  // One monotone stretch [x0, x1] of a cell's cubic without a breakpoint inside: transparent,
  // opaque, or integrated.
  void addPiece(const CellCubic& field, double x0, double x1, double worldPerX,
                detail::RayLight& light, std::int64_t& pieces) const {
    if (!(x1 > x0)) return;
    const double s0 = field.at(x0);
    const double s1 = field.at(x1);
    const double sMid = field.at(0.5 * (x0 + x1));
    if (transfer_.maxOpacity(std::min(s0, s1), std::max(s0, s1)) <= 0.0) return;
    ++pieces;
    if (std::clamp(transfer_.opacity(sMid), 0.0, 1.0) >= 1.0) {
      // Opaque from the piece's front on: its color there is the rest of the ray's light.
      const glm::dvec3 c = transfer_.color(s0);
      light.r += light.transmittance * c.r;
      light.g += light.transmittance * c.g;
      light.b += light.transmittance * c.b;
      light.transmittance = 0;
      return;
    }
    const Stretch whole = collocate(field, x0, x1, worldPerX);
    const Stretch s = adaptive(field, x0, x1, worldPerX, whole, kPieceTolerance, 0);
    light.r += light.transmittance * s.rgb[0];
    light.g += light.transmittance * s.rgb[1];
    light.b += light.transmittance * s.rgb[2];
    light.transmittance *= std::exp(-s.depth);
  }

  // The root of field = level in the monotone stretch [x0, x1] (bisection to the last bit).
  static double crossing(const CellCubic& field, double x0, double x1, double level) {
    const bool rising = field.at(x1) > field.at(x0);
    for (int i = 0; i < 200 && x1 - x0 > 0; ++i) {
      const double mid = 0.5 * (x0 + x1);
      if (!(mid > x0 && mid < x1)) break;
      if ((field.at(mid) < level) == rising) {
        x0 = mid;
      } else {
        x1 = mid;
      }
    }
    return 0.5 * (x0 + x1);
  }

  // The stretch [tA, tB] of the ray inside voxel cell `cell`.
  void addCell(const Ray& ray, const glm::ivec3& cell, double tA, double tB,
               detail::RayLight& light, std::int64_t& pieces) const {
    const Volume& v = *volume_;
    double corner[8];
    for (int n = 0; n < 8; ++n) {
      corner[n] = v.at(cell.x + (n & 1), cell.y + ((n >> 1) & 1), cell.z + ((n >> 2) & 1));
      if (!std::isfinite(corner[n])) return;
    }
    const glm::dvec3 cellOrigin = v.origin + glm::dvec3(cell) * v.spacing;
    double f[4];
    for (int n = 0; n < 4; ++n) {
      const double t = tA + (tB - tA) * (n / 3.0);
      const glm::dvec3 local =
          glm::clamp((ray.origin + t * ray.direction - cellOrigin) / v.spacing, 0.0, 1.0);
      f[n] = trilinear(corner, local);
    }
    const CellCubic field = cubicThrough(f[0], f[1], f[2], f[3]);
    const double worldPerX = (tB - tA) / 3.0 * glm::length(ray.direction);
    // Monotone stretches: cut at the roots of the derivative inside (0, 3).
    double cuts[4] = {0.0, 3.0, 3.0, 3.0};
    int cutCount = 1;
    const double qa = 3 * field.c3, qb = 2 * field.c2, qc = field.c1;
    if (qa != 0.0) {
      const double disc = qb * qb - 4 * qa * qc;
      if (disc > 0.0) {
        const double root = std::sqrt(disc);
        const double q = -0.5 * (qb + (qb >= 0 ? root : -root));
        for (const double r : {q / qa, q != 0.0 ? qc / q : 3.0}) {
          if (r > 0.0 && r < 3.0) cuts[cutCount++] = r;
        }
      }
    } else if (qb != 0.0) {
      const double r = -qc / qb;
      if (r > 0.0 && r < 3.0) cuts[cutCount++] = r;
    }
    if (cutCount == 3 && cuts[2] < cuts[1]) std::swap(cuts[1], cuts[2]);
    cuts[cutCount++] = 3.0;
    for (int m = 0; m + 1 < cutCount && light.transmittance > 1e-20L; ++m) {
      const double x0 = cuts[m], x1 = cuts[m + 1];
      const double s0 = field.at(x0), s1 = field.at(x1);
      const double lo = std::min(s0, s1), hi = std::max(s0, s1);
      auto first = std::upper_bound(breaks_.begin(), breaks_.end(), lo);
      auto last = std::lower_bound(breaks_.begin(), breaks_.end(), hi);
      double x = x0;
      const auto cutAt = [&](double level) {
        const double xc = std::clamp(crossing(field, x0, x1, level), x, x1);
        addPiece(field, x, xc, worldPerX, light, pieces);
        x = xc;
      };
      if (hi > lo && first < last) {
        if (s1 > s0) {
          for (auto it = first; it != last && light.transmittance > 0; ++it) cutAt(*it);
        } else {
          for (auto it = last; it != first && light.transmittance > 0;) cutAt(*--it);
        }
      }
      if (light.transmittance > 0) addPiece(field, x, x1, worldPerX, light, pieces);
    }
  }

  glm::vec4 pixel(const Ray& ray, double nearDepth, std::vector<double>& cuts,
                  std::int64_t& pieces) const {
    const Volume& v = *volume_;
    double t0 = nearDepth;
    double t1 = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      const double o = ray.origin[a];
      const double d = ray.direction[a];
      if (d != 0.0) {
        const double ta = (v.origin[a] - o) / d;
        const double tb = (hi_[a] - o) / d;
        t0 = std::max(t0, std::min(ta, tb));
        t1 = std::min(t1, std::max(ta, tb));
      } else if (!(o >= v.origin[a] && o <= hi_[a])) {
        return glm::vec4(0.0f);
      }
    }
    if (!(t0 < t1)) return glm::vec4(0.0f);
    // Every voxel-cell boundary the ray crosses inside [t0, t1].
    cuts.assign({t0, t1});
    for (int a = 0; a < 3; ++a) {
      const double d = ray.direction[a];
      if (d == 0.0) continue;
      for (int i = 1; i + 1 < v.dims[a]; ++i) {
        const double t = (v.origin[a] + i * v.spacing[a] - ray.origin[a]) / d;
        if (t > t0 && t < t1) cuts.push_back(t);
      }
    }
    std::sort(cuts.begin(), cuts.end());
    detail::RayLight light;
    for (std::size_t n = 0; n + 1 < cuts.size() && light.transmittance > 1e-20L; ++n) {
      const double tA = cuts[n], tB = cuts[n + 1];
      if (!(tB > tA)) continue;
      const glm::dvec3 middle =
          (ray.origin + 0.5 * (tA + tB) * ray.direction - v.origin) / v.spacing;
      glm::ivec3 cell;
      for (int a = 0; a < 3; ++a) {
        cell[a] = std::clamp(static_cast<int>(std::floor(middle[a])), 0, v.dims[a] - 2);
      }
      addCell(ray, cell, tA, tB, light, pieces);
    }
    return glm::vec4(static_cast<float>(light.r), static_cast<float>(light.g),
                     static_cast<float>(light.b), static_cast<float>(1.0L - light.transmittance));
  }

  std::shared_ptr<const Volume> volume_;
  detail::ReferenceTransfer transfer_;
  CollocationRule rule_;
  std::vector<double> breaks_;
  bool empty_ = false;
  glm::dvec3 hi_{0.0};
};

}  // namespace

std::unique_ptr<Renderer> makeVolumeReferenceRenderer(const SceneData& data,
                                                      const RenderOptions& options,
                                                      RunStats& setupStats) {
  (void)options;  // the reference integrates the continuous field: no sample step
  if (data.volume == nullptr) throw UsageError("the volume reference needs a volume");
  const Volume& v = *data.volume;
  if (v.dims.x < 1 || v.dims.y < 1 || v.dims.z < 1 || v.voxels.size() != v.voxelCount()) {
    throw DataError("volume: dims and voxel count disagree");
  }
  for (int a = 0; a < 3; ++a) {
    if (!(v.spacing[a] > 0.0) || !std::isfinite(v.spacing[a]) || !std::isfinite(v.origin[a])) {
      throw DataError("volume: spacing must be positive and finite, origin finite");
    }
  }
  const Stopwatch watch;
  auto renderer = std::make_unique<VolumeReferenceRenderer>(data.volume, data.transferFunction);
  setupStats.add("reference_setup", watch.seconds());
  return renderer;
}

}  // namespace vf
