#include "teaching_trial.hpp"

#include <algorithm>
#include <cstdlib>
#include <numeric>

namespace corvid::sim {

std::vector<std::size_t> best_frames(const std::vector<ExperienceRecord>& frames, Goal goal,
                                     const RewardParams& rewards, int count) {
  std::vector<float> score(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) score[i] = reward(goal, frames[i].frame.distances_m, rewards);
  std::vector<std::size_t> order(frames.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  // Ties keep the log's order, so the choice is the same on every machine.
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return score[a] > score[b]; });
  std::vector<std::size_t> picked;
  for (std::size_t i : order) {
    if (static_cast<int>(picked.size()) >= count) break;
    const bool apart = std::all_of(picked.begin(), picked.end(), [&](std::size_t j) {
      return std::abs(static_cast<long>(i) - static_cast<long>(j)) >= kTaughtExampleSpacingFrames;
    });
    if (apart) picked.push_back(i);
  }
  return picked;
}

TeachingTrial::TeachingTrial(const World& world, const ExperimentConfig& config, std::uint64_t seed,
                             const std::vector<ExperienceRecord>& test_log)
    : config_(config),
      rig_(world, config, stream_seed(seed, Stream::teaching)),
      planner_(rig_.step.planner().params()) {
  const ForwardModel none(1);  // exploration never consults the model
  for (int g = 0; g < kGoalCount; ++g) {
    const auto slot = static_cast<std::size_t>(g);
    const Goal programmed = kAllGoals[slot];
    // Ask for more than the goal holds: a frame a sonar fault spoils is
    // refused, as a person would teach again.
    for (std::size_t i : best_frames(test_log, programmed, planner_.rewards, 2 * kMaxTaughtExamples)) {
      if (goals_[slot].examples() >= config.teach_programmed) break;
      if (goals_[slot].teach(&test_log[i].frame, 1)) ++result_.examples[slot];
    }
    result_.starts[slot] = rig_.sim.robot().random_free_pose(rig_.rng);
    result_.random_walk[slot] = score(ModelPlanSource(none), {ControlMode::explore, programmed, 1.0F}, programmed,
                                      result_.starts[slot], nullptr);
  }
}

double TeachingTrial::score(const PlanSource& source, const StepCommand& command, Goal programmed, const Pose& start,
                            ExperimentProgress* progress) {
  rig_.teleport_to(start);
  Collector run;
  for (int s = 0; s < config_.evaluation_steps; ++s) {
    rig_.tick(source, command, run);
    if (progress != nullptr) ++progress->steps;
  }
  rig_.pause();
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = std::min<std::size_t>(2, run.frames.size()); i < run.frames.size(); ++i) {
    sum += static_cast<double>(reward(programmed, run.frames[i].frame.distances_m, planner_.rewards));
    ++n;
  }
  return n > 0 ? sum / n : 0.0;
}

void TeachingTrial::phase(const PlanSource& learned, ExperimentProgress* progress) {
  std::array<TaughtAgainstProgrammed, kGoalCount> row{};
  for (int g = 0; g < kGoalCount; ++g) {
    const auto slot = static_cast<std::size_t>(g);
    const Goal programmed = kAllGoals[slot];
    rig_.step.set_planner(planner_);
    row[slot].programmed =
        score(learned, {ControlMode::evaluate, programmed, 0.0F}, programmed, result_.starts[slot], progress);
    PlannerParams taught = planner_;
    taught.rewards.taught = &goals_[slot];
    rig_.step.set_planner(taught);
    row[slot].taught =
        score(learned, {ControlMode::evaluate, Goal::taught, 0.0F}, programmed, result_.starts[slot], progress);
  }
  rig_.step.set_planner(planner_);
  result_.phases.push_back(row);
}

}  // namespace corvid::sim
