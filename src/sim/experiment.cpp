#include "corvid/sim/experiment.hpp"

#include "corvid/control_step.hpp"
#include "corvid/dataset.hpp"
#include "corvid/drivers/sabertooth.hpp"
#include "corvid/drivers/srf02.hpp"
#include "corvid/experience_log.hpp"

#include <chrono>
#include <memory>

namespace corvid::sim {
namespace {

constexpr std::int64_t kPeriodNs = 300'000'000;

// Collects a step's records for training or evaluation, and logs them.
class Collector final : public StepRecorder {
 public:
  explicit Collector(ExperienceLogWriter* log) : log_(log) {}
  void record(const StepResult& r) override {
    frames.push_back(r.record);
    rewards.push_back(static_cast<double>(r.reward));
    if (log_ != nullptr) log_->append(r.record);
  }
  std::vector<ExperienceRecord> frames;
  std::vector<double> rewards;

 private:
  ExperienceLogWriter* log_;
};

struct Rig {
  SimulatedCorvid sim;
  Srf02Array sonars;
  Sabertooth tracks;
  SabertoothMotorDriver motors{tracks};
  ControlStep step;
  Rng rng;

  Rig(const World& world, const ExperimentConfig& config, std::uint64_t seed)
      : sim(world, config.sim, seed),
        sonars(sim.i2c(), sonar_config(config)),
        tracks(sim.serial(), tracks_config(config)),
        step(sonars, motors, sim.clock(), PlannerParams{}, seed * 7919U + 1U),
        rng(seed * 104729U + 3U) {
    sim.serial().open();
    tracks.start();
  }
  static Srf02ArrayConfig sonar_config(const ExperimentConfig& config) {
    Srf02ArrayConfig c;
    c.addresses = config.sim.addresses;
    return c;
  }
  static SabertoothConfig tracks_config(const ExperimentConfig& config) {
    SabertoothConfig c;
    c.address = config.sim.sabertooth_address;
    c.left_motor = config.sim.left_motor;
    return c;
  }
  // One 0.3 s step on the virtual clock, period kept as the daemon keeps it.
  void tick(const ForwardModel& model, const StepCommand& command, StepRecorder& recorder) {
    const std::int64_t start = sim.clock().now_ns();
    step.run(model, command, &recorder);
    sim.clock().sleep_until_ns(start + kPeriodNs);
  }
  void teleport() {
    step.stop();
    sim.robot().set_pose(sim.robot().random_free_pose(rng));
    step.reset();
  }
};

Dataset pairs_of(const std::vector<ExperienceRecord>& frames, bool evaluation) {
  FilterParams filter;
  filter.drop_evaluation = !evaluation;
  DatasetBuilder builder(filter);
  for (const auto& f : frames) builder.add(f);
  return builder.finish();
}

}  // namespace

ExperimentConfig quick_experiment() {
  ExperimentConfig c;
  c.evaluation_steps = 100;
  c.generalization_pairs = {50, 100, 200, 500, 1000};
  c.selection.hidden_sizes = {4, 8};
  c.selection.restarts = 1;
  c.selection.train.max_iterations = 600;
  c.generalization_selection = c.selection;
  return c;
}

ExperimentConfig thesis_experiment(int restarts, int max_iterations) {
  ExperimentConfig c;
  if (restarts > 0) c.selection.restarts = restarts;
  if (max_iterations > 0) c.selection.train.max_iterations = max_iterations;
  // The generalisation curve needs a model per training-set size, not the
  // best of eight: three sizes keep it to seconds.
  c.generalization_selection.hidden_sizes = {4, 8, 12};
  c.generalization_selection.restarts = 1;
  c.generalization_selection.train.max_iterations = c.selection.train.max_iterations;
  return c;
}

std::uint64_t protocol_steps(const ExperimentConfig& c) {
  const auto phases = static_cast<std::uint64_t>(c.phase_steps.size());
  return static_cast<std::uint64_t>(c.phase_steps.empty() ? 0 : c.phase_steps.back()) +
         phases * kGoalCount * static_cast<std::uint64_t>(c.evaluation_steps);
}

SeedResult run_seed(const World& world, const ExperimentConfig& config, std::uint64_t seed,
                    ExperimentProgress* progress) {
  const auto wall_start = std::chrono::steady_clock::now();
  SeedResult result;
  result.seed = seed;
  std::unique_ptr<ExperienceLogWriter> log;
  if (!config.log_directory.empty()) {
    auto opened = ExperienceLogWriter::open(config.log_directory, LogOptions{});
    if (opened) log = std::move(*opened);
  }
  Rig rig(world, config, seed);
  Rng model_rng(seed * 31U + 7U);
  ForwardModel model = ForwardModel::random(config.initial_hidden, model_rng);
  Collector experience(log.get());
  Collector evaluation_log(log.get());
  int trained_steps = 0;
  int hidden = config.initial_hidden;
  int pairs = 0;
  rig.teleport();

  for (std::size_t phase = 0; phase < config.phase_steps.size(); ++phase) {
    // Learning: explore up to the phase's total, then train on everything.
    const int target = config.phase_steps[phase];
    if (target > trained_steps) {
      rig.step.reset();
      StepCommand command;
      while (trained_steps < target) {
        if (trained_steps < 100) {
          command.mode = ControlMode::explore;  // motor babbling, safety on
        } else {
          // Phases 3 and 4: half random actions, otherwise a goal redrawn
          // every 30 s, so the data is relevant to the tasks.
          command.mode = ControlMode::curriculum;
          command.epsilon = config.curriculum_epsilon;
          if ((trained_steps - 100) % config.goal_every_steps == 0) {
            command.goal = kAllGoals[rig.rng.below(kGoalCount)];
          }
        }
        rig.tick(model, command, experience);
        ++trained_steps;
        if (progress != nullptr) ++progress->steps;
      }
      const Dataset data = pairs_of(experience.frames, false);
      SelectionParams selection = config.selection;
      selection.seed = seed * 1000U + phase;
      auto selected = select_model(data, selection);
      if (selected) {
        model = selected->model;
        hidden = model.hidden();
      }
      pairs = static_cast<int>(data.size());
    }

    PhaseResult pr;
    pr.phase = static_cast<int>(phase) + 1;
    pr.training_steps = trained_steps;
    pr.training_pairs = pairs;
    pr.hidden = hidden;
    std::vector<ExperienceRecord> phase_frames;
    std::uint64_t phase_collisions = 0;
    for (int g = 0; g < kGoalCount; ++g) {
      rig.teleport();
      Collector eval(nullptr);
      const std::uint64_t collisions_before = rig.sim.robot().collisions();
      StepCommand command{ControlMode::evaluate, kAllGoals[static_cast<std::size_t>(g)], 0.0F};
      for (int s = 0; s < config.evaluation_steps; ++s) {
        rig.tick(model, command, eval);
        if (progress != nullptr) ++progress->steps;
      }
      const std::uint64_t collisions = rig.sim.robot().collisions() - collisions_before;
      phase_collisions += collisions;
      GoalResult& gr = pr.goals[static_cast<std::size_t>(g)];
      // The first two steps have no history to plan from.
      gr.reward = summarize(std::vector<double>(eval.rewards.begin() + std::min<std::size_t>(2, eval.rewards.size()),
                                                eval.rewards.end()));
      gr.collisions_per_1000_steps = 1000.0 * static_cast<double>(collisions) / config.evaluation_steps;
      for (const auto& f : eval.frames) {
        phase_frames.push_back(f);
        if (log) log->append(f);
      }
      // Evaluation runs are separate runs: a gap keeps them apart.
      rig.sim.clock().sleep_until_ns(rig.sim.clock().now_ns() + 10 * kPeriodNs);
    }
    pr.collisions_per_1000_steps =
        1000.0 * static_cast<double>(phase_collisions) / (kGoalCount * config.evaluation_steps);
    pr.prediction = evaluate_model(model, pairs_of(phase_frames, true));
    if (phase + 1 == config.phase_steps.size()) evaluation_log.frames = phase_frames;
    result.phases.push_back(pr);
  }

  // Generalisation (thesis 7.5): more training pairs, held-out pairs from
  // the last evaluation (never trained on).
  const Dataset all = pairs_of(experience.frames, false);
  const Dataset held_out = pairs_of(evaluation_log.frames, true);
  const auto order = shuffled_indices(all.size(), seed * 17U + 5U);
  for (int n : config.generalization_pairs) {
    if (n > all.size() || held_out.size() == 0) break;
    std::vector<Eigen::Index> pick(order.begin(), order.begin() + n);
    SelectionParams s = config.generalization_selection;
    s.seed = seed * 100U + static_cast<std::uint64_t>(n);
    s.min_pairs = 4;
    auto selected = select_model(all.subset(pick), s);
    if (!selected) continue;
    result.generalization.push_back({n, evaluate_model(selected->model, held_out)});
  }
  if (log) log->sync();
  result.total_steps = rig.step.steps();
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (progress != nullptr) ++progress->seeds_done;
  return result;
}

}  // namespace corvid::sim
