// The volume reference: every pixel's ray marched in double precision, trilinear interpolation
// in double, the transfer function evaluated exactly (engine/transfer_function.h), the structured
// opacity correction alpha = 1 - (1 - a)^(dt / unit_distance) (docs/design.md "Optical model").
//
// Lattice: the bricks method's convention (passes/bricks/bricks_types.h, RayLattice): samples at
// t_k = t0 + k dt for t_k < t1, [t0, t1) the ray's interval in the volume's box clipped to
// t >= nearDepth, dt a world step divided by the ray's length per unit t; sample k stands for
// [t_k, min(t_k + dt, t1)), so the last one is corrected for its true length. The reference step
// is kRefinement times finer than the method's (the bricks step x the smallest spacing), so
// every sample of the method is also a sample of the reference. This rectangle rule converges at
// first order in dt; the tests check that halving the step halves the change (Richardson), so the
// reference's own error is about its change from twice its step, an eighth of the method's error.
//
// Defined behaviour shared with the bricks method: a volume with fewer than 2 voxels along an axis
// has zero thickness and renders transparent; a sample whose trilinear stencil meets a non-finite
// voxel is transparent; opacities are clamped to [0, 1].
#include <algorithm>
#include <cmath>
#include <limits>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/parallel_for.h>
#include <glm/geometric.hpp>

#include "engine/error.h"
#include "passes/methods.h"

namespace vf {
namespace {

// The reference samples kRefinement times more densely than the method it checks.
constexpr double kRefinement = 8.0;
constexpr double kInf = std::numeric_limits<double>::infinity();

class VolumeReferenceRenderer final : public Renderer {
 public:
  VolumeReferenceRenderer(std::shared_ptr<const Volume> volume, TransferFunction tf,
                          double stepWorld)
      : volume_(std::move(volume)), tf_(std::move(tf)), stepWorld_(stepWorld) {
    exponent_ = stepWorld_ / tf_.unitDistance();
    const glm::ivec3 d = volume_->dims;
    empty_ = d.x < 2 || d.y < 2 || d.z < 2;
    hi_ = volume_->origin + glm::dvec3(d - 1) * volume_->spacing;
  }

  Image renderFrame(const View& view, RunStats& stats) const override {
    const Stopwatch watch;
    Image image(view.widthPx(), view.heightPx());
    oneapi::tbb::enumerable_thread_specific<std::int64_t> samples(0);
    if (!empty_) {
      oneapi::tbb::parallel_for(oneapi::tbb::blocked_range<int>(0, view.heightPx()),
                                [&](const oneapi::tbb::blocked_range<int>& rows) {
                                  std::int64_t& local = samples.local();
                                  for (int y = rows.begin(); y < rows.end(); ++y) {
                                    for (int x = 0; x < view.widthPx(); ++x) {
                                      image.at(x, y) = pixel(view, x, y, local);
                                    }
                                  }
                                });
    }
    std::int64_t total = 0;
    for (std::int64_t n : samples) total += n;
    stats.count("samples", total);
    stats.add("reference", watch.seconds());
    return image;
  }

 private:
  double sample(const glm::dvec3& p) const {
    const Volume& v = *volume_;
    const glm::dvec3 u = (p - v.origin) / v.spacing;
    int i[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
      i[a] = std::clamp(static_cast<int>(std::floor(u[a])), 0, v.dims[a] - 2);
      f[a] = std::clamp(u[a] - i[a], 0.0, 1.0);
    }
    auto at = [&](int dx, int dy, int dz) {
      return static_cast<double>(v.at(i[0] + dx, i[1] + dy, i[2] + dz));
    };
    const double c00 = at(0, 0, 0) + f[0] * (at(1, 0, 0) - at(0, 0, 0));
    const double c10 = at(0, 1, 0) + f[0] * (at(1, 1, 0) - at(0, 1, 0));
    const double c01 = at(0, 0, 1) + f[0] * (at(1, 0, 1) - at(0, 0, 1));
    const double c11 = at(0, 1, 1) + f[0] * (at(1, 1, 1) - at(0, 1, 1));
    const double c0 = c00 + f[1] * (c10 - c00);
    const double c1 = c01 + f[1] * (c11 - c01);
    return c0 + f[2] * (c1 - c0);
  }

  glm::vec4 pixel(const View& view, int x, int y, std::int64_t& samples) const {
    const Ray ray = view.pixelRay(x, y);
    double t0 = view.nearDepth();
    double t1 = kInf;
    for (int a = 0; a < 3; ++a) {
      const double o = ray.origin[a];
      const double d = ray.direction[a];
      const double lo = volume_->origin[a];
      const double hi = hi_[a];
      if (d != 0.0) {
        const double ta = (lo - o) / d;
        const double tb = (hi - o) / d;
        t0 = std::max(t0, std::min(ta, tb));
        t1 = std::min(t1, std::max(ta, tb));
      } else if (!(o >= lo && o <= hi)) {
        return glm::vec4(0.0f);
      }
    }
    if (!(t0 < t1)) return glm::vec4(0.0f);
    const double dt = stepWorld_ / glm::length(ray.direction);
    const auto count = static_cast<std::int64_t>(std::ceil((t1 - t0) / dt));
    double r = 0.0, g = 0.0, b = 0.0, alphaSum = 0.0;
    std::int64_t k = 0;
    for (; k < count; ++k) {
      const double tk = t0 + static_cast<double>(k) * dt;
      const double s = sample(ray.origin + tk * ray.direction);
      if (!std::isfinite(s)) continue;
      const double a = std::clamp(tf_.opacity(s), 0.0, 1.0);
      if (!(a > 0.0)) continue;
      // The last sample stands for the rest of the interval only.
      const double fraction = k + 1 < count ? 1.0 : std::clamp((t1 - tk) / dt, 0.0, 1.0);
      const double alpha = 1.0 - std::pow(1.0 - a, exponent_ * fraction);
      const glm::dvec3 c = tf_.color(s);
      const double w = (1.0 - alphaSum) * alpha;
      r += w * c.r;
      g += w * c.g;
      b += w * c.b;
      alphaSum += w;
      if (alphaSum >= 1.0) break;
    }
    samples += k;
    return glm::vec4(static_cast<float>(r), static_cast<float>(g), static_cast<float>(b),
                     static_cast<float>(alphaSum));
  }

  std::shared_ptr<const Volume> volume_;
  TransferFunction tf_;
  double stepWorld_;
  double exponent_ = 1.0;
  bool empty_ = false;
  glm::dvec3 hi_{0.0};
};

}  // namespace

std::unique_ptr<Renderer> makeVolumeReferenceRenderer(const SceneData& data,
                                                      const RenderOptions& options,
                                                      RunStats& setupStats) {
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
  if (!(options.bricks.stepVoxels > 0.0) || !std::isfinite(options.bricks.stepVoxels)) {
    throw UsageError("reference: the step must be positive and finite");
  }
  const double minSpacing = std::min({v.spacing.x, v.spacing.y, v.spacing.z});
  const Stopwatch watch;
  auto renderer = std::make_unique<VolumeReferenceRenderer>(
      data.volume, data.transferFunction, options.bricks.stepVoxels * minSpacing / kRefinement);
  setupStats.add("reference_setup", watch.seconds());
  return renderer;
}

}  // namespace vf
