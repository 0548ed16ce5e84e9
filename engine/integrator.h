#pragma once
// Ray-segment integrators shared by every mesh method (docs/design.md "Optical model").
#include <cstring>
#include <memory>
#include <span>

#include <glm/vec4.hpp>

#include "engine/render_options.h"
#include "engine/transfer_function.h"

namespace vf {

// One segment of a batch (Integrator::integrateBatch).
struct SegmentRequest {
  double scalarFront;
  double scalarBack;
  double lengthWorld;
};

// Emission-absorption of one straight segment inside one cell, the scalar linear along it.
// Returns premultiplied RGBA (rgb = emitted intensity, a = 1 - transmittance). Implementations are
// immutable after construction and safe to call from many threads.
class Integrator {
 public:
  virtual ~Integrator() = default;
  // scalarFront at the entry, scalarBack at the exit, lengthWorld >= 0 in world units.
  virtual glm::dvec4 integrate(double scalarFront, double scalarBack, double lengthWorld) const = 0;
  // results[i] = glm::vec4(integrate(requests[i])) for every i, bit for bit. The kinds override it
  // to spare a virtual call per segment and let the CPU overlap independent segments.
  virtual void integrateBatch(std::span<const SegmentRequest> requests, glm::vec4* results) const;
  // A bound B such that every segment whose two end scalars lie in [scalarLo, scalarHi] gives,
  // over a length L, no channel above B L and absorbs no more than B L of any channel of the
  // light from behind it; B = 0 means exact zeros; infinity when the range is not finite. A
  // renderer may leave out cells whose scalars lie in such a range: over the length a ray spends
  // in them, its pixel moves by at most 2 B L in any channel.
  virtual double contributionBound(double scalarLo, double scalarHi) const = 0;
  // Bytes of the tables the integrator holds (pieces, Psi or pre-integrated tables).
  virtual std::size_t bytes() const = 0;
};

// The one factory for integrators (exact, partial, preintegrated, midpoint).
std::unique_ptr<Integrator> makeIntegrator(const TransferFunction& tf,
                                           const IntegratorOptions& options);

// Front-to-back `over` on premultiplied RGBA: dst is in front, src behind.
inline void compositeUnder(glm::vec4& accumulated, const glm::vec4& behind) {
  // glm::vec4's own operators, as one vector operation each (same per-channel arithmetic).
  using Rgba = float __attribute__((vector_size(16)));
  static_assert(sizeof(Rgba) == sizeof(glm::vec4));
  Rgba acc, piece;
  std::memcpy(&acc, &accumulated, sizeof acc);
  std::memcpy(&piece, &behind, sizeof piece);
  const float transmittance = 1.0f - accumulated.a;
  acc += transmittance * piece;
  std::memcpy(static_cast<void*>(&accumulated), &acc, sizeof acc);
}

}  // namespace vf
