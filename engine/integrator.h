#pragma once
// Ray-segment integrators shared by every mesh method (DESIGN.md "Optical model").
#include <memory>

#include <glm/vec4.hpp>

#include "engine/render_options.h"
#include "engine/transfer_function.h"

namespace vf {

// Emission-absorption of one straight segment inside one cell, the scalar linear along it.
// Returns premultiplied RGBA (rgb = emitted intensity, a = 1 - transmittance). Implementations are
// immutable after construction and safe to call from many threads.
class Integrator {
 public:
  virtual ~Integrator() = default;
  // scalarFront at the entry, scalarBack at the exit, lengthWorld >= 0 in world units.
  virtual glm::dvec4 integrate(double scalarFront, double scalarBack, double lengthWorld) const = 0;
};

// The one factory for integrators (exact, partial, preintegrated, midpoint).
std::unique_ptr<Integrator> makeIntegrator(const TransferFunction& tf,
                                           const IntegratorOptions& options);

// Front-to-back `over` on premultiplied RGBA: dst is in front, src behind.
inline void compositeUnder(glm::vec4& accumulated, const glm::vec4& behind) {
  const float transmittance = 1.0f - accumulated.a;
  accumulated += transmittance * behind;
}

}  // namespace vf
