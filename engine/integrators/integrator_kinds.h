#pragma once
// Constructors of the integrator kinds; only makeIntegrator (engine/integrator.cpp) calls them.
#include <memory>

#include "engine/integrator.h"

namespace vf::detail {

std::unique_ptr<Integrator> makeExactIntegrator(const TransferFunction& tf);
std::unique_ptr<Integrator> makeMidpointIntegrator(const TransferFunction& tf);
std::unique_ptr<Integrator> makePartialIntegrator(const TransferFunction& tf, int tableSize);
std::unique_ptr<Integrator> makePreintegratedIntegrator(const TransferFunction& tf, int tableSize);

}  // namespace vf::detail
