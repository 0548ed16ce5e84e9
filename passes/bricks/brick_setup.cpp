// Brick setup (docs/design.md "The flow graphs", volume frame, step 1): once per volume, view
// independent. Cuts the voxel lattice into bricks by count, copies each brick's voxels with a
// one-voxel halo, records each brick's value range, and builds the float transfer function.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "engine/error.h"
#include "passes/bricks/bricks_types.h"

namespace vf::detail {
namespace {

void validateGeometry(const Volume& volume) {
  const glm::ivec3 d = volume.dims;
  if (d.x < 1 || d.y < 1 || d.z < 1) {
    throw DataError("volume: dims " + std::to_string(d.x) + "x" + std::to_string(d.y) + "x" +
                    std::to_string(d.z) + " must be at least 1 along every axis");
  }
  for (int a = 0; a < 3; ++a) {
    if (!(volume.spacing[a] > 0.0) || !std::isfinite(volume.spacing[a])) {
      throw DataError("volume: spacing must be positive and finite along every axis");
    }
    if (!std::isfinite(volume.origin[a])) throw DataError("volume: origin must be finite");
  }
}

void validateVoxelCount(const Volume& volume) {
  if (volume.voxels.size() != volume.voxelCount()) {
    throw DataError("volume: holds " + std::to_string(volume.voxels.size()) +
                    " voxels, its dims need " + std::to_string(volume.voxelCount()));
  }
}

}  // namespace

BrickGrid layoutBricks(const Volume& volume, glm::ivec3 counts, bool halo) {
  validateGeometry(volume);
  if (counts.x < 1 || counts.y < 1 || counts.z < 1) {
    throw UsageError("bricks: the brick count must be at least 1 along every axis");
  }
  BrickGrid grid;
  grid.dims = volume.dims;
  grid.origin = volume.origin;
  grid.spacing = volume.spacing;
  grid.halo = halo;
  grid.emptyBox = volume.dims.x < 2 || volume.dims.y < 2 || volume.dims.z < 2;
  for (int a = 0; a < 3; ++a) {
    const int cells = volume.dims[a] - 1;
    grid.counts[a] = grid.emptyBox ? 1 : std::min(counts[a], cells);
    auto& cuts = grid.cuts[static_cast<std::size_t>(a)];
    auto& planes = grid.planes[static_cast<std::size_t>(a)];
    for (int i = 0; i <= grid.counts[a]; ++i) {
      // Integer cuts: every brick gets floor or ceil of cells / count cells, none is empty.
      const int cut = static_cast<int>(static_cast<long long>(i) * cells / grid.counts[a]);
      cuts.push_back(cut);
      planes.push_back(volume.origin[a] + cut * volume.spacing[a]);
    }
  }

  const int total = grid.counts.x * grid.counts.y * grid.counts.z;
  grid.bricks.resize(static_cast<std::size_t>(total));
  for (int cz = 0; cz < grid.counts.z; ++cz) {
    for (int cy = 0; cy < grid.counts.y; ++cy) {
      for (int cx = 0; cx < grid.counts.x; ++cx) {
        const glm::ivec3 c(cx, cy, cz);
        Brick& b = grid.bricks[static_cast<std::size_t>(grid.index(c))];
        b.cell = c;
        for (int a = 0; a < 3; ++a) {
          const auto& cuts = grid.cuts[static_cast<std::size_t>(a)];
          b.lo[a] = cuts[static_cast<std::size_t>(c[a])];
          b.hi[a] = cuts[static_cast<std::size_t>(c[a]) + 1];
          const int last = volume.dims[a] - 1;
          int first = b.lo[a];
          int end = b.hi[a];  // inclusive
          if (halo) {
            first -= 1;
            end += 1;
          } else if (c[a] + 1 < grid.counts[a]) {
            end -= 1;  // the plane voxels belong to the next brick
          }
          first = std::clamp(first, 0, last);
          end = std::clamp(end, first, last);
          b.dataLo[a] = first;
          b.dataDims[a] = end - first + 1;
        }
      }
    }
  }
  return grid;
}

void fillBricks(BrickGrid& grid, const Volume& part, glm::ivec3 partLo,
                const std::vector<char>* wanted) {
  validateVoxelCount(part);
  if (grid.emptyBox) return;
  for (std::size_t index = 0; index < grid.bricks.size(); ++index) {
    if (wanted != nullptr && !(*wanted)[index]) continue;
    Brick& b = grid.bricks[index];
    const glm::ivec3 from = b.dataLo - partLo;
    for (int a = 0; a < 3; ++a) {
      if (from[a] < 0 || from[a] + b.dataDims[a] > part.dims[a]) {
        throw std::logic_error("bricks: a volume part lacks voxels of a brick it should fill");
      }
    }
    b.voxels.resize(static_cast<std::size_t>(b.dataDims.x) * b.dataDims.y * b.dataDims.z);
    float lo = std::numeric_limits<float>::infinity();
    float hi = -std::numeric_limits<float>::infinity();
    std::size_t out = 0;
    for (int k = 0; k < b.dataDims.z; ++k) {
      for (int j = 0; j < b.dataDims.y; ++j) {
        for (int i = 0; i < b.dataDims.x; ++i) {
          const float v = part.at(from.x + i, from.y + j, from.z + k);
          b.voxels[out++] = v;
          if (std::isfinite(v)) {
            lo = std::min(lo, v);
            hi = std::max(hi, v);
          }
        }
      }
    }
    if (lo <= hi) {
      // A trilinear value is a convex combination of voxels but is rounded in float; widen
      // by a relative 1e-5 (many ulps) so that skipping a brick can never drop a sample.
      const float pad = 1e-5f * std::max({std::fabs(lo), std::fabs(hi), 1e-30f});
      b.minValue = lo - pad;
      b.maxValue = hi + pad;
    }
  }
}

BrickGrid buildBricks(const Volume& volume, glm::ivec3 counts, bool halo) {
  validateGeometry(volume);
  validateVoxelCount(volume);
  BrickGrid grid = layoutBricks(volume, counts, halo);
  fillBricks(grid, volume, glm::ivec3(0), nullptr);
  return grid;
}

FloatTransfer::FloatTransfer(const TransferFunction& tf) {
  const std::vector<double>& points = tf.breakpoints();
  auto rgbaAt = [&](double s) {
    const glm::dvec3 c = tf.color(s);
    return glm::dvec4(c.r, c.g, c.b, tf.opacity(s));
  };
  lo = static_cast<float>(points.front());
  hi = static_cast<float>(points.back());
  segments = std::max(1, static_cast<int>(points.size()) - 1);
  const std::size_t padded = static_cast<std::size_t>(std::max(segments + 1, kPermuteSegments + 1));
  starts.assign(padded, std::numeric_limits<float>::infinity());
  for (auto* v : {&baseR, &baseG, &baseB, &baseA, &slopeR, &slopeG, &slopeB, &slopeA}) {
    v->assign(padded, 0.0f);
  }
  for (int i = 0; i < segments; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    // One breakpoint: a single constant segment.
    const double a = points[std::min(k, points.size() - 1)];
    const double b = points[std::min(k + 1, points.size() - 1)];
    const glm::dvec4 va = rgbaAt(a);
    const glm::dvec4 slope = b > a ? (rgbaAt(b) - va) / (b - a) : glm::dvec4(0.0);
    starts[k] = static_cast<float>(a);
    baseR[k] = static_cast<float>(va.r);
    baseG[k] = static_cast<float>(va.g);
    baseB[k] = static_cast<float>(va.b);
    baseA[k] = static_cast<float>(va.a);
    slopeR[k] = static_cast<float>(slope.r);
    slopeG[k] = static_cast<float>(slope.g);
    slopeB[k] = static_cast<float>(slope.b);
    slopeA[k] = static_cast<float>(slope.a);
  }
  starts[static_cast<std::size_t>(segments)] = hi;
  // Four bins per segment on average keep the search to one or two steps for evenly spread
  // nodes; the search corrects any bin, so the table only affects speed.
  binCount = std::clamp(4 * segments, 16, 4096);
  const double width = points.back() - points.front();
  binScale = width > 0.0 ? static_cast<float>(binCount / width) : 0.0f;
  bins.resize(static_cast<std::size_t>(binCount));
  int seg = 0;
  for (int k = 0; k < binCount; ++k) {
    const double start = points.front() + width * k / binCount;
    while (seg + 1 < segments && points[static_cast<std::size_t>(seg) + 1] <= start) ++seg;
    bins[static_cast<std::size_t>(k)] = seg;
  }
}

BricksSetup makeBricksSetup(const Volume& volume, const TransferFunction& tf,
                            const BrickOptions& options) {
  return makeBricksSetup(
      buildBricks(volume, glm::ivec3(options.bricksX, options.bricksY, options.bricksZ),
                  options.halo),
      tf, options);
}

BricksSetup makeBricksSetup(BrickGrid grid, const TransferFunction& tf,
                            const BrickOptions& options) {
  BricksSetup setup;
  setup.grid = std::move(grid);
  setup.transfer = FloatTransfer(tf);
  const glm::dvec3 spacing = setup.grid.spacing;
  const double minSpacing = std::min({spacing.x, spacing.y, spacing.z});
  if (!(options.stepVoxels > 0.0) || !std::isfinite(options.stepVoxels)) {
    throw UsageError("bricks: the step must be positive and finite");
  }
  setup.stepWorld = options.stepVoxels * minSpacing;
  setup.opacityExponent = static_cast<float>(setup.stepWorld / tf.unitDistance());
  setup.empty.resize(setup.grid.bricks.size(), 0);
  for (std::size_t i = 0; i < setup.grid.bricks.size(); ++i) {
    const Brick& b = setup.grid.bricks[i];
    setup.empty[i] = setup.grid.emptyBox || b.minValue > b.maxValue ||
                     tf.maxOpacity(b.minValue, b.maxValue) <= 0.0;
  }
  return setup;
}

std::size_t bricksSetupBytes(const BricksSetup& setup) {
  const FloatTransfer& t = setup.transfer;
  std::size_t bytes = setup.empty.size() + setup.grid.bricks.size() * sizeof(Brick) +
                      t.bins.size() * sizeof(int) + t.starts.size() * sizeof(float);
  for (const auto* table :
       {&t.baseR, &t.baseG, &t.baseB, &t.baseA, &t.slopeR, &t.slopeG, &t.slopeB, &t.slopeA}) {
    bytes += table->size() * sizeof(float);
  }
  for (const Brick& brick : setup.grid.bricks) bytes += brick.voxels.size() * sizeof(float);
  return bytes;
}

}  // namespace vf::detail
