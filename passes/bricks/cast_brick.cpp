// Brick casting (volume frame, step 3): each brick ray casts the pixels of its screen footprint
// into its own premultiplied RGBA sub-image, front to back, parallel over bands of footprint rows.
//
// Every ray has one sample lattice fixed by its entry into the whole volume (RayLattice), and a
// brick takes the samples whose t falls in its half-open interval [tEnter, tExit); both ends go
// through the same monotone map t -> first k at or after t, so the bricks of a ray split its
// samples into consecutive runs, each sample in exactly one brick. Sample positions are evaluated
// as uBase + k * du in float by every brick alike, and the halo holds every voxel a sample can
// read, so a bricked render takes bit-identical samples to the one-brick render; only the order
// of the over operations differs.
#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "engine/error.h"
#include "engine/flow_graph.h"
#include "engine/threads.h"
#include "passes/bricks/bricks_types.h"

namespace vf::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The ray's t interval inside the slab between planes lo and hi of one axis: half-open in the
// direction of travel. A ray parallel to the axis is inside for all t when lo <= o < hi, or
// o == hi for the last slab (closedHigh), so parallel rays on a shared plane belong to one brick.
inline void slab(double o, double d, double lo, double hi, bool closedHigh, double& enter,
                 double& exit) {
  if (d > 0.0) {
    enter = std::max(enter, (lo - o) / d);
    exit = std::min(exit, (hi - o) / d);
  } else if (d < 0.0) {
    enter = std::max(enter, (hi - o) / d);
    exit = std::min(exit, (lo - o) / d);
  } else if (!(o >= lo && (o < hi || (closedHigh && o <= hi)))) {
    exit = -kInf;
  }
}

// First lattice index k with t0 + k dt >= t (0 for t <= t0). Monotone in t, which is what keeps
// the samples of consecutive bricks disjoint and complete.
inline std::int64_t firstSampleAtOrAfter(const RayLattice& r, double t) {
  if (!(t > r.t0)) return 0;
  return static_cast<std::int64_t>(std::ceil((t - r.t0) / r.dt));
}

}  // namespace

bool rayLattice(const BrickGrid& grid, const View& view, double stepWorld, int column, int row,
                RayLattice& out) {
  if (grid.emptyBox) return false;
  out.ray = view.pixelRay(column, row);
  double enter = view.nearDepth();
  double exit = kInf;
  for (int a = 0; a < 3; ++a) {
    const auto& planes = grid.planes[static_cast<std::size_t>(a)];
    slab(out.ray.origin[a], out.ray.direction[a], planes.front(), planes.back(), true, enter, exit);
  }
  if (!(enter < exit)) return false;
  out.t0 = enter;
  out.t1 = exit;
  out.dt = stepWorld / glm::length(out.ray.direction);
  out.count = firstSampleAtOrAfter(out, exit);
  // t1 > t0 gives count >= 1; the fraction is in (0, 1] up to rounding, clamped to it.
  const double last = (exit - (enter + static_cast<double>(out.count - 1) * out.dt)) / out.dt;
  out.lastFraction = static_cast<float>(std::clamp(last, 0.0, 1.0));
  const glm::dvec3 start = out.ray.origin + enter * out.ray.direction;
  out.uBase = glm::vec3((start - grid.origin) / grid.spacing);
  out.du = glm::vec3(out.dt * out.ray.direction / grid.spacing);
  return true;
}

void brickSampleRange(const BrickGrid& grid, const Brick& brick, const View& view,
                      const RayLattice& lattice, std::int64_t& kBegin, std::int64_t& kEnd) {
  double enter = view.nearDepth();
  double exit = kInf;
  for (int a = 0; a < 3; ++a) {
    const auto& planes = grid.planes[static_cast<std::size_t>(a)];
    const std::size_t c = static_cast<std::size_t>(brick.cell[a]);
    slab(lattice.ray.origin[a], lattice.ray.direction[a], planes[c], planes[c + 1],
         brick.cell[a] + 1 == grid.counts[a], enter, exit);
  }
  if (!(enter < exit)) {
    kBegin = kEnd = 0;
    return;
  }
  kBegin = firstSampleAtOrAfter(lattice, enter);
  kEnd = firstSampleAtOrAfter(lattice, exit);
}

PixelRect brickFootprint(const BrickGrid& grid, const Brick& brick, const View& view) {
  const PixelRect whole{0, 0, view.widthPx(), view.heightPx()};
  glm::dvec3 lo, hi;
  for (int a = 0; a < 3; ++a) {
    const auto& planes = grid.planes[static_cast<std::size_t>(a)];
    lo[a] = planes[static_cast<std::size_t>(brick.cell[a])];
    hi[a] = planes[static_cast<std::size_t>(brick.cell[a]) + 1];
  }
  // Perspective: clip the box to depth >= clip and project what remains. Samples exist only at
  // depth >= nearDepth, and a ray inside the image meets the box only at depth >= dist / sqrt(1 +
  // M^2) (dist: eye to box; M: the image corner's lateral slope), so half of that clips nothing
  // that the image can see. An eye in (or on) the box sees it everywhere.
  double clip = -kInf;
  if (!view.parallel()) {
    const glm::dvec3 e = view.eye();
    const double dist = glm::length(glm::max(glm::max(lo - e, e - hi), glm::dvec3(0.0)));
    const double slope = glm::length(view.rayAt(0.0, 0.0).direction - view.forward());
    clip = std::max(view.nearDepth(), 0.5 * dist / std::sqrt(1.0 + slope * slope));
    if (!(clip > 1e-12 * glm::length(hi - lo))) return whole;
  }
  double xMin = kInf, yMin = kInf, xMax = -kInf, yMax = -kInf;
  auto include = [&](const glm::dvec3& p) {
    const glm::dvec2 s = view.project(p);
    xMin = std::min(xMin, s.x);
    xMax = std::max(xMax, s.x);
    yMin = std::min(yMin, s.y);
    yMax = std::max(yMax, s.y);
  };
  auto corner = [&](int c) {
    return glm::dvec3((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
  };
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 p = corner(c);
    const double dp = view.depth(p);
    if (dp >= clip) include(p);
    // Where the box's edges from this corner cross the clip plane (the clipped polytope's other
    // vertices); each edge once, from its lower corner.
    for (int a = 0; a < 3; ++a) {
      if (c & (1 << a)) continue;
      const glm::dvec3 q = corner(c | (1 << a));
      const double dq = view.depth(q);
      if ((dp < clip) != (dq < clip)) include(p + (clip - dp) / (dq - dp) * (q - p));
    }
  }
  if (!(xMin <= xMax)) return PixelRect{};  // all of it nearer than the clip depth
  // Pixel i's centre is i + 0.5; one pixel of margin absorbs rounding in the projection.
  auto lowPx = [](double v, int limit) {
    return static_cast<int>(std::clamp(std::floor(v - 0.5) - 1.0, 0.0, double(limit)));
  };
  auto highPx = [](double v, int limit) {
    return static_cast<int>(std::clamp(std::ceil(v - 0.5) + 2.0, 0.0, double(limit)));
  };
  PixelRect r{lowPx(xMin, whole.x1), lowPx(yMin, whole.y1), highPx(xMax, whole.x1),
              highPx(yMax, whole.y1)};
  if (r.empty()) return PixelRect{};
  return r;
}

float correctedAlpha(float a, float e) {
  if (!(a < 1.0f)) return 1.0f;
  // log2(1 - a) = n + (2 / ln 2) atanh(z), z = (m - 1) / (m + 1), 1 - a = m 2^n, m in [0.75, 1.5).
  float z;
  int n = 0;
  if (a <= 0.25f) {
    z = -a / (2.0f - a);  // m - 1 = -a exactly
  } else {
    const float x = 1.0f - a;
    int exponent = 0;
    float m = 2.0f * std::frexp(x, &exponent);  // in [1, 2)
    n = exponent - 1;
    if (m > 1.5f) {
      m *= 0.5f;
      n += 1;
    }
    z = (m - 1.0f) / (m + 1.0f);
  }
  // |z| <= 0.2: the series to z^9 leaves a relative error below 1e-8.
  const float z2 = z * z;
  const float series =
      1.0f + z2 * (1.0f / 3.0f + z2 * (1.0f / 5.0f + z2 * (1.0f / 7.0f + z2 * (1.0f / 9.0f))));
  constexpr float kTwoOverLn2 = 2.8853900817779268f;
  const float y = e * (static_cast<float>(n) + kTwoOverLn2 * z * series);
  if (y < -126.0f) return 1.0f;
  // 1 - 2^y = -(2^f 2^j - 1), j = round(y), f in [-0.5, 0.5]; expm1 of f ln 2 to x^7 (< 1e-8).
  const float j = std::nearbyint(y);
  constexpr float kLn2 = 0.69314718055994531f;
  const float x = (y - j) * kLn2;
  const float q =
      x * (1.0f + x * (0.5f + x * (1.0f / 6.0f +
                                   x * (1.0f / 24.0f +
                                        x * (1.0f / 120.0f + x * (1.0f / 720.0f + x / 5040.0f))))));
  if (j == 0.0f) return -q;
  return 1.0f - std::ldexp(1.0f + q, static_cast<int>(j));
}

void marchPacketPortable(const BrickSampler& sampler, const FloatTransfer& tf, float exponent,
                         RayPacket& p) {
  const bool unit = exponent == 1.0f;
  p.taken = 0;
  for (int lane = 0; lane < kPacketRays; ++lane) {
    // Accumulated in double, as in the vector kernel.
    double cr = 0.0, cg = 0.0, cb = 0.0, ca = 0.0;
    std::int32_t k = p.kBegin[lane];
    for (; k < p.kEnd[lane]; ++k) {
      const float kf = static_cast<float>(k);
      const float s = sampler.sample(p.ubx[lane] + kf * p.dux[lane], p.uby[lane] + kf * p.duy[lane],
                                     p.ubz[lane] + kf * p.duz[lane]);
      // A sample whose stencil meets a NaN or infinite voxel is transparent (the defined meaning
      // of non-finite data).
      if (!(std::fabs(s) <= std::numeric_limits<float>::max())) continue;
      const glm::vec4 v = tf.rgba(s);
      if (!(v.a > 0.0f)) continue;
      const bool last = k == p.kLast[lane];
      const float alpha =
          unit && !last ? v.a : correctedAlpha(v.a, last ? p.lastExponent[lane] : exponent);
      const double w = (1.0 - ca) * alpha;
      cr += w * v.r;
      cg += w * v.g;
      cb += w * v.b;
      ca += w;
      // Nothing more shows through: every later term would be multiplied by 0.
      if (!(ca < 1.0)) {
        ++k;
        break;
      }
    }
    p.taken += k - p.kBegin[lane];
    p.r[lane] = static_cast<float>(cr);
    p.g[lane] = static_cast<float>(cg);
    p.b[lane] = static_cast<float>(cb);
    p.a[lane] = static_cast<float>(ca);
  }
}

bool cpuHasAvx2Fma() {
#if defined(__x86_64__) && defined(__GNUC__)
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

std::int64_t castBrickRows(const BricksSetup& setup, const View& view, SubImage& sub, int y0,
                           int y1) {
  const Brick& brick = setup.grid.bricks[static_cast<std::size_t>(sub.brick)];
  const BrickSampler sampler(brick);
  const bool vector = setup.vectorKernel && cpuHasAvx2Fma();
  std::int64_t samples = 0;
  RayLattice lattice;
  RayPacket packet;
  for (int y = y0; y < y1; ++y) {
    glm::vec4* out = sub.row(y);
    for (int x0 = sub.rect.x0; x0 < sub.rect.x1; x0 += kPacketRays) {
      bool any = false;
      for (int lane = 0; lane < kPacketRays; ++lane) {
        const int x = x0 + lane;
        packet.kBegin[lane] = packet.kEnd[lane] = 0;
        packet.kLast[lane] = -1;
        if (x >= sub.rect.x1) continue;
        if (!rayLattice(setup.grid, view, setup.stepWorld, x, y, lattice)) continue;
        std::int64_t kBegin = 0, kEnd = 0;
        brickSampleRange(setup.grid, brick, view, lattice, kBegin, kEnd);
        if (kBegin >= kEnd) continue;
        if (lattice.count > std::numeric_limits<std::int32_t>::max()) {
          throw UsageError("bricks: more than 2^31 samples along one ray; increase the step");
        }
        any = true;
        packet.kBegin[lane] = static_cast<std::int32_t>(kBegin);
        packet.kEnd[lane] = static_cast<std::int32_t>(kEnd);
        packet.kLast[lane] = static_cast<std::int32_t>(lattice.count - 1);
        packet.lastExponent[lane] = setup.opacityExponent * lattice.lastFraction;
        packet.ubx[lane] = lattice.uBase.x;
        packet.uby[lane] = lattice.uBase.y;
        packet.ubz[lane] = lattice.uBase.z;
        packet.dux[lane] = lattice.du.x;
        packet.duy[lane] = lattice.du.y;
        packet.duz[lane] = lattice.du.z;
      }
      const int lanes = std::min(kPacketRays, sub.rect.x1 - x0);
      if (!any) {
        std::fill_n(out + (x0 - sub.rect.x0), lanes, glm::vec4(0.0f));
        continue;
      }
      if (vector) {
        marchPacketAvx2(sampler, setup.transfer, setup.opacityExponent, packet);
      } else {
        marchPacketPortable(sampler, setup.transfer, setup.opacityExponent, packet);
      }
      samples += packet.taken;
      for (int lane = 0; lane < lanes; ++lane) {
        out[x0 - sub.rect.x0 + lane] =
            glm::vec4(packet.r[lane], packet.g[lane], packet.b[lane], packet.a[lane]);
      }
    }
  }
  return samples;
}

std::vector<SubImage> allocateSubImages(const BricksSetup& setup, const View& view,
                                        const std::vector<int>& order, bool skipEmpty,
                                        RunStats& stats, const std::vector<PixelRect>* clips) {
  std::vector<SubImage> subs;
  std::int64_t skipped = 0;
  for (int b : order) {
    if (setup.grid.emptyBox || (skipEmpty && setup.empty[static_cast<std::size_t>(b)])) {
      ++skipped;
      continue;
    }
    const PixelRect footprint =
        brickFootprint(setup.grid, setup.grid.bricks[static_cast<std::size_t>(b)], view);
    if (footprint.empty()) continue;
    auto add = [&](const PixelRect& rect) {
      SubImage sub;
      sub.brick = b;
      sub.rect = rect;
      // Uninitialized on purpose: the casting pass writes every pixel of the footprint.
      sub.pixels.reset(new glm::vec4[static_cast<std::size_t>(rect.width()) * rect.height()]);
      subs.push_back(std::move(sub));
    };
    if (clips == nullptr) {
      add(footprint);
      continue;
    }
    for (const PixelRect& c : *clips) {
      const PixelRect r{std::max(c.x0, footprint.x0), std::max(c.y0, footprint.y0),
                        std::min(c.x1, footprint.x1), std::min(c.y1, footprint.y1)};
      if (!r.empty()) add(r);
    }
  }
  stats.count("bricks_cast", static_cast<std::int64_t>(subs.size()));
  stats.count("bricks_skipped", skipped);
  return subs;
}

std::vector<SubImage> castBricks(const BricksSetup& setup, const View& view,
                                 const std::vector<int>& order, bool skipEmpty, RunStats& stats,
                                 const std::vector<PixelRect>* clips) {
  std::vector<SubImage> subs = allocateSubImages(setup, view, order, skipEmpty, stats, clips);
  // Messages are bands of footprint rows, so that even one brick keeps every thread busy.
  constexpr int kBandRows = 4;
  struct Band {
    SubImage* sub;
    int y0, y1;
  };
  std::vector<Band> bands;
  for (SubImage& sub : subs) {
    for (int y = sub.rect.y0; y < sub.rect.y1; y += kBandRows) {
      bands.push_back({&sub, y, std::min(y + kBandRows, sub.rect.y1)});
    }
  }
  PerThread<std::int64_t> samples;
  FlowGraph graph;
  auto pending = graph.source(bands.size(), [&](std::size_t i) { return bands[i]; });
  graph.sink(pending, "brick_casting", FlowGraph::kUnlimited, [&](Band& band) {
    samples.local() += castBrickRows(setup, view, *band.sub, band.y0, band.y1);
  });
  graph.run(&stats);

  std::int64_t total = 0;
  samples.forEach([&](std::int64_t n) { total += n; });
  stats.count("samples", total);
  return subs;
}

}  // namespace vf::detail
