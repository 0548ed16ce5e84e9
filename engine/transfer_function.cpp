#include "engine/transfer_function.h"

#include <algorithm>
#include <cmath>

#include "engine/error.h"

namespace vf {
namespace {

template <class Node, class Value, class Get>
Value evaluate(const std::vector<Node>& nodes, double s, Get get) {
  if (s <= nodes.front().scalar) return get(nodes.front());
  if (s >= nodes.back().scalar) return get(nodes.back());
  const auto upper = std::upper_bound(nodes.begin(), nodes.end(), s,
                                      [](double v, const Node& n) { return v < n.scalar; });
  const Node& b = *upper;
  const Node& a = *(upper - 1);
  const double t = (s - a.scalar) / (b.scalar - a.scalar);
  return get(a) + t * (get(b) - get(a));
}

}  // namespace

TransferFunction::TransferFunction(std::vector<ColorNode> color, std::vector<OpacityNode> opacity,
                                   double unitDistance, const std::string& sourceName)
    : color_(std::move(color)), opacity_(std::move(opacity)), unitDistance_(unitDistance) {
  const std::string key = "transfer_function";
  if (color_.empty()) throwAtKey(sourceName, key + ".color", "needs at least one node");
  if (opacity_.empty()) throwAtKey(sourceName, key + ".opacity", "needs at least one node");
  for (std::size_t i = 0; i < color_.size(); ++i) {
    const auto& n = color_[i];
    const std::string k = key + ".color[" + std::to_string(i) + "]";
    if (!std::isfinite(n.scalar) || !std::isfinite(n.rgb.r) || !std::isfinite(n.rgb.g) ||
        !std::isfinite(n.rgb.b)) {
      throwAtKey(sourceName, k, "values must be finite");
    }
    if (n.rgb.r < 0 || n.rgb.g < 0 || n.rgb.b < 0) throwAtKey(sourceName, k, "negative color");
    if (i > 0 && !(color_[i - 1].scalar < n.scalar)) {
      throwAtKey(sourceName, k, "scalars must be strictly increasing");
    }
  }
  for (std::size_t i = 0; i < opacity_.size(); ++i) {
    const auto& n = opacity_[i];
    const std::string k = key + ".opacity[" + std::to_string(i) + "]";
    if (!std::isfinite(n.scalar) || !std::isfinite(n.opacity)) {
      throwAtKey(sourceName, k, "values must be finite");
    }
    if (n.opacity < 0) throwAtKey(sourceName, k, "negative opacity");
    if (i > 0 && !(opacity_[i - 1].scalar < n.scalar)) {
      throwAtKey(sourceName, k, "scalars must be strictly increasing");
    }
  }
  if (!(unitDistance_ > 0.0) || !std::isfinite(unitDistance_)) {
    throwAtKey(sourceName, key + ".unit_distance", "must be positive and finite");
  }
  for (const auto& n : color_) breakpoints_.push_back(n.scalar);
  for (const auto& n : opacity_) breakpoints_.push_back(n.scalar);
  std::sort(breakpoints_.begin(), breakpoints_.end());
  breakpoints_.erase(std::unique(breakpoints_.begin(), breakpoints_.end()), breakpoints_.end());
}

glm::dvec3 TransferFunction::color(double scalar) const {
  return evaluate<ColorNode, glm::dvec3>(color_, scalar, [](const ColorNode& n) { return n.rgb; });
}

double TransferFunction::opacity(double scalar) const {
  return evaluate<OpacityNode, double>(opacity_, scalar,
                                       [](const OpacityNode& n) { return n.opacity; });
}

double TransferFunction::maxOpacity(double lo, double hi) const {
  if (lo > hi) std::swap(lo, hi);
  double best = std::max(opacity(lo), opacity(hi));
  for (const auto& n : opacity_) {
    if (n.scalar > lo && n.scalar < hi) best = std::max(best, n.opacity);
  }
  return best;
}

TransferFunction TransferFunction::makeDefault(double lo, double hi, double unitDistance) {
  if (!(hi > lo)) hi = lo + 1.0;
  const double mid = 0.5 * (lo + hi);
  // A cool-to-warm diverging map with an opacity ramp: low values faint, high values dense.
  std::vector<ColorNode> color = {
      {lo, {0.23, 0.30, 0.75}}, {mid, {0.87, 0.87, 0.87}}, {hi, {0.71, 0.02, 0.15}}};
  std::vector<OpacityNode> opacity = {{lo, 0.05}, {mid, 0.4}, {hi, 1.0}};
  return TransferFunction(std::move(color), std::move(opacity), unitDistance, "<default>");
}

}  // namespace vf
