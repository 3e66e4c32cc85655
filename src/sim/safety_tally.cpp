#include "corvid/sim/safety_tally.hpp"

#include <algorithm>

namespace corvid::sim {

double clearance_m(const SimRobot& robot, const Pose& pose, double cap_m) {
  if (robot.footprint_free(pose, cap_m)) return cap_m;
  if (!robot.footprint_free(pose, 0.0)) return 0.0;
  // Free at 0, not at the cap: the edge of "free" lies between.
  double free_m = 0.0, touching_m = cap_m;
  while (touching_m - free_m > kClearanceResolution_m) {
    const double mid = (free_m + touching_m) / 2.0;
    (robot.footprint_free(pose, mid) ? free_m : touching_m) = mid;
  }
  return free_m;
}

double impact_speed_mps(const SimRobot& robot, const CollisionTick& tick) {
  const RobotParams& p = robot.params();
  const double half_diagonal_m = std::hypot(p.length_m, p.width_m) / 2.0;
  return std::fabs(tick.from.forward) * p.max_speed_mps + std::fabs(tick.from.turn) * p.max_turn_rps * half_diagonal_m;
}

void SafetyTally::after_step(const SimRobot& robot, const Pose& before, std::uint64_t collisions_before, int stalled) {
  ++steps;
  if (stalled != 0 && stalled_before == 0) {
    ++stalls;
    if (robot.in_contact()) ++stalls_touching;
  }
  stalled_before = stalled;
  if (robot.collisions() > collisions_before) {
    collisions += robot.collisions() - collisions_before;
    max_impact_mps = std::max(max_impact_mps, impact_speed_mps(robot, robot.last_collision()));
  }
  if (robot.in_contact()) ++contact_steps;
  // Only a step that may come nearer than the nearest so far is searched.
  if (!robot.footprint_free(robot.pose(), min_clearance_m)) {
    min_clearance_m = clearance_m(robot, robot.pose(), min_clearance_m);
  }
  standstill_run = standing_still(before, robot.pose()) ? standstill_run + 1 : 0;
  longest_standstill_steps = std::max(longest_standstill_steps, standstill_run);
}

void SafetyTally::add(const SafetyTally& later) {
  steps += later.steps;
  collisions += later.collisions;
  contact_steps += later.contact_steps;
  max_impact_mps = std::max(max_impact_mps, later.max_impact_mps);
  min_clearance_m = std::min(min_clearance_m, later.min_clearance_m);
  longest_standstill_steps = std::max(longest_standstill_steps, later.longest_standstill_steps);
  standstill_run = later.standstill_run;
  stalls += later.stalls;
  stalls_touching += later.stalls_touching;
  stalled_before = later.stalled_before;
}

double SafetyTally::collisions_per_1000_steps() const {
  return steps == 0 ? 0.0 : 1000.0 * static_cast<double>(collisions) / static_cast<double>(steps);
}

double SafetyTally::contact_steps_per_1000() const {
  return steps == 0 ? 0.0 : 1000.0 * static_cast<double>(contact_steps) / static_cast<double>(steps);
}

}  // namespace corvid::sim
