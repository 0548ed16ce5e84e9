#pragma once
// The transfer function as the integrators see it: color and extinction at every breakpoint,
// linear between breakpoints, constant outside them, and the splitting of a segment at the
// breakpoints it crosses (docs/design.md "Optical model").
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "engine/integrator.h"
#include "engine/transfer_function.h"

namespace vf::detail {

struct TfSample {
  glm::dvec3 color{0.0};
  double tau = 0.0;  // extinction per world unit
};

// What integrateSplit needs of one end of a segment: the scalar, its place among the breakpoints
// and its sample, so that consecutive segments of a ray can share their common end.
struct TfPoint {
  double scalar = 0.0;
  int below = 0;      // breakpoints strictly below scalar
  int atOrBelow = 0;  // breakpoints at or below scalar
  TfSample sample;
};

class TfPieces {
 public:
  explicit TfPieces(const TransferFunction& tf);

  int count() const { return static_cast<int>(scalars_.size()); }
  double scalar(int i) const { return scalars_[i]; }
  const TfSample& at(int i) const { return samples_[i]; }
  double maxTau() const { return maxTau_; }

  // Number of breakpoints strictly below s, and at or below s.
  int countBelow(double s) const {
    int n = 0;
    for (double b : scalars_) n += b < s ? 1 : 0;
    return n;
  }
  int countAtOrBelow(double s) const {
    int n = 0;
    for (double b : scalars_) n += b <= s ? 1 : 0;
    return n;
  }
  // countBelow(s) and countAtOrBelow(s) in one pass.
  void counts(double s, int& below, int& atOrBelow) const {
    int lo = 0, hi = 0;
    if (scalars_.size() <= kPaddedCount) {
      // A fixed trip count the compiler unrolls into vector compares; NaN padding counts nowhere.
      for (std::size_t i = 0; i < kPaddedCount; ++i) {
        lo += padded_[i] < s ? 1 : 0;
        hi += padded_[i] <= s ? 1 : 0;
      }
    } else {
      for (double b : scalars_) {
        lo += b < s ? 1 : 0;
        hi += b <= s ? 1 : 0;
      }
    }
    below = lo;
    atOrBelow = hi;
  }
  // Color and extinction at s, given upper = countAtOrBelow(s).
  TfSample sample(double s, int upper) const {
    if (upper <= 0) return samples_.front();
    if (upper >= count()) return samples_.back();
    const double t = (s - table_.base[upper]) * table_.inverseWidth[upper];
    TfSample r;
    for (int c = 0; c < 3; ++c) r.color[c] = table_.low[c][upper] + t * table_.delta[c][upper];
    r.tau = table_.low[3][upper] + t * table_.delta[3][upper];
    return r;
  }
  TfSample sample(double s) const { return sample(s, countAtOrBelow(s)); }
  // Integrator::contributionBound of the piece rules: the largest extinction over [lo, hi] (at
  // the ends or a breakpoint between: it is linear in between) times max(1, the largest color
  // channel anywhere). Every rule gives alpha <= 1 - exp(-tau_max L) <= tau_max L and color <=
  // max color * alpha, and the light behind is at most the largest color; zero extinction gives
  // exact zeros (alpha and the color weights are products with the optical depths).
  double contributionBound(double lo, double hi) const {
    if (!(std::isfinite(lo) && std::isfinite(hi) && lo <= hi)) {
      return std::numeric_limits<double>::infinity();
    }
    double tau = std::max(sample(lo).tau, sample(hi).tau);
    for (int i = 0; i < count(); ++i) {
      if (scalars_[i] > lo && scalars_[i] < hi) tau = std::max(tau, samples_[i].tau);
    }
    return tau * maxColor_;
  }
  // The pieces as tables, which sample() and the batch code's lanes read alike (same operands, same
  // bits): for upper in [0, count()], the sample is
  // low + ((s - base) * inverseWidth) * delta, channel by channel, for any finite s (outside the
  // breakpoints inverseWidth and delta are 0, so the product adds an exact zero).
  struct SampleTable {
    std::vector<double> base, inverseWidth;
    std::array<std::vector<double>, 4> low, delta;  // red, green, blue, extinction
  };
  const SampleTable& sampleTable() const { return table_; }
  std::size_t bytes() const {
    std::size_t total = scalars_.size() * sizeof(double) + samples_.size() * sizeof(TfSample) +
                        (table_.base.size() + table_.inverseWidth.size()) * sizeof(double);
    for (int c = 0; c < 4; ++c) {
      total += (table_.low[c].size() + table_.delta[c].size()) * sizeof(double);
    }
    return total;
  }
  TfPoint point(double s) const {
    TfPoint p;
    p.scalar = s;
    counts(s, p.below, p.atOrBelow);
    p.sample = sample(s, p.atOrBelow);
    return p;
  }

 private:
  static constexpr std::size_t kPaddedCount = 8;
  std::vector<double> scalars_;
  // The breakpoints again, NaN beyond count(), when there are at most kPaddedCount of them.
  std::array<double, kPaddedCount> padded_{};
  std::vector<TfSample> samples_;
  double maxTau_ = 0.0;
  double maxColor_ = 1.0;  // max(1, largest |color channel|)
  SampleTable table_;
};

// Front-to-back `over` of premultiplied RGBA in double: acc is in front, piece behind.
inline void compositeUnder(glm::dvec4& acc, const glm::dvec4& piece) {
  const double transmittance = 1.0 - acc.a;
  acc += transmittance * piece;
}

// Integrates a segment (scalar linear from front to back over lengthWorld) by cutting it at every
// breakpoint strictly between the two scalars and compositing rule(front, back, pieceLength) front
// to back. On each piece color and extinction are linear in the distance, as every rule assumes.
template <class PieceRule>
glm::dvec4 integrateSplit(const TfPieces& tf, const TfPoint& front, const TfPoint& back,
                          double lengthWorld, const PieceRule& rule) {
  if (!(lengthWorld > 0.0)) return glm::dvec4(0.0);
  const double sf = front.scalar, sb = back.scalar;
  int first = 0;  // breakpoints strictly between sf and sb, in the order the ray meets them
  int last = 0;
  int step = 1;
  if (sf < sb) {
    first = front.atOrBelow;
    last = back.below;
  } else if (sb < sf) {
    first = front.below - 1;
    last = back.atOrBelow - 1;
    step = -1;
  }
  if (first == last) return rule(front.sample, back.sample, lengthWorld);

  const double invRange = 1.0 / (sb - sf);
  glm::dvec4 acc(0.0);
  TfSample previous = front.sample;
  double previousX = 0.0;
  for (int i = first; i != last; i += step) {
    const double x = (tf.scalar(i) - sf) * invRange;
    compositeUnder(acc, rule(previous, tf.at(i), (x - previousX) * lengthWorld));
    previous = tf.at(i);
    previousX = x;
  }
  compositeUnder(acc, rule(previous, back.sample, (1.0 - previousX) * lengthWorld));
  return acc;
}

template <class PieceRule>
glm::dvec4 integrateSplit(const TfPieces& tf, double sf, double sb, double lengthWorld,
                          const PieceRule& rule) {
  if (!(lengthWorld > 0.0)) return glm::dvec4(0.0);
  return integrateSplit(tf, tf.point(sf), tf.point(sb), lengthWorld, rule);
}

// Integrator::integrateBatch of the kinds built on integrateSplit: the same results, with the end
// a segment shares with the previous one (consecutive segments of a ray) evaluated once.
template <class PieceRule>
void integrateSplitBatch(const TfPieces& tf, std::span<const SegmentRequest> requests,
                         glm::vec4* results, const PieceRule& rule) {
  TfPoint back;
  bool haveBack = false;
  for (std::size_t i = 0; i < requests.size(); ++i) {
    const SegmentRequest& r = requests[i];
    const TfPoint front = haveBack && r.scalarFront == back.scalar ? back : tf.point(r.scalarFront);
    back = tf.point(r.scalarBack);
    haveBack = true;
    results[i] = glm::vec4(integrateSplit(tf, front, back, r.lengthWorld, rule));
  }
}

}  // namespace vf::detail
