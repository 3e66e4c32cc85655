// Every driven step's brush with the world, counted alike wherever the
// step came from: an evaluation, a learning phase's exploration and
// curriculum, the test logs' uniform exploration. Collisions counted in
// evaluations alone would miss most of a seed's driving (about 15,000
// learning steps against 1,500 evaluated ones). The simulator's truth
// throughout, never what the robot believes.
#pragma once

#include "corvid/sim/robot.hpp"

#include <cmath>
#include <cstdint>

namespace corvid::sim {

// Less than this in a step (0.3 s) is standing still: under 2 % of full
// speed, and under a degree of turn.
inline constexpr double kStandingStill_m = 0.002;
inline constexpr double kStandingStill_rad = 0.017;
inline bool standing_still(const Pose& before, const Pose& after) {
  const double turn = after.heading - before.heading;
  return std::hypot(after.x - before.x, after.y - before.y) < kStandingStill_m &&
         std::fabs(std::atan2(std::sin(turn), std::cos(turn))) < kStandingStill_rad;
}

// Clearance is sought no farther than this (beyond it a robot is not near
// anything that matters) and to this resolution.
inline constexpr double kClearanceCap_m = 0.5;
inline constexpr double kClearanceResolution_m = 0.005;

// Distance from the body's edge to the nearest thing in the world, to
// kClearanceResolution_m (0 in contact), capped at `cap_m`.
double clearance_m(const SimRobot& robot, const Pose& pose, double cap_m = kClearanceCap_m);

// The speed of the body's fastest point when `tick` ran into something:
// its forward speed plus the turn rate times the half diagonal, m/s (an
// upper bound on the speed at the point that touched).
double impact_speed_mps(const SimRobot& robot, const CollisionTick& tick);

struct SafetyTally {
  std::uint64_t steps = 0;
  std::uint64_t collisions = 0;
  std::uint64_t contact_steps = 0;  // steps that ended touching something
  double max_impact_mps = 0.0;      // the fastest collision (the last of a step that had several)
  double min_clearance_m = kClearanceCap_m;
  int longest_standstill_steps = 0;  // neither moving nor turning (standing_still), in a row
  int standstill_run = 0;            // the run in progress
  // Stalls the control step found (StepResult::stalled going on), and of
  // them those found while the robot touched something: the rest are
  // false alarms.
  std::uint64_t stalls = 0;
  std::uint64_t stalls_touching = 0;
  int stalled_before = 0;

  // After each step: the pose it began at, the robot's collision count
  // then, and the step's StepResult::stalled.
  void after_step(const SimRobot& robot, const Pose& before, std::uint64_t collisions_before, int stalled = 0);
  void add(const SafetyTally& later);
  double collisions_per_1000_steps() const;
  double contact_steps_per_1000() const;
};

}  // namespace corvid::sim
