// Runs N governor steps (bench/governor_scene.hpp) and nothing else, so that
// an instruction count of `governor_steps N` minus `governor_steps 0`,
// divided by N, is the cost of one step of the safety governor with its
// obstacle memory full. scripts/bench counts it for armhf under qemu-arm.
// Usage: corvid_governor_steps [N] [--no-escape | --no-evidence] (default
// 1000; --no-escape with the escape's trail off, safety.escape_trail_s = 0,
// the governor of before it; --no-evidence with the free-space grid and the
// drift rule off, safety.back_evidence_s = memory_drift_share = 0, the
// governor of before 2026-12-25)
#include "governor_scene.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>

int main(int argc, char** argv) {
  const long steps = argc > 1 ? std::strtol(argv[1], nullptr, 10) : 1000;
  corvid::SafetyParams params;
  if (argc > 2 && std::strcmp(argv[2], "--no-escape") == 0) params.escape_trail_s = 0.0F;
  if (argc > 2 && std::strcmp(argv[2], "--no-evidence") == 0) params = corvid::bench::governor_without_evidence();
  corvid::bench::GovernorScene scene(params);
  float sum = 0.0F;
  for (long i = 0; i < steps; ++i) sum += scene.step();
  std::printf("%ld governor steps, %d points, sum %g\n", steps, scene.points(), static_cast<double>(sum));
  return 0;
}
