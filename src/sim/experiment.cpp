#include "corvid/sim/experiment.hpp"

#include "corvid/dataset.hpp"
#include "corvid/encoding.hpp"
#include "corvid/sim/oracle.hpp"
#include "corvid/sim/training_threads.hpp"
#include "experiment_rig.hpp"
#include "homing_trial.hpp"
#include "teaching_trial.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>

namespace corvid::sim {

namespace {

Dataset pairs_of(const std::vector<ExperienceRecord>& frames, bool evaluation, const InputLayout& layout) {
  FilterParams filter;
  filter.drop_evaluation = !evaluation;
  filter.layout = layout;
  DatasetBuilder builder(filter);
  for (const auto& f : frames) builder.add(f);
  return builder.finish();
}

// What one plan costs with the learner's model, measured here and now (the
// figure the comparison lists; bench/ measures it properly).
double time_plan_step(const Planner& planner, const PlanSource& source, const Frame& last) {
  constexpr int kPlans = 2000;
  Rng rng(1);
  const Clearance room = clearance(last.distances_m, last.status, planner.params().safety);
  float sink = 0.0F;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kPlans; ++i) {
    sink += source
                .plan(planner, History{last, last, last}, room, kAllGoals[static_cast<std::size_t>(i % kGoalCount)],
                      0.0F, rng)
                .predicted_total;
  }
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  // Kept, so the plans cannot be optimised away.
  volatile float keep = sink;
  static_cast<void>(keep);
  return us / kPlans;
}

// The thesis's robot whatever the learner (its exploration and fault
// detection play no part in an evaluation, but they are not the oracle's),
// with the safety governor's settings of the run.
ExperimentConfig oracle_robot(const ExperimentConfig& config) {
  ExperimentConfig thesis = config;
  thesis.learner = LearnerConfig{};
  thesis.learner.safety = config.learner.safety;
  return thesis;
}

// The exact oracle's other planners (each depth asked for, then each
// held-action length), each on a twin of its own with its own noise: a row
// added or left out changes no other row, nor the depth-2 oracle's figures.
class OracleRows {
 public:
  OracleRows(const World& world, const ExperimentConfig& config, std::uint64_t seed) : config_(config) {
    const ExperimentConfig robot = oracle_robot(config);
    auto add = [&](int depth, int held_steps) {
      Row row{depth, held_steps, nullptr, nullptr};
      const auto key = static_cast<std::uint64_t>(held_steps > 0 ? 100 + held_steps : depth);
      row.rig = std::make_unique<Rig>(world, robot, stream_seed(seed, Stream::oracle_rows) + 7919U * key);
      row.rig->step.set_planner(oracle_planner(config, held_steps > 0 ? 2 : depth));
      row.engine = std::make_unique<OracleEngine>(row.rig->sim.robot(), Rig::sonar_config(config),
                                                  row.rig->tracks.config(), kPeriodNs);
      rows_.push_back(std::move(row));
    };
    for (int depth : config.oracle_depths) add(depth, 0);
    for (int held : config.oracle_held_steps) add(0, held);
  }

  // One goal from `start`, into the phase's rows.
  void evaluate(Goal goal, const Pose& start, PhaseResult& pr, ExperimentProgress* progress) {
    const auto slot = static_cast<std::size_t>(static_cast<int>(goal));
    std::size_t depths = 0, helds = 0;
    for (Row& row : rows_) {
      std::vector<OracleRow>& into = row.held_steps > 0 ? pr.oracle_held_action : pr.oracle_by_depth;
      const std::size_t k = row.held_steps > 0 ? helds++ : depths++;
      if (into.size() <= k) into.push_back({row.depth, row.held_steps, {}});
      into[k].goals[slot] = row.rig->evaluate(OraclePlanSource(*row.engine, row.held_steps), goal, start,
                                              config_.evaluation_steps, nullptr, progress);
    }
  }

 private:
  struct Row {
    int depth;
    int held_steps;  // > 0: no tree (depth 0 in its row), each action held
    std::unique_ptr<Rig> rig;
    std::unique_ptr<OracleEngine> engine;
  };
  const ExperimentConfig& config_;
  std::vector<Row> rows_;
};

}  // namespace

std::uint64_t protocol_steps(const ExperimentConfig& c) {
  const auto phases = static_cast<std::uint64_t>(c.phase_steps.size());
  const std::uint64_t evaluations = phases * kGoalCount * static_cast<std::uint64_t>(c.evaluation_steps);
  const int largest = c.generalization_pairs.empty() ? 0 : c.generalization_pairs.back();
  // An exploration log records whole runs, two frames of each without a
  // pair, and the filter drops the odd repeated reading: a few % more
  // steps than pairs.
  const auto exploration = static_cast<std::uint64_t>(1.03 * (c.test_log_pairs + largest));
  const auto homing = static_cast<std::uint64_t>(c.homing.runs) * static_cast<std::uint64_t>(c.homing.steps) *
                      (phases + 1U + (c.oracle ? 1U : 0U));
  // A random walk per goal, then two runs per goal and phase.
  const auto teaching = c.teach_programmed > 0 ? kGoalCount * (1U + 2U * phases) * c.evaluation_steps : 0U;
  return homing + teaching + static_cast<std::uint64_t>(c.phase_steps.empty() ? 0 : c.phase_steps.back()) +
         evaluations * (c.oracle ? 3U + c.oracle_depths.size() + c.oracle_held_steps.size() : 1U) + exploration;
}

ExplorationLog record_exploration(const World& world, const ExperimentConfig& config, std::uint64_t seed, int pairs,
                                  ExperimentProgress* progress, CollisionProbe* probe) {
  ExplorationLog log;
  if (pairs <= 0) return log;
  // The test and generalisation logs are the same for every learner under
  // comparison: the thesis's uniform exploration records them.
  // The governor is the robot's, not the learner's: its settings hold here.
  ExperimentConfig thesis = config;
  thesis.learner = LearnerConfig{};
  thesis.learner.safety = config.learner.safety;
  Rig rig(world, thesis, seed);
  rig.probe = probe;
  const ForwardModel unused(1);  // exploration never consults the model
  const StepCommand explore{ControlMode::explore, Goal::hold_distance, 1.0F};
  Collector collector;
  int counted = 0;
  // A run of n frames gives at most n - 2 pairs; short of the target
  // after a run, record another (bounded: a room where the robot cannot
  // move yields fewer pairs, not an endless loop).
  for (int run = 0; counted < pairs && run < 4 * (pairs / config.exploration_run_steps + 2); ++run) {
    rig.teleport();
    if (probe != nullptr) probe->restart();
    const std::size_t first = collector.frames.size();
    for (int s = 0; s < config.exploration_run_steps; ++s) {
      rig.tick(unused, explore, collector, &log.safety);
      Distances truth;
      for (int i = 0; i < kSensorCount; ++i) {
        truth(i) = reported_m(rig.sim.robot().last_true_range_m(i), rig.sonars.config());
      }
      log.truth.push_back(truth);
      if (progress != nullptr) ++progress->steps;
    }
    rig.pause();
    counted += static_cast<int>(
        pairs_of({collector.frames.begin() + static_cast<std::ptrdiff_t>(first), collector.frames.end()}, false, {})
            .size());
  }
  log.frames = std::move(collector.frames);
  // The same pairs for every learner, encoded as its models read them.
  log.data = pairs_of(log.frames, false, config.learner.inputs).head(pairs);
  return log;
}

SeedResult run_seed(const World& world, const ExperimentConfig& given, std::uint64_t seed,
                    ExperimentProgress* progress) {
  ExperimentConfig config = given;
  if (config.envelope) config.sim = draw_from_envelope(given.sim, seed);
  const auto wall_start = std::chrono::steady_clock::now();
  SeedResult result;
  result.seed = seed;
  if (config.envelope) result.envelope = config.sim;
  std::unique_ptr<ExperienceLogWriter> log;
  if (!config.log_directory.empty()) {
    auto opened = ExperienceLogWriter::open(config.log_directory, LogOptions{});
    if (opened) log = std::move(*opened);
  }

  std::ofstream probe_file;
  std::unique_ptr<CollisionProbe> probe;
  if (!config.collision_log_directory.empty()) {
    probe_file.open(config.collision_log_directory + "/collisions-seed-" + std::to_string(seed) + ".jsonl");
    probe = std::make_unique<CollisionProbe>(probe_file);
    probe->begin(seed, 0);
  }
  // The fixed test set of 7.5, recorded before anything is learnt.
  const ExplorationLog test_log = record_exploration(world, config, stream_seed(seed, Stream::test_log),
                                                     config.test_log_pairs, progress, probe.get());
  measure_yardstick(test_log, result);
  result.test_log_safety = test_log.safety;
  const Eigen::MatrixXf test_changes_m =
      test_log.data.size() > 0 ? true_changes_m(test_log) : Eigen::MatrixXf(kOutputSize, 0);

  Rig rig(world, config, seed);
  rig.probe = probe.get();
  std::unique_ptr<HomingTrial> homing;
  if (config.homing.runs > 0) homing = std::make_unique<HomingTrial>(world, config, seed);
  std::unique_ptr<TeachingTrial> teaching;
  if (config.teach_programmed > 0) teaching = std::make_unique<TeachingTrial>(world, config, seed, test_log.frames);
  std::unique_ptr<Rig> twin;  // the oracles' robot: the same room, its own noise
  std::unique_ptr<OracleRows> rows;
  std::unique_ptr<OracleEngine> oracle, oracle_clamped;
  if (config.oracle) {
    twin = std::make_unique<Rig>(world, oracle_robot(config), stream_seed(seed, Stream::oracle));
    rows = std::make_unique<OracleRows>(world, config, seed);
    const SabertoothConfig& tracks = twin->tracks.config();
    oracle = std::make_unique<OracleEngine>(twin->sim.robot(), Rig::sonar_config(config), tracks, kPeriodNs);
    oracle_clamped =
        std::make_unique<OracleEngine>(twin->sim.robot(), Rig::sonar_config(config), tracks, kPeriodNs, true);
  }
  double training_seconds = 0.0;
  const auto& wiring = config.learner.sensor_wiring;
  // The learner trains on pairs in its own wiring (identity: the thesis's).
  // The simulator has the memory to gather each set's pairs once per
  // training (bit for bit the same models as chunk by chunk, faster).
  auto trainer_of = [&](TrainParams train) {
    train = learner_training(config.learner, train);
    train.resident_pairs = std::numeric_limits<Eigen::Index>::max();
    return train;
  };
  // A model selection, or with `from` the warm start from it.
  auto timed_selection = [&](const Dataset& data, SelectionParams params, std::string what,
                             const ForwardModel* from = nullptr) {
    const auto start = std::chrono::steady_clock::now();
    const double cpu_start = thread_cpu_seconds();
    params.train = trainer_of(params.train);
    if (from != nullptr && config.learner.warm_initial_step > 0.0F) {
      params.train.rprop.initial_step = config.learner.warm_initial_step;
    }
    std::optional<Dataset> rewired;
    const Dataset& pairs = in_wiring(data, wiring, rewired);
    double helper_cpu_seconds = 0.0;
    TrainControl control;
    if (config.selection_threads > 1) {
      control.parallel = [&](int count, const std::function<void(int)>& run) {
        helper_cpu_seconds += run_on_threads(config.selection_threads, count, run);
      };
    }
    auto selected = from != nullptr ? retrain_model(pairs, *from, params, control)
                                    : select_model_growing(pairs, params, config.learner.hidden_max, control);
    if (selected) selected->model = unwired(selected->model, wiring);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    training_seconds += seconds;
    SelectionRecord record;
    record.what = std::move(what);
    record.seconds = seconds;
    record.cpu_seconds = thread_cpu_seconds() - cpu_start + helper_cpu_seconds;
    if (selected) {
      record.train_pairs = selected->train_pairs;
      record.validation_pairs = selected->validation_pairs;
      record.hidden = selected->model.hidden();
      record.runs = selected->table;
    }
    result.selections.push_back(std::move(record));
    return selected;
  };
  Rng model_rng(seed * 31U + 7U);
  const InputLayout& inputs = config.learner.inputs;
  ForwardModel model = ForwardModel::random(config.initial_hidden, model_rng, 0.5F, inputs);
  // Before any training an ensemble is as many random networks: the first
  // is the single model's, so one member is exactly the thesis's learner.
  ForwardEnsemble ensemble(model);
  while (ensemble.size() < config.learner.ensemble) {
    ensemble.add(ForwardModel::random(config.initial_hidden, model_rng, 0.5F, inputs));
  }
  const EnsemblePlanSource learned(ensemble);
  Collector experience(log.get());
  int trained_steps = 0;
  int hidden = config.initial_hidden;
  int pairs = 0;
  int model_pairs = 0;  // the pairs `model` was trained on (warm-start retrains it past enough)
  rig.teleport();
  for (std::size_t phase = 0; phase < config.phase_steps.size(); ++phase) {
    SafetyTally learning;  // the phase's own learning steps
    // Learning: explore up to the phase's total, then train on everything.
    const int target = config.phase_steps[phase];
    if (target > trained_steps) {
      rig.step.reset();
      StepCommand command;
      if (probe) probe->begin(seed, static_cast<int>(phase) + 1);
      while (trained_steps < target) {
        if (trained_steps < 100) {
          command.mode = ControlMode::explore;  // random actions, safety on
        } else {
          // Phases 3 and 4: half random actions, otherwise a goal redrawn
          // every 30 s, so the data is relevant to the tasks.
          command.mode = ControlMode::curriculum;
          command.epsilon = config.curriculum_epsilon;
          if ((trained_steps - 100) % config.goal_every_steps == 0) {
            command.goal = kAllGoals[rig.rng.below(kGoalCount)];
          }
        }
        rig.tick(learned, command, experience, &learning);
        ++trained_steps;
        if (progress != nullptr) ++progress->steps;
      }
      const Dataset data = pairs_of(experience.frames, false, config.learner.inputs);
      SelectionParams selection = config.selection;
      selection.seed = seed * 1000U + phase;
      const int warm_pairs = config.learner.warm_start_pairs;
      // A warm-starting learner is the robot's: its split stays over its life.
      selection.stable_split = warm_pairs > 0 && config.learner.stable_split;
      const bool warm = warm_pairs > 0 && model_pairs >= warm_pairs;
      auto selected = timed_selection(data, selection, "phase " + std::to_string(phase + 1), warm ? &model : nullptr);
      if (selected) {
        model_pairs = static_cast<int>(data.size());
        model = selected->model;
        hidden = model.hidden();
        ensemble = ForwardEnsemble(model);
        if (config.learner.ensemble > 1) {
          const auto start = std::chrono::steady_clock::now();
          EnsembleParams e;
          e.members = config.learner.ensemble;
          e.train = trainer_of(config.selection.train);
          e.seed = selection.seed * 7U + 3U;
          std::optional<Dataset> rewired;
          const ForwardEnsemble trained = train_ensemble(model, in_wiring(data, wiring, rewired), e);
          // Member 0 is `model` itself; the rest were trained in the wiring.
          for (int m = 1; m < trained.size(); ++m) ensemble.add(unwired(trained.member(m), wiring));
          training_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        }
        rig.step.model_changed();
      }
      pairs = static_cast<int>(data.size());
    }

    PhaseResult pr;
    pr.phase = static_cast<int>(phase) + 1;
    pr.training_steps = trained_steps;
    pr.training_pairs = pairs;
    pr.hidden = hidden;
    pr.ensemble = ensemble.size();
    pr.learning = learning;
    std::vector<ExperienceRecord> phase_frames;
    for (int g = 0; g < kGoalCount; ++g) {
      const auto slot = static_cast<std::size_t>(g);
      const Goal goal = kAllGoals[slot];
      const Pose start = rig.sim.robot().random_free_pose(rig.rng);
      if (probe) probe->begin(seed, static_cast<int>(phase) + 1);
      pr.goals[slot] = rig.evaluate(learned, goal, start, config.evaluation_steps, &phase_frames, progress);
      pr.collisions_per_1000_steps += pr.goals[slot].collisions_per_1000_steps / kGoalCount;
      pr.forward_blocked_share += pr.goals[slot].forward_blocked_share / kGoalCount;
      pr.contact_steps_per_1000 += pr.goals[slot].contact_steps_per_1000 / kGoalCount;
      pr.standing_still_share += pr.goals[slot].standing_still_share / kGoalCount;
      if (oracle) {
        pr.oracle[slot] =
            twin->evaluate(OraclePlanSource(*oracle), goal, start, config.evaluation_steps, nullptr, progress);
        pr.oracle_clamped[slot] =
            twin->evaluate(OraclePlanSource(*oracle_clamped), goal, start, config.evaluation_steps, nullptr, progress);
        rows->evaluate(goal, start, pr, progress);
      }
    }
    if (homing) homing->phase(learned, progress);
    if (teaching) teaching->phase(learned, progress);
    if (log) {
      for (const auto& f : phase_frames) log->append(f);
    }
    const Dataset evaluation_pairs = pairs_of(phase_frames, true, config.learner.inputs);
    pr.evaluation = evaluate_predictions(ensemble.predict_batch(evaluation_pairs.inputs, evaluation_pairs.layout),
                                         evaluation_pairs);
    const Eigen::MatrixXf predicted = ensemble.predict_batch(test_log.data.inputs, test_log.data.layout);
    pr.test_log = evaluate_predictions(predicted, test_log.data);
    // The model's outputs are never exactly 0 in practice: the thesis's
    // rule and the ceiling's agree on them.
    pr.test_log_by_change =
        direction_accuracy_by_change(predicted, test_log.data.targets, test_changes_m, ZeroPrediction::counts_half);
    result.phases.push_back(std::move(pr));
  }

  // Generalisation (thesis 7.5): growing training sets of exploration
  // pairs, each with the full model selection, all tested on the test log.
  const int largest = config.generalization_pairs.empty() ? 0 : config.generalization_pairs.back();
  if (largest > 0 && test_log.data.size() > 0) {
    const ExplorationLog training =
        record_exploration(world, config, stream_seed(seed, Stream::generalization_log), largest, progress);
    const auto order = shuffled_indices(training.data.size(), seed * 17U + 5U);
    for (int n : config.generalization_pairs) {
      if (n > training.data.size()) break;
      std::vector<Eigen::Index> pick(order.begin(), order.begin() + n);
      SelectionParams s = config.generalization_selection;
      // Its own stream: seed * 100 + n made seed 1's 200 pairs seed 2's 100.
      s.seed = stream_seed(seed, Stream::generalization_selection) + static_cast<std::uint64_t>(n);
      s.min_pairs = 4;
      auto selected = timed_selection(training.data.subset(pick), s, "generalization " + std::to_string(n));
      if (!selected) continue;
      result.generalization.push_back({n, selected->model.hidden(), evaluate_model(selected->model, test_log.data)});
    }
  }
  if (homing) result.homing = homing->finish(progress);
  if (teaching) result.teaching = teaching->result();
  if (log) log->sync();
  result.plan_step_us = time_plan_step(rig.step.planner(), learned, rig.step.last().record.frame);
  result.training_seconds = training_seconds;
  result.total_steps = rig.step.steps();
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (progress != nullptr) ++progress->seeds_done;
  return result;
}

}  // namespace corvid::sim
