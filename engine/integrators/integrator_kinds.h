#pragma once
// Constructors of the integrator kinds; only makeIntegrator (engine/integrator.cpp) calls them.
#include <memory>

#include "engine/integrator.h"

namespace vf::detail {

// Integrator::integrateBatch for a final kind: the qualified call is direct, so it inlines.
template <class Kind>
void integrateEach(const Kind& kind, std::span<const SegmentRequest> requests, glm::vec4* results) {
  for (std::size_t i = 0; i < requests.size(); ++i) {
    const SegmentRequest& r = requests[i];
    results[i] = glm::vec4(kind.Kind::integrate(r.scalarFront, r.scalarBack, r.lengthWorld));
  }
}

std::unique_ptr<Integrator> makeExactIntegrator(const TransferFunction& tf);
std::unique_ptr<Integrator> makeMidpointIntegrator(const TransferFunction& tf);
std::unique_ptr<Integrator> makePartialIntegrator(const TransferFunction& tf, int tableSize);
std::unique_ptr<Integrator> makePreintegratedIntegrator(const TransferFunction& tf, int tableSize);

}  // namespace vf::detail
