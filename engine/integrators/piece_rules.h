#pragma once
// How one piece (color and extinction linear along it) is integrated by each integrator kind.
#include <cmath>

#include <glm/vec4.hpp>

#include "engine/integrators/psi.h"
#include "engine/integrators/tf_pieces.h"

namespace vf::detail {

// The exact emission-absorption integral of a piece: with E(t) the transmittance from the front,
// int C tau E dt = C_f (1 - Psi) + C_b (Psi - zeta) because tau E = -E' (integration by parts).
struct ExactPieceRule {
  glm::dvec4 operator()(const TfSample& f, const TfSample& b, double length) const {
    const PsiTerms p = psiTerms(f.tau * length, b.tau * length);
    return {f.color * p.oneMinusPsi + b.color * p.psiMinusZeta, p.alpha};
  }
};

// Color and extinction held at their values at the piece's midpoint. Since extinction is linear
// on the piece its midpoint value is its mean, so alpha is exact; only the color weights differ.
struct MidpointPieceRule {
  glm::dvec4 operator()(const TfSample& f, const TfSample& b, double length) const {
    const double alpha = -std::expm1(-0.5 * (f.tau + b.tau) * length);
    return {0.5 * (f.color + b.color) * alpha, alpha};
  }
};

// A constant piece (scalar outside the transfer function's range).
inline glm::dvec4 constantPiece(const TfSample& s, double length) {
  const double alpha = -std::expm1(-s.tau * length);
  return {s.color * alpha, alpha};
}

}  // namespace vf::detail
