// The thesis's experiment (chapter 6) on the simulated robot: learning
// phases at 0, 100, 1000 and 5000 training steps, each followed by an
// evaluation of the three goals - by the learned model and by the oracle
// (the limit of the architecture) from the same start poses - and the
// predictor tests of 7.5 on a fixed test log of 10000 exploration pairs.
#pragma once

#include "corvid/control_step.hpp"
#include "corvid/ensemble.hpp"
#include "corvid/metrics.hpp"
#include "corvid/sim/envelope.hpp"
#include "corvid/sim/homing.hpp"
#include "corvid/sim/robot.hpp"
#include "corvid/sim/safety_tally.hpp"
#include "corvid/sim/teaching.hpp"
#include "corvid/sim/world.hpp"
#include "corvid/trainer.hpp"

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace corvid::sim {

// The learner under test: the thesis's, or one with the options beyond it.
// Written as a name: `thesis`, or options joined by '+', e.g.
// `ensemble+risk=0.5+depth=3+disagreement` (learner_from_name).
struct LearnerConfig {
  std::string name = "thesis";
  ExplorationParams exploration;  // how exploring steps choose
  int ensemble = 1;               // members; 1 is the thesis's single model
  float spread_penalty = 0.0F;    // lambda: reward - lambda x spread per leaf
  int depth = 2;
  std::array<float, kMaxPlanDepth> level_weights{1.0F, 2.0F, 3.0F, 4.0F};
  bool fault_detection = false;
  FaultDetectionParams detection;  // its settings, when on
  // Thesis 8.2, "if the sensors would be switched around": the learner's
  // slot i is wired to sonar sensor_wiring[i], and the configuration's
  // positions are permuted to match, so safety and rewards still know
  // where each sonar is. Only the learner sees the other order: it trains
  // on pairs in that order, and plans through the same network with its
  // weights read back in the robot's order (an identical function).
  std::array<int, kSensorCount> sensor_wiring{0, 1, 2, 3, 4, 5, 6, 7};
  // The safety governor's settings (corvid-sim's --memory-* options).
  SafetyParams safety;
  // The RPROP rule of every training (`irprop-`: the original's Encog).
  RpropVariant rprop = RpropVariant::irprop_plus;
  // What the forward model reads (issue 23): the thesis's 22 inputs, or
  // those and the per-sonar change S(t) - S(t-1) in the output's units.
  InputLayout inputs;
  // What every training minimises (issue 23): the thesis's squared error,
  // or the Huber or absolute loss (trainer.hpp).
  Loss loss;
  // Beyond the thesis (issue 23): while model selection picks the largest
  // size of its grid, it tries larger ones up to this; 0 keeps the grid.
  int hidden_max = 0;
  // Beyond the thesis (issue 23): once the model in use was chosen on at
  // least this many pairs, each phase retrains it (retrain_model: its
  // size, from its weights) instead of selecting among fresh networks; 0:
  // never. A size chosen on the first few dozen pairs is too small to
  // keep for life (phase 2's 49 pairs chose 2 hidden units).
  int warm_start_pairs = 0;
  // A warm-starting learner's pairs keep their side, training or
  // validation, for its whole life (SelectionParams::stable_split); false:
  // the seeded shuffle of each phase, as before issue 38.
  bool stable_split = true;
  // A warm start's first RPROP step (0: the thesis's 0.1, sized for fresh
  // random weights, which moves every weight of a good start by 0.1).
  float warm_initial_step = 0.0F;
};
Result<LearnerConfig> learner_from_name(const std::string& name);
// The names --compare knows, with what each means (for --help and docs).
const char* learner_options_help();

PlannerParams planner_params(const LearnerConfig& learner);
// `train` with the learner's RPROP rule and loss.
TrainParams learner_training(const LearnerConfig& learner, TrainParams train);
// The pairs in the learner's wiring, and a network trained on them read
// back in the robot's order.
Dataset wired(const Dataset& data, const std::array<int, kSensorCount>& wiring);
// `data` itself in the robot's own wiring (the thesis's), else its rewired
// copy kept in `storage`: most runs need no copy of the pairs.
const Dataset& in_wiring(const Dataset& data, const std::array<int, kSensorCount>& wiring,
                         std::optional<Dataset>& storage);
ForwardModel unwired(const ForwardModel& model, const std::array<int, kSensorCount>& wiring);
StepOptions step_options(const LearnerConfig& learner);

struct ExperimentConfig {
  LearnerConfig learner;
  std::vector<int> phase_steps{0, 100, 1000, 5000};  // total training steps before each evaluation
  int evaluation_steps = 1000;                       // per goal
  int goal_every_steps = 100;                        // curriculum: a new goal every 30 s
  float curriculum_epsilon = 0.5F;
  // Thesis 7.5: "the testing set always consisted of 10000 data pairs".
  // Recorded by exploration (random actions, safety on) with its own start
  // poses and random stream; never trained on.
  int test_log_pairs = 10000;
  // Exploration logs start from a new random pose this often (so they
  // cover the room, not one corner of it).
  int exploration_run_steps = 500;
  // Training-set sizes of the generalisation analysis, drawn from an
  // exploration log of its own (as many pairs as the largest size).
  std::vector<int> generalization_pairs{50, 100, 200, 500, 1000, 2000, 5000, 10000};
  SelectionParams selection;                 // model selection after each phase
  SelectionParams generalization_selection;  // per training-set size
  // Threads a model selection's trainings run on (run_on_threads): the
  // same models and figures on any number; one seed alone finishes sooner.
  int selection_threads = 1;
  bool oracle = true;  // evaluate the oracles after each phase too
  // More of the exact oracle, each its own row (PhaseResult): the
  // thesis's planner with a perfect model is depth 2 (`oracle`, the one
  // the gain share is measured against); these show what a better
  // planner could reach with one. Trees deeper than 2, and each action
  // held for H steps (Planner::plan_held). Depth 4 (625 leaves) costs
  // about as much as the rest of a seed without generalisation: asked for.
  // Held for 4 steps, as far ahead as depth 4 on 20 predictions a step,
  // costs little: run by default.
  std::vector<int> oracle_depths;
  std::vector<int> oracle_held_steps{4};
  SimConfig sim;
  // Each seed's tracks and sonars drawn from the envelope (envelope.hpp)
  // instead of `sim`'s: the nominal model stays the default.
  bool envelope = false;
  int initial_hidden = 8;
  std::string log_directory;  // empty: frames are not logged
  // Where each seed's collision diagnosis goes (collision_probe.hpp):
  // collisions-seed-N.jsonl, a line per collision. Empty: none.
  std::string collision_log_directory;
  // A place taught at the start, homed to after each phase (homing.hpp).
  HomingConfig homing;
  // Each programmed goal also taught by this many examples and pursued so
  // after every phase (teaching.hpp), at most kMaxTaughtExamples. 0: not.
  int teach_programmed = 0;
};

// The --quick protocol for tests and smoke runs: same phases, short
// evaluations and logs, small model selections.
ExperimentConfig quick_experiment();
// The oracle's planner: the thesis's at `depth` (equation 1's weights
// 1, 2, 3, 4), with the robot's safety governor (the learner's settings).
PlannerParams oracle_planner(const ExperimentConfig& config, int depth);
// The full protocol: the thesis's model selection (2, 4, ..., 16 hidden
// units, three restarts, best on validation) after each phase and for each
// generalisation size. restarts and max_iterations override when positive.
ExperimentConfig thesis_experiment(int restarts = 0, int max_iterations = 0);

struct GoalResult {
  RewardSummary reward;
  double collisions_per_1000_steps = 0.0;
  double forward_blocked_share = 0.0;  // steps on which the governor allowed no forward motion
  // Steps that ended with the footprint touching something: a collision
  // that the robot keeps pushing into counts once above, every step here.
  double contact_steps_per_1000 = 0.0;
  // Steps on which the robot neither moved nor turned (kStandingStill_m,
  // kStandingStill_rad): a governor that blocks everything scores zero
  // collisions, and this is where it shows.
  double standing_still_share = 0.0;
  // Every step, with impact speeds, the nearest approach, the longest
  // standstill.
  SafetyTally safety;
  Pose start;
  std::vector<Pose> path;           // the true pose at each step (the robot itself never knows it)
  std::vector<Vec2> collisions_at;  // where each collision happened
  std::vector<Vec2> contact_at;     // where each step in contact ended
  std::vector<Vec2> blocked_at;     // where each forward-blocked step ended
};

// One of the exact oracle's planners: a tree of `depth` levels, or with
// `held_steps` > 0 each action held for that many steps.
struct OracleRow {
  int depth = 2;
  int held_steps = 0;
  std::array<GoalResult, kGoalCount> goals;
};

struct PhaseResult {
  int phase = 0;
  int training_steps = 0;
  int training_pairs = 0;
  int hidden = 0;
  int ensemble = 1;  // members the phase's model has
  // The steps driven to learn this phase's model (exploration, then the
  // curriculum), counted as the evaluations are; none when the phase
  // drove no more than the one before.
  SafetyTally learning;
  std::array<GoalResult, kGoalCount> goals;
  // From the same start poses: the oracle engine with exact predictions,
  // and with predictions clamped to the model's output range (+-10 cm).
  // Both with the thesis's planner (depth 2, equation 1's weights 1, 2),
  // whatever the learner's: one yardstick for every learner.
  std::array<GoalResult, kGoalCount> oracle;
  std::array<GoalResult, kGoalCount> oracle_clamped;
  // The exact oracle with other planners (ExperimentConfig::oracle_depths,
  // oracle_held_steps), in the order asked for; depth 2 is `oracle`.
  std::vector<OracleRow> oracle_by_depth;
  std::vector<OracleRow> oracle_held_action;
  // Means over the goals' evaluations (each goal's own are in `goals`).
  double collisions_per_1000_steps = 0.0;
  double forward_blocked_share = 0.0;
  double contact_steps_per_1000 = 0.0;
  double standing_still_share = 0.0;
  PredictionMetrics evaluation;  // the phase's model on its own goal-driven evaluation frames
  PredictionMetrics test_log;    // the phase's model on the seed's 10000-pair test log
  // Its direction accuracy by the size of each reading's true change.
  DirectionByChange test_log_by_change;
};

struct GeneralizationResult {
  int training_pairs = 0;
  int hidden = 0;
  PredictionMetrics test_log;
};

// One model selection of a seed: after a learning phase or for a
// generalisation size, with every training's stopping iteration and reason.
struct SelectionRecord {
  std::string what;  // "phase 3", "generalization 500"
  Eigen::Index train_pairs = 0;
  Eigen::Index validation_pairs = 0;
  int hidden = 0;            // the chosen size
  double seconds = 0.0;      // wall
  double cpu_seconds = 0.0;  // of this thread
  std::vector<SelectionEntry> runs;
  int at_cap() const;  // trainings the iteration cap stopped
};

struct SeedResult {
  std::uint64_t seed = 0;
  std::vector<PhaseResult> phases;
  std::vector<GeneralizationResult> generalization;
  // The noise-free next reading from the noisy last one (what the model
  // sees), scored by the thesis's rule: an output of exactly 0 - the next
  // reading's truth equal to the last noisy reading, common with whole
  // centimetres - scores nothing. Kept as it was; it is not a ceiling.
  PredictionMetrics oracle_test_log;
  // The yardstick: what a predictor that also knows the noise-free
  // readings can score against the noisy target the model is tested on.
  // `ceiling_test_log` predicts truth[next] - noisy[last] (the best guess
  // of the noisy change under zero-mean independent noise: the noisy next
  // reading scatters around truth[next], and the change starts from the
  // noisy last reading the model has as input) and counts a 0 half; no
  // predictor of the noisy target does better on average.
  // `true_change_test_log` knows both noise-free readings and predicts
  // truth[next] - truth[last], 0 counting half: below the ceiling, as it
  // ignores the noise already in the last reading.
  PredictionMetrics ceiling_test_log;
  PredictionMetrics true_change_test_log;
  // By the size of the true change: "no change" (0, half right: chance) and
  // the ceiling's predictor.
  DirectionByChange naive_by_change;
  DirectionByChange ceiling_by_change;
  // The steps driven to record the test log (uniform exploration).
  SafetyTally test_log_safety;
  // The seed's robot, when drawn from the envelope (ExperimentConfig::envelope).
  std::optional<SimConfig> envelope;
  std::optional<SeedHoming> homing;      // when the protocol homes
  std::optional<SeedTeaching> teaching;  // when the protocol teaches the programmed goals
  double wall_seconds = 0.0;
  double training_seconds = 0.0;  // of wall_seconds: model selections
  std::vector<SelectionRecord> selections;
  double plan_step_us = 0.0;  // the last phase's model: one plan, on this machine
  std::uint64_t total_steps = 0;
};

struct ExperimentProgress {
  std::atomic<std::uint64_t> steps{0};
  std::atomic<int> seeds_done{0};
};

SeedResult run_seed(const World& world, const ExperimentConfig& config, std::uint64_t seed,
                    ExperimentProgress* progress = nullptr);

// Steps one seed's protocol takes, for progress displays (approximate).
std::uint64_t protocol_steps(const ExperimentConfig& config);

// Exploration (random actions, safety governed) from random start poses
// until the frames give `pairs` training pairs; `truth[i]` is frame i's
// readings without noise, as the driver would have reported them.
struct ExplorationLog {
  std::vector<ExperienceRecord> frames;
  std::vector<Distances> truth;
  Dataset data;        // exactly `pairs` pairs (fewer only if the room allows no more)
  SafetyTally safety;  // the steps driven to record it
};
// `probe`, if given, is told of every step (phase 0 of its log).
class CollisionProbe;
ExplorationLog record_exploration(const World& world, const ExperimentConfig& config, std::uint64_t seed, int pairs,
                                  ExperimentProgress* progress = nullptr, CollisionProbe* probe = nullptr);

// The outputs a perfect reader of the next frame would give for each pair
// of `log.data` (8 x N, encoded as a model's): truth[next] - noisy[last].
Eigen::MatrixXf noise_free_outputs(const ExplorationLog& log);
// Each pair's change between the noise-free readings, truth[next] -
// truth[last], in metres (8 x N, unclamped).
Eigen::MatrixXf true_changes_m(const ExplorationLog& log);
// The seed's yardstick figures on its test log (SeedResult's ceiling,
// true change, naive and ceiling by change).
void measure_yardstick(const ExplorationLog& test_log, SeedResult& result);

}  // namespace corvid::sim
