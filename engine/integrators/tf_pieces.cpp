#include "engine/integrators/tf_pieces.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vf::detail {

TfPieces::TfPieces(const TransferFunction& tf) : scalars_(tf.breakpoints()) {
  samples_.reserve(scalars_.size());
  for (double s : scalars_) {
    samples_.push_back({tf.color(s), tf.extinction(s)});
    maxTau_ = std::max(maxTau_, samples_.back().tau);
    for (int c = 0; c < 3; ++c)
      maxColor_ = std::max(maxColor_, std::fabs(samples_.back().color[c]));
  }
  if (scalars_.empty()) {
    // A default-constructed transfer function has no nodes: everything is transparent.
    scalars_.push_back(0.0);
    samples_.push_back({});
  }
  padded_.fill(std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < scalars_.size() && i < kPaddedCount; ++i) padded_[i] = scalars_[i];
  const std::size_t n = scalars_.size();
  table_.base.assign(n + 1, 0.0);
  table_.inverseWidth.assign(n + 1, 0.0);
  for (auto& v : table_.low) v.assign(n + 1, 0.0);
  for (auto& v : table_.delta) v.assign(n + 1, 0.0);
  for (std::size_t upper = 0; upper <= n; ++upper) {
    // Interior pieces store their start, 1 / width (a product instead of a division per sample)
    // and the end-to-end change; the two constant ends store zeros for both.
    const TfSample& lo = samples_[upper == 0 ? 0 : upper - 1];
    const TfSample& hi = upper == 0 || upper == n ? lo : samples_[upper];
    const bool interior = upper > 0 && upper < n;
    table_.base[upper] = interior ? scalars_[upper - 1] : 0.0;
    table_.inverseWidth[upper] = interior ? 1.0 / (scalars_[upper] - scalars_[upper - 1]) : 0.0;
    for (int c = 0; c < 3; ++c) {
      table_.low[c][upper] = lo.color[c];
      table_.delta[c][upper] = hi.color[c] - lo.color[c];
    }
    table_.low[3][upper] = lo.tau;
    table_.delta[3][upper] = hi.tau - lo.tau;
  }
}

}  // namespace vf::detail
