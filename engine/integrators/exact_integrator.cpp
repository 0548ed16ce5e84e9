#include "engine/integrators/integrator_kinds.h"
#include "engine/integrators/piece_rules.h"

namespace vf::detail {
namespace {

// The reference integrator: every piece integrated in closed form (psi.cpp), ~1e-12 relative.
class ExactIntegrator final : public Integrator {
 public:
  explicit ExactIntegrator(const TransferFunction& tf) : pieces_(tf) {}
  glm::dvec4 integrate(double scalarFront, double scalarBack, double lengthWorld) const override {
    return integrateSplit(pieces_, scalarFront, scalarBack, lengthWorld, ExactPieceRule{});
  }
  void integrateBatch(std::span<const SegmentRequest> requests, glm::vec4* results) const override {
    integrateSplitBatch(pieces_, requests, results, ExactPieceRule{});
  }

 private:
  TfPieces pieces_;
};

// Constant color and extinction per piece, evaluated at the piece's midpoint. Error per piece
// (derived in piece_rules.h and tested): alpha exact, |I - I_exact| <= |C_f - C_b| alpha / 2.
class MidpointIntegrator final : public Integrator {
 public:
  explicit MidpointIntegrator(const TransferFunction& tf) : pieces_(tf) {}
  glm::dvec4 integrate(double scalarFront, double scalarBack, double lengthWorld) const override {
    return integrateSplit(pieces_, scalarFront, scalarBack, lengthWorld, MidpointPieceRule{});
  }
  void integrateBatch(std::span<const SegmentRequest> requests, glm::vec4* results) const override {
    integrateSplitBatch(pieces_, requests, results, MidpointPieceRule{});
  }

 private:
  TfPieces pieces_;
};

}  // namespace

std::unique_ptr<Integrator> makeExactIntegrator(const TransferFunction& tf) {
  return std::make_unique<ExactIntegrator>(tf);
}

std::unique_ptr<Integrator> makeMidpointIntegrator(const TransferFunction& tf) {
  return std::make_unique<MidpointIntegrator>(tf);
}

}  // namespace vf::detail
