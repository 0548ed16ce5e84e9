#include "engine/integrators/tf_pieces.h"

#include <algorithm>
#include <limits>

namespace vf::detail {

TfPieces::TfPieces(const TransferFunction& tf) : scalars_(tf.breakpoints()) {
  samples_.reserve(scalars_.size());
  for (double s : scalars_) {
    samples_.push_back({tf.color(s), tf.extinction(s)});
    maxTau_ = std::max(maxTau_, samples_.back().tau);
  }
  if (scalars_.empty()) {
    // A default-constructed transfer function has no nodes: everything is transparent.
    scalars_.push_back(0.0);
    samples_.push_back({});
  }
  padded_.fill(std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < scalars_.size() && i < kPaddedCount; ++i) padded_[i] = scalars_[i];
  inverseWidths_.assign(scalars_.size(), 0.0);
  for (std::size_t i = 1; i < scalars_.size(); ++i) {
    inverseWidths_[i] = 1.0 / (scalars_[i] - scalars_[i - 1]);
  }
}

}  // namespace vf::detail
