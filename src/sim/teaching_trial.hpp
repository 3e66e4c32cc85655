// One seed's trial of teaching the programmed goals (corvid/sim/teaching.hpp),
// on a robot of its own and its own random streams, so that it changes
// nothing the rest of the protocol measures. Private to the experiment runner.
#pragma once

#include "corvid/sim/experiment.hpp"
#include "corvid/sim/teaching.hpp"
#include "corvid/taught_goal.hpp"
#include "experiment_rig.hpp"

namespace corvid::sim {

class TeachingTrial {
 public:
  // Teaches each goal from `test_log`, draws the starts, walks at random.
  TeachingTrial(const World& world, const ExperimentConfig& config, std::uint64_t seed,
                const std::vector<ExperienceRecord>& test_log);
  TeachingTrial(const TeachingTrial&) = delete;
  TeachingTrial& operator=(const TeachingTrial&) = delete;

  // The model a learning phase ended with, on both rewards of every goal.
  void phase(const PlanSource& learned, ExperimentProgress* progress);
  const SeedTeaching& result() const { return result_; }
  const TaughtGoal& goal(Goal programmed) const { return goals_[static_cast<std::size_t>(programmed)]; }

 private:
  // The programmed reward's mean over a run from `start`.
  double score(const PlanSource& source, const StepCommand& command, Goal programmed, const Pose& start,
               ExperimentProgress* progress);

  const ExperimentConfig& config_;
  Rig rig_;
  PlannerParams planner_;  // the rig's own, programmed rewards
  std::array<TaughtGoal, kGoalCount> goals_{TaughtGoal{"hold"}, TaughtGoal{"maximize"}, TaughtGoal{"forward"}};
  SeedTeaching result_;
};

}  // namespace corvid::sim
