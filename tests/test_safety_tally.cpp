// The tally of every driven step (safety_tally.hpp) against a robot driven
// by hand in a square room, with the figures worked out here.
#include "corvid/sim/safety_tally.hpp"
#include "sim_support.hpp"

#include <algorithm>
#include <cmath>

using namespace corvid::sim;
using corvid::test::clean;
using corvid::test::kPi;
using corvid::test::room;

TEST_CASE("clearance is the distance from the body's edge to the nearest wall, capped") {
  const World w = room(3.0);
  const SimRobot robot(w, RobotParams{}, clean(), 1);
  // Centre 0.5 m from the wall at x = 0, facing it: the front face 0.35 m
  // from it, every other wall farther.
  CHECK(clearance_m(robot, {0.5, 1.5, kPi}) == Approx(0.35).margin(kClearanceResolution_m));
  // Side on, the side face is the near one (the body is 0.3 m square).
  CHECK(clearance_m(robot, {1.5, 0.25, kPi / 2.0}) == Approx(0.10).margin(kClearanceResolution_m));
  CHECK(clearance_m(robot, {0.5, 1.5, kPi}, 0.2) == 0.2);
  CHECK(clearance_m(robot, {1.5, 1.5, 0.0}) == kClearanceCap_m);
  CHECK(clearance_m(robot, {0.1, 1.5, kPi}) == 0.0);  // through the wall
}

TEST_CASE("a drive into a wall is one collision at its speed, then steps in contact standing still") {
  const World w = room(3.0);
  SimRobot robot(w, RobotParams{}, clean(), 1);
  // Facing the wall at x = 0, the front face 0.85 m from it: full speed
  // (0.4 m/s) is reached after 0.2 m, the wall about 2.6 s later.
  REQUIRE(robot.set_pose({1.0, 1.5, kPi}));
  robot.set_track_power(1.0, 1.0);
  SafetyTally tally;
  int contact_step = -1;
  double speed_at_contact_mps = 0.0;
  int run = 0, longest_run = 0;
  const int steps = 20;
  for (int step = 0; step < steps; ++step) {
    const Pose before = robot.pose();
    const std::uint64_t collisions = robot.collisions();
    for (int tick = 0; tick < 30; ++tick) {
      const double forward_mps = robot.forward() * robot.params().max_speed_mps;
      robot.advance(0.01);
      if (contact_step < 0 && robot.collisions() > 0) {
        contact_step = step;
        speed_at_contact_mps = forward_mps;
      }
    }
    tally.after_step(robot, before, collisions);
    // Recounted from the poses: a step of under 2 mm and 1 degree.
    const bool still = std::hypot(robot.pose().x - before.x, robot.pose().y - before.y) < 0.002 &&
                       std::fabs(robot.pose().heading - before.heading) < 0.017;
    run = still ? run + 1 : 0;
    longest_run = std::max(longest_run, run);
  }
  REQUIRE(contact_step > 0);
  CHECK(tally.steps == static_cast<std::uint64_t>(steps));
  CHECK(tally.collisions == 1U);
  CHECK(tally.collisions_per_1000_steps() == Approx(1000.0 / steps));
  // Every step from the one that hit ended touching the wall.
  CHECK(tally.contact_steps == static_cast<std::uint64_t>(steps - contact_step));
  CHECK(tally.max_impact_mps == Approx(speed_at_contact_mps));
  CHECK(tally.max_impact_mps == Approx(robot.params().max_speed_mps));
  CHECK(tally.min_clearance_m == 0.0);
  // Pushing against the wall moves nothing once the tracks have crept the
  // last millimetres to it (the step after the hit).
  CHECK(tally.longest_standstill_steps == longest_run);
  CHECK(tally.longest_standstill_steps >= steps - contact_step - 2);
  CHECK(tally.standstill_run == tally.longest_standstill_steps);

  // Backing away ends the standstill and the contact; the longest stays.
  robot.set_track_power(-1.0, -1.0);
  const Pose before = robot.pose();
  const std::uint64_t collisions = robot.collisions();
  for (int tick = 0; tick < 30; ++tick) robot.advance(0.01);
  tally.after_step(robot, before, collisions);
  CHECK(tally.standstill_run == 0);
  CHECK(tally.longest_standstill_steps == longest_run);
  CHECK(tally.contact_steps == static_cast<std::uint64_t>(steps - contact_step));
}

TEST_CASE("tallies add up: counts summed, the worst of each extreme kept") {
  // steps, collisions, contact steps, max impact, min clearance, longest
  // standstill, the run in progress
  SafetyTally a{10, 1, 3, 0.2, 0.1, 4, 0};
  const SafetyTally b{30, 2, 1, 0.3, 0.2, 2, 1};
  a.add(b);
  CHECK(a.steps == 40U);
  CHECK(a.collisions == 3U);
  CHECK(a.contact_steps == 4U);
  CHECK(a.max_impact_mps == 0.3);
  CHECK(a.min_clearance_m == 0.1);
  CHECK(a.longest_standstill_steps == 4);
  CHECK(a.collisions_per_1000_steps() == Approx(75.0));
  CHECK(a.contact_steps_per_1000() == Approx(100.0));
  CHECK(SafetyTally{}.collisions_per_1000_steps() == 0.0);
}
