// One seed's homing trial (corvid/sim/homing.hpp): the taught place, the
// starts, and a robot of its own on its own random streams, so that homing
// runs change nothing the rest of the protocol measures. Private to the
// experiment runner.
#pragma once

#include "corvid/sim/experiment.hpp"
#include "corvid/sim/homing.hpp"
#include "corvid/sim/oracle.hpp"
#include "corvid/taught_goal.hpp"
#include "experiment_rig.hpp"

#include <memory>

namespace corvid::sim {

class HomingTrial {
 public:
  // Draws home and the starts, and teaches the goal there.
  HomingTrial(const World& world, const ExperimentConfig& config, std::uint64_t seed);
  HomingTrial(const HomingTrial&) = delete;
  HomingTrial& operator=(const HomingTrial&) = delete;

  // The model a learning phase ended with, from every start.
  void phase(const PlanSource& learned, ExperimentProgress* progress);
  // With the oracle's runs when the run has one (the random walk ran first).
  SeedHoming finish(ExperimentProgress* progress);

  const TaughtGoal& goal() const { return goal_; }

 private:
  HomingOutcome drive(Rig& rig, const PlanSource& source, ControlMode mode, ExperimentProgress* progress) const;

  const ExperimentConfig& config_;
  Rig rig_;
  std::unique_ptr<Rig> twin_;  // the oracle's robot: the same room, its own noise
  std::unique_ptr<OracleEngine> oracle_;
  TaughtGoal goal_{"home"};
  std::vector<Pose> starts_;
  SeedHoming result_;
};

}  // namespace corvid::sim
