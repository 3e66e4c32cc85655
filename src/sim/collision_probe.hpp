// A diagnosis of each collision, learning or evaluation, for finding out why the
// governor let it happen (`corvid-sim experiment --collision-log DIR`):
// one JSON line per collision with the step's commands before and after
// the governor, the room it allowed, the robot's true speeds at the tick
// that touched, which part of the footprint touched what, whether the
// obstacle was heard this frame and whether the obstacle memory held it
// then or at any earlier step of the run. Not part of the measurement: it
// only reads what the run already has.
#pragma once

#include "corvid/control_step.hpp"
#include "corvid/sim/robot.hpp"

#include <cstdint>
#include <ostream>
#include <vector>

namespace corvid::sim {

class CollisionProbe {
 public:
  explicit CollisionProbe(std::ostream& out) : out_(out) {}
  // A new run (a phase's learning, an evaluation): what was remembered
  // before it does not count.
  void begin(std::uint64_t seed, int phase);
  // A new run of the same phase (a teleport): the same, seed and phase kept.
  void restart() { history_.clear(); }
  // After each step: `before` the true pose at its start, `collisions` how
  // many the robot had counted before it.
  void after_step(const SimRobot& robot, const Pose& before, const StepResult& r, std::uint64_t collisions);

 private:
  struct Past {
    Pose pose;
    MemorySnapshot memory;
    MotorState commanded;
  };
  std::ostream& out_;
  std::uint64_t seed_ = 0;
  int phase_ = 0;
  std::vector<Past> history_;
};

}  // namespace corvid::sim
