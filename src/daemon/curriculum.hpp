// The thesis's schedule as a pure function of the step count: babble
// (explore) for explore_steps, then goal-directed with the curriculum's
// epsilon and a goal redrawn every goal_every_steps. No state, so the loop
// and a test compute the same command from the same step.
#pragma once

#include "config.hpp"

#include "corvid/control_step.hpp"

#include <cstdint>

namespace corvid {

// `base` is the command the user asked for; only curriculum mode is changed.
// With `taught`, the loop has a taught goal (the one chosen last), and the
// draw is among four goals, the taught one the fourth, so that a shown goal
// is practised and learned for as the programmed ones are.
inline StepCommand curriculum_command(const CurriculumConfig& c, std::uint64_t step, StepCommand base,
                                      bool taught = false) {
  if (base.mode != ControlMode::curriculum) return base;
  const auto explore_steps = static_cast<std::uint64_t>(c.explore_steps);
  if (step < explore_steps) {
    base.mode = ControlMode::explore;
    return base;
  }
  base.epsilon = c.epsilon;
  // A fixed pseudo-random sequence of goals (Knuth's multiplicative hash of
  // the goal period's index): no RNG shared with other threads.
  const std::uint64_t period = (step - explore_steps) / static_cast<std::uint64_t>(c.goal_every_steps);
  const std::uint64_t goals = kGoalCount + (taught ? 1U : 0U);
  const std::uint64_t drawn = (period * 2654435761ULL >> 7U) % goals;
  base.goal = drawn == kGoalCount ? Goal::taught : static_cast<Goal>(drawn);
  return base;
}

}  // namespace corvid
