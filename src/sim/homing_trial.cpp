#include "homing_trial.hpp"

#include <algorithm>
#include <cmath>

namespace corvid::sim {

namespace {

constexpr int kFramesPerTeaching = 3;

class Discard final : public StepRecorder {
 public:
  void record(const StepResult&) override {}
};

double distance_m(const Pose& a, const Pose& b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

}  // namespace

double HomingOutcome::ended_home_share(double arrive_m) const {
  if (runs.empty()) return 0.0;
  const auto home = std::count_if(runs.begin(), runs.end(), [&](const HomingRun& r) { return r.final_m <= arrive_m; });
  return static_cast<double>(home) / static_cast<double>(runs.size());
}

HomingTrial::HomingTrial(const World& world, const ExperimentConfig& config, std::uint64_t seed)
    : config_(config), rig_(world, config, stream_seed(seed, Stream::homing)) {
  const SimRobot& robot = rig_.sim.robot();
  result_.home = robot.random_free_pose(rig_.rng);
  const ForwardModel unused(1);  // a paused step plans nothing
  const StepCommand still{ControlMode::paused, Goal::taught, 0.0F};
  for (const Pose& pose : teaching_poses(result_.home)) {
    if (!robot.footprint_free(pose)) continue;
    rig_.teleport_to(pose);
    Collector frames;
    for (int f = 0; f < kFramesPerTeaching; ++f) rig_.tick(unused, still, frames);
    std::vector<Frame> readings;
    for (const auto& r : frames.frames) readings.push_back(r.frame);
    // A teaching a sonar fault spoils is left out, as a person would teach again.
    if (goal_.teach(readings.data(), static_cast<int>(readings.size()))) ++result_.examples;
    rig_.pause();
  }
  for (int r = 0; r < config.homing.runs; ++r) starts_.push_back(robot.random_free_pose(rig_.rng));

  // Chance's share, before any phase moves this robot: the same whatever
  // the learner.
  const ForwardModel none(1);  // exploration never consults the model
  result_.random_walk = drive(rig_, ModelPlanSource(none), ControlMode::explore, nullptr);
  PlannerParams planner = rig_.step.planner().params();
  planner.rewards.taught = &goal_;
  rig_.step.set_planner(planner);
  if (config.oracle) {
    twin_ = std::make_unique<Rig>(world, config, stream_seed(seed, Stream::homing_oracle));
    PlannerParams exact = oracle_planner(config, 2);
    exact.rewards.taught = &goal_;
    twin_->step.set_planner(exact);
    oracle_ = std::make_unique<OracleEngine>(twin_->sim.robot(), Rig::sonar_config(config), twin_->tracks.config(),
                                             kPeriodNs);
  }
}

HomingOutcome HomingTrial::drive(Rig& rig, const PlanSource& source, ControlMode mode,
                                 ExperimentProgress* progress) const {
  HomingOutcome out;
  Discard discard;
  // Exploration's random actions are a random walk; `evaluate` plans.
  const StepCommand command{mode, Goal::taught, mode == ControlMode::explore ? 1.0F : 0.0F};
  for (const Pose& start : starts_) {
    rig.teleport_to(start);
    HomingRun run;
    run.start = start;
    run.nearest_m = distance_m(start, result_.home);
    const std::uint64_t collisions = rig.sim.robot().collisions();
    for (int step = 0; step < config_.homing.steps; ++step) {
      rig.tick(source, command, discard);
      const double d = distance_m(rig.sim.robot().pose(), result_.home);
      run.nearest_m = std::min(run.nearest_m, d);
      if (run.arrived_step < 0 && d <= config_.homing.arrive_m) run.arrived_step = step + 1;
      if (progress != nullptr) ++progress->steps;
    }
    run.final_m = distance_m(rig.sim.robot().pose(), result_.home);
    run.collisions = rig.sim.robot().collisions() - collisions;
    out.runs.push_back(run);
    rig.pause();
  }
  return out;
}

void HomingTrial::phase(const PlanSource& learned, ExperimentProgress* progress) {
  result_.phases.push_back(drive(rig_, learned, ControlMode::evaluate, progress));
}

SeedHoming HomingTrial::finish(ExperimentProgress* progress) {
  if (oracle_) result_.oracle = drive(*twin_, OraclePlanSource(*oracle_), ControlMode::evaluate, progress);
  return result_;
}

}  // namespace corvid::sim
