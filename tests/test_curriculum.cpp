// The curriculum schedule: literal steps in, literal commands out.
#include "curriculum.hpp"

#include <catch2/catch.hpp>

#include <set>

using namespace corvid;

TEST_CASE("the curriculum babbles first, then draws a goal every goal_every_steps with its own epsilon") {
  CurriculumConfig c;
  c.explore_steps = 100;
  c.epsilon = 0.5F;
  c.goal_every_steps = 10;
  StepCommand asked;
  asked.mode = ControlMode::curriculum;
  asked.goal = Goal::hold_distance;
  asked.epsilon = 0.1F;

  CHECK(curriculum_command(c, 0, asked).mode == ControlMode::explore);
  CHECK(curriculum_command(c, 99, asked).mode == ControlMode::explore);
  const StepCommand first = curriculum_command(c, 100, asked);
  CHECK(first.mode == ControlMode::curriculum);
  CHECK(first.epsilon == 0.5F);
  // Goal of period k: (k * 2654435761 >> 7) % 3, worked out by hand for
  // k = 0..7: 0 0 0 1 1 1 2 2.
  const Goal expected[8] = {Goal::hold_distance,         Goal::hold_distance,        Goal::hold_distance,
                            Goal::maximize_distances,    Goal::maximize_distances,   Goal::maximize_distances,
                            Goal::keep_forward_distance, Goal::keep_forward_distance};
  for (std::uint64_t k = 0; k < 8; ++k) {
    INFO("period " << k);
    CHECK(curriculum_command(c, 100 + 10 * k, asked).goal == expected[k]);
  }
  // The goal holds within a period.
  for (std::uint64_t s = 110; s < 120; ++s)
    CHECK(curriculum_command(c, s, asked).goal == curriculum_command(c, 110, asked).goal);
  // Over many periods every goal comes up.
  std::set<Goal> seen;
  for (std::uint64_t s = 100; s < 1000; s += 10) seen.insert(curriculum_command(c, s, asked).goal);
  CHECK(seen.size() == 3);
}

TEST_CASE("with a taught goal the curriculum draws it as a fourth goal") {
  CurriculumConfig c;
  c.explore_steps = 100;
  c.goal_every_steps = 10;
  StepCommand asked;
  asked.mode = ControlMode::curriculum;
  // (k * 2654435761 >> 7) % 4 for k = 0..7, by hand: 0 3 2 2 1 0 0 3.
  const Goal expected[8] = {
      Goal::hold_distance,      Goal::taught,        Goal::keep_forward_distance, Goal::keep_forward_distance,
      Goal::maximize_distances, Goal::hold_distance, Goal::hold_distance,         Goal::taught};
  for (std::uint64_t k = 0; k < 8; ++k) {
    INFO("period " << k);
    CHECK(curriculum_command(c, 100 + 10 * k, asked, true).goal == expected[k]);
  }
  // Without one, never.
  for (std::uint64_t s = 100; s < 5000; s += 10) CHECK(curriculum_command(c, s, asked).goal != Goal::taught);
}

TEST_CASE("other modes pass through the curriculum unchanged") {
  CurriculumConfig c;
  for (ControlMode m : {ControlMode::explore, ControlMode::goal, ControlMode::paused}) {
    StepCommand asked;
    asked.mode = m;
    asked.goal = Goal::keep_forward_distance;
    asked.epsilon = 0.25F;
    const StepCommand out = curriculum_command(c, 5000, asked);
    CHECK(out.mode == m);
    CHECK(out.goal == Goal::keep_forward_distance);
    CHECK(out.epsilon == 0.25F);
  }
}
