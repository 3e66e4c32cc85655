// Runs N plan steps (the same scene as bench_plan.cpp's) and nothing else,
// so that an instruction count of `plan_steps N` minus `plan_steps 0`,
// divided by N, is the cost of one plan step. scripts/bench counts it for
// armhf under qemu-arm, where timings mean nothing.
// Usage: corvid_plan_steps [N] [MEMBERS] [DEPTH] [FORWARD] [INPUTS] [GOAL]
// (default 1000 1 2 0.3 thesis: the thesis's learner, moving; MEMBERS > 1
// plans on an ensemble with the spread penalty; FORWARD 0 plans from rest,
// where no two candidates coincide and the step makes the most forward
// passes; INPUTS is the models' layout: thesis, change, three or
// three+change, the learner options' inputs; GOAL keep_forward_distance,
// or taught: a taught goal at its fullest, 16 examples, as bench_plan.cpp's).
#include "corvid/planner.hpp"
#include "corvid/taught_goal.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>

int main(int argc, char** argv) {
  using namespace corvid;
  const long steps = argc > 1 ? std::strtol(argv[1], nullptr, 10) : 1000;
  const std::string inputs = argc > 5 ? argv[5] : "thesis";
  InputLayout layout;
  layout.change_inputs = inputs == "change" || inputs == "three+change";
  layout.frames = inputs == "three" || inputs == "three+change" ? kMaxHistoryFrames : kThesisHistoryFrames;
  if (layout.thesis() && inputs != "thesis") {
    std::fprintf(stderr, "corvid_plan_steps: INPUTS is thesis, change, three or three+change, not %s\n",
                 inputs.c_str());
    return 2;
  }
  Rng rng(17);
  const ForwardModel model = ForwardModel::random(8, rng, 0.5F, layout);
  const int members = argc > 2 ? static_cast<int>(std::strtol(argv[2], nullptr, 10)) : 1;
  ForwardEnsemble ensemble(model);
  while (ensemble.size() < members && ensemble.size() < kMaxEnsemble) {
    ensemble.add(ForwardModel::random(8, rng, 0.5F, layout));
  }
  Frame before, previous, last;
  previous.distances_m << 1.2F, 0.9F, 1.4F, 2.0F, 2.1F, 0.7F, 0.8F, 1.1F;
  before = previous;
  before.distances_m.array() += 0.02F;
  last = previous;
  last.distances_m.array() -= 0.02F;
  last.motors = {argc > 4 ? std::strtof(argv[4], nullptr) : 0.3F, 0.0F};
  const std::string goal_name = argc > 6 ? argv[6] : "keep_forward_distance";
  const bool taught = goal_name == "taught";
  if (!taught && goal_name != "keep_forward_distance") {
    std::fprintf(stderr, "corvid_plan_steps: GOAL is keep_forward_distance or taught, not %s\n", goal_name.c_str());
    return 2;
  }
  TaughtGoal home("home");
  for (int k = 0; k < kMaxTaughtExamples; ++k) {
    TaughtExample e;
    e.frames = 3;
    e.mean_m = previous.distances_m.array() + 0.05F * static_cast<float>(k % 4);
    e.spread_m = Distances::Constant(0.02F * static_cast<float>(1 + k % 3));
    if (!home.add(e)) return 2;
  }
  const Goal goal = taught ? Goal::taught : Goal::keep_forward_distance;
  PlannerParams params;
  params.rewards.taught = &home;
  params.depth = argc > 3 ? static_cast<int>(std::strtol(argv[3], nullptr, 10)) : 2;
  params.spread_penalty = members > 1 ? 1.0F : 0.0F;
  const Planner planner(params);
  const Clearance room = clearance(last.distances_m, last.status, params.safety);
  float sum = 0.0F;
  for (long i = 0; i < steps; ++i) {
    const History history{before, previous, last};
    const Plan plan = members > 1 ? planner.plan(ensemble, history, room, goal, 0.0F, rng)
                                  : planner.plan(model, history, room, goal, 0.0F, rng);
    sum += plan.predicted_total;
  }
  // Printed so the loop cannot be optimised away.
  std::printf("%ld plan steps, total score %g\n", steps, static_cast<double>(sum));
  return 0;
}
