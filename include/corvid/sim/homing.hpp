// Homing to a taught place (issue 41): at a random free pose of the room
// the robot is taught a goal (taught_goal.hpp) from a few frames there and
// a few centimetres around; then, after each learning phase, it starts
// from random free poses and plans on that taught reward with the model it
// has learned so far. The same starts for a random walk (what chance
// brings home) and for the exact oracle planning on the same taught reward
// (the architecture's limit: a perfect model, the same planner).
#pragma once

#include "corvid/sim/world.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace corvid::sim {

// Where a place is taught, as a person would: where the robot stands,
// nudged 5 cm ahead, back and to each side, so the goal knows how the
// readings move near home; and turned on the spot, every 30 degrees, so
// that home is a place, whichever way the robot faces there.
inline constexpr double kTeachingNudge_m = 0.05;
inline constexpr int kTeachingTurns = 12;
inline std::array<Pose, 4 + kTeachingTurns> teaching_poses(const Pose& home) {
  const double c = kTeachingNudge_m * std::cos(home.heading), s = kTeachingNudge_m * std::sin(home.heading);
  std::array<Pose, 4 + kTeachingTurns> poses{
      Pose{home.x + c, home.y + s, home.heading}, Pose{home.x - c, home.y - s, home.heading},
      Pose{home.x - s, home.y + c, home.heading}, Pose{home.x + s, home.y - c, home.heading}};
  for (int k = 0; k < kTeachingTurns; ++k) {
    poses[static_cast<std::size_t>(4 + k)] =
        Pose{home.x, home.y, home.heading + 2.0 * 3.14159265358979323846 * k / kTeachingTurns};
  }
  return poses;
}

struct HomingConfig {
  int runs = 0;           // starts per learning phase; 0: no homing
  int steps = 1000;       // per run
  double arrive_m = 0.3;  // home: the body's centre this near the taught pose's
};

struct HomingRun {
  Pose start;
  double final_m = 0.0;    // the centre's distance from home after the last step
  double nearest_m = 0.0;  // the nearest it came
  int arrived_step = -1;   // the first step that ended within arrive_m; -1: none
  std::uint64_t collisions = 0;
};

struct HomingOutcome {
  std::vector<HomingRun> runs;
  // Runs whose last step ended within `arrive_m` of home.
  double ended_home_share(double arrive_m) const;
};

struct SeedHoming {
  Pose home;
  int examples = 0;                   // teachings the goal took
  std::vector<HomingOutcome> phases;  // the learned model's, one per learning phase
  HomingOutcome random_walk;
  HomingOutcome oracle;  // empty when the run has no oracle
};

}  // namespace corvid::sim
