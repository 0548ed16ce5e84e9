#include "engine/integrator.h"

#include "engine/error.h"
#include "engine/integrators/integrator_kinds.h"

namespace vf {

void Integrator::integrateBatch(std::span<const SegmentRequest> requests,
                                glm::vec4* results) const {
  for (std::size_t i = 0; i < requests.size(); ++i) {
    const SegmentRequest& r = requests[i];
    results[i] = glm::vec4(integrate(r.scalarFront, r.scalarBack, r.lengthWorld));
  }
}

std::unique_ptr<Integrator> makeIntegrator(const TransferFunction& tf,
                                           const IntegratorOptions& options) {
  switch (options.kind) {
    case IntegratorKind::Exact:
      return detail::makeExactIntegrator(tf);
    case IntegratorKind::Midpoint:
      return detail::makeMidpointIntegrator(tf);
    case IntegratorKind::Partial:
      if (options.partialTableSize < 2) throw UsageError("partial_table_size must be >= 2");
      return detail::makePartialIntegrator(tf, options.partialTableSize);
    case IntegratorKind::Preintegrated:
      if (options.preintegratedTableSize < 2) {
        throw UsageError("preintegrated_table_size must be >= 2");
      }
      return detail::makePreintegratedIntegrator(tf, options.preintegratedTableSize);
  }
  throw UsageError("unknown integrator kind");
}

}  // namespace vf
