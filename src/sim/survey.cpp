#include "corvid/sim/survey.hpp"

#include "corvid/sim/oracle.hpp"
#include "experiment_rig.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace corvid::sim {

Distribution distribution(std::vector<double> values) {
  Distribution d;
  if (values.empty()) return d;
  std::sort(values.begin(), values.end());
  // Nearest-rank percentiles: always a value that occurred.
  auto rank = [&](double q) {
    const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
    return values[std::min(values.size() - 1, i == 0 ? 0 : i - 1)];
  };
  d.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  d.p10 = rank(0.10);
  d.p50 = rank(0.50);
  d.p90 = rank(0.90);
  d.max = values.back();
  return d;
}

SurveyResult survey_world(const World& world, const SurveyConfig& config) {
  SurveyResult result;
  result.poses = config.poses;
  const SimConfig& sim = config.experiment.sim;
  SimRobot robot(world, sim.robot, sim.sonar, config.seed);
  const Srf02ArrayConfig sonars = Rig::sonar_config(config.experiment);
  const RewardParams rewards;
  Rng rng(config.seed * 7U + 1U);
  std::array<std::vector<double>, kGoalCount> values;
  std::size_t silent = 0;
  for (int i = 0; i < config.poses; ++i) {
    const Pose pose = robot.random_free_pose(rng);
    for (int s = 0; s < kSensorCount; ++s) silent += robot.true_range_at(pose, s) ? 0 : 1;
    const Distances d = reported_readings(robot, pose, sonars);
    for (std::size_t g = 0; g < kGoalCount; ++g)
      values[g].push_back(static_cast<double>(reward(kAllGoals[g], d, rewards)));
  }
  for (std::size_t g = 0; g < kGoalCount; ++g) result.reward[g] = distribution(values[g]);
  result.no_echo_share =
      config.poses > 0 ? static_cast<double>(silent) / (static_cast<double>(config.poses) * kSensorCount) : 0.0;

  for (int m = 0; m < config.untrained_models; ++m) {
    const std::uint64_t seed = config.seed * 1000U + static_cast<std::uint64_t>(m);
    Rig rig(world, config.experiment, seed);
    Rng model_rng(seed * 31U + 7U);
    const ForwardModel model = ForwardModel::random(8, model_rng);
    for (std::size_t g = 0; g < kGoalCount; ++g) {
      const Pose start = rig.sim.robot().random_free_pose(rig.rng);
      const GoalResult r =
          rig.evaluate(ModelPlanSource(model), kAllGoals[g], start, config.untrained_steps, nullptr, nullptr);
      result.untrained_reward[g] += r.reward.mean / config.untrained_models;
    }
  }
  return result;
}

}  // namespace corvid::sim
