// The safety governor's cost per step with the obstacle memory full: the
// held readings, the memory's update (move, expire, place, clear) and the
// limits it puts on two candidates, as shipped (the free-space grid and the
// drift rule on) and as before 2026-12-25 (both off).
#include "governor_scene.hpp"

#include "alloc_counter.hpp"

#include <benchmark/benchmark.h>

namespace {

void run_governor(benchmark::State& state, const corvid::SafetyParams& params) {
  corvid::bench::GovernorScene scene(params);
  std::size_t allocations = 0;
  std::int64_t steps = 0;
  for (auto _ : state) {
    corvid::test::AllocationCounter counter;
    benchmark::DoNotOptimize(scene.step());
    allocations += counter.count();
    ++steps;
  }
  state.counters["points"] = scene.points();
  state.counters["allocations_per_step"] = static_cast<double>(allocations) / static_cast<double>(steps);
}
void BM_GovernorStep(benchmark::State& state) {
  run_governor(state, {});
}
BENCHMARK(BM_GovernorStep);

void BM_GovernorStepNoEvidence(benchmark::State& state) {
  run_governor(state, corvid::bench::governor_without_evidence());
}
BENCHMARK(BM_GovernorStepNoEvidence);

}  // namespace
