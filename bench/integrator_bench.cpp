// Cost per segment of each integrator (engine/integrator.h), on segments shaped like those of a
// ray through SPX with the scene's transfer function (bench/scenes/spx.json): scalars in
// [0.2, 1], neighbouring ends 0.01 - 0.1 apart, lengths 0.05 - 0.5 world units.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>
#include <vector>

#include "engine/integrator.h"

namespace vf {
namespace {

TransferFunction spxTf() {
  return TransferFunction(
      {{0.2, {0.23, 0.30, 0.75}}, {0.6, {0.87, 0.87, 0.87}}, {1.0, {0.71, 0.02, 0.15}}},
      {{0.2, 0.0}, {0.45, 0.15}, {0.6, 0.05}, {0.8, 0.6}, {1.0, 1.0}}, 0.6);
}

struct Segment {
  double sf, sb, length;
};

// withinOnePiece: both ends between the same two breakpoints (the common case for fine meshes).
std::vector<Segment> segments(bool withinOnePiece) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> start(0.2, 1.0), delta(0.01, 0.1), length(0.05, 0.5);
  std::uniform_int_distribution<int> sign(0, 1);
  std::vector<Segment> out;
  const double breakpoints[] = {0.2, 0.45, 0.6, 0.8, 1.0};
  while (out.size() < 4096) {
    const double sf = start(rng);
    const double sb = std::clamp(sf + (sign(rng) ? 1 : -1) * delta(rng), 0.2, 1.0);
    bool crosses = false;
    for (double b : breakpoints)
      crosses = crosses || (std::min(sf, sb) < b && b < std::max(sf, sb));
    if (withinOnePiece && crosses) continue;
    out.push_back({sf, sb, length(rng)});
  }
  return out;
}

void integrate(benchmark::State& state, IntegratorKind kind, bool withinOnePiece) {
  IntegratorOptions options;
  options.kind = kind;
  const auto integrator = makeIntegrator(spxTf(), options);
  const std::vector<Segment> input = segments(withinOnePiece);
  std::size_t i = 0;
  for (auto _ : state) {
    const Segment& s = input[i++ & 4095];
    benchmark::DoNotOptimize(integrator->integrate(s.sf, s.sb, s.length));
  }
  state.SetItemsProcessed(state.iterations());
}

// Segments as the ZSWEEP walk hands them over (Integrator::integrateBatch): chained along rays
// (each front scalar the previous back one), thin (lengths 0.002 - 0.05: optical depths below 0.1,
// as for 99% of the segments of SPX at 1024^2), 512 per batch.
void integrateBatch(benchmark::State& state, IntegratorKind kind) {
  IntegratorOptions options;
  options.kind = kind;
  const auto integrator = makeIntegrator(spxTf(), options);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> start(0.2, 1.0), delta(-0.02, 0.02), length(0.002, 0.05);
  std::vector<SegmentRequest> requests;
  double scalar = start(rng);
  while (requests.size() < 512) {
    const double next = std::clamp(scalar + delta(rng), 0.2, 1.0);
    requests.push_back({scalar, next, length(rng)});
    scalar = requests.size() % 16 == 0 ? start(rng) : next;  // a new ray every 16 segments
  }
  std::vector<glm::vec4> results(requests.size());
  for (auto _ : state) {
    integrator->integrateBatch(requests, results.data());
    benchmark::DoNotOptimize(results.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(requests.size()));
}

BENCHMARK_CAPTURE(integrateBatch, exact_thin_chained, IntegratorKind::Exact);
BENCHMARK_CAPTURE(integrateBatch, partial_thin_chained, IntegratorKind::Partial);
BENCHMARK_CAPTURE(integrateBatch, midpoint_thin_chained, IntegratorKind::Midpoint);

BENCHMARK_CAPTURE(integrate, exact_one_piece, IntegratorKind::Exact, true);
BENCHMARK_CAPTURE(integrate, exact_mixed, IntegratorKind::Exact, false);
BENCHMARK_CAPTURE(integrate, partial_one_piece, IntegratorKind::Partial, true);
BENCHMARK_CAPTURE(integrate, partial_mixed, IntegratorKind::Partial, false);
BENCHMARK_CAPTURE(integrate, preintegrated_one_piece, IntegratorKind::Preintegrated, true);
BENCHMARK_CAPTURE(integrate, preintegrated_mixed, IntegratorKind::Preintegrated, false);
BENCHMARK_CAPTURE(integrate, midpoint_one_piece, IntegratorKind::Midpoint, true);
BENCHMARK_CAPTURE(integrate, midpoint_mixed, IntegratorKind::Midpoint, false);

}  // namespace
}  // namespace vf

BENCHMARK_MAIN();
