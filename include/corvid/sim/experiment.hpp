// The thesis's experiment (chapter 6) on the simulated robot: learning
// phases at 0, 100, 1000 and 5000 training steps, each followed by an
// evaluation of the three goals - by the learned model and by the oracle
// (the limit of the architecture) from the same start poses - and the
// predictor tests of 7.5 on a fixed test log of 10000 exploration pairs.
#pragma once

#include "corvid/control_step.hpp"
#include "corvid/ensemble.hpp"
#include "corvid/metrics.hpp"
#include "corvid/sim/robot.hpp"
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
  // What the forward model reads (issue 23): the thesis's 22 inputs, or
  // those and the per-sonar change S(t) - S(t-1) in the output's units.
  InputLayout inputs;
  // Beyond the thesis (issue 23): while model selection picks the largest
  // size of its grid, it tries larger ones up to this; 0 keeps the grid.
  int hidden_max = 0;
};
Result<LearnerConfig> learner_from_name(const std::string& name);
// The names --compare knows, with what each means (for --help and docs).
const char* learner_options_help();

PlannerParams planner_params(const LearnerConfig& learner);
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
  bool oracle = true;                        // evaluate the oracles after each phase too
  SimConfig sim;
  int initial_hidden = 8;
  std::string log_directory;  // empty: frames are not logged
};

// The --quick protocol for tests and smoke runs: same phases, short
// evaluations and logs, small model selections.
ExperimentConfig quick_experiment();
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
  Pose start;
  std::vector<Pose> path;           // the true pose at each step (the robot itself never knows it)
  std::vector<Vec2> collisions_at;  // where each collision happened
  std::vector<Vec2> contact_at;     // where each step in contact ended
  std::vector<Vec2> blocked_at;     // where each forward-blocked step ended
};

// Less than this in a step (0.3 s) is standing still: under 2 % of full
// speed, and under a degree of turn.
inline constexpr double kStandingStill_m = 0.002;
inline constexpr double kStandingStill_rad = 0.017;
inline bool standing_still(const Pose& before, const Pose& after) {
  const double turn = after.heading - before.heading;
  return std::hypot(after.x - before.x, after.y - before.y) < kStandingStill_m &&
         std::fabs(std::atan2(std::sin(turn), std::cos(turn))) < kStandingStill_rad;
}

struct PhaseResult {
  int phase = 0;
  int training_steps = 0;
  int training_pairs = 0;
  int hidden = 0;
  int ensemble = 1;  // members the phase's model has
  std::array<GoalResult, kGoalCount> goals;
  // From the same start poses: the oracle engine with exact predictions,
  // and with predictions clamped to the model's output range (+-10 cm).
  std::array<GoalResult, kGoalCount> oracle;
  std::array<GoalResult, kGoalCount> oracle_clamped;
  // Means over the goals' evaluations (each goal's own are in `goals`).
  double collisions_per_1000_steps = 0.0;
  double forward_blocked_share = 0.0;
  double contact_steps_per_1000 = 0.0;
  double standing_still_share = 0.0;
  PredictionMetrics evaluation;  // the phase's model on its own goal-driven evaluation frames
  PredictionMetrics test_log;    // the phase's model on the seed's 10000-pair test log
};

struct GeneralizationResult {
  int training_pairs = 0;
  int hidden = 0;
  PredictionMetrics test_log;
};

struct SeedResult {
  std::uint64_t seed = 0;
  std::vector<PhaseResult> phases;
  std::vector<GeneralizationResult> generalization;
  // A perfect, noise-free reading of the next frame clamped to the model's
  // output range, against the test log: the ceiling sensor noise leaves.
  PredictionMetrics oracle_test_log;
  double wall_seconds = 0.0;
  double training_seconds = 0.0;  // of wall_seconds: model selections
  double plan_step_us = 0.0;      // the last phase's model: one plan, on this machine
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
  Dataset data;  // exactly `pairs` pairs (fewer only if the room allows no more)
};
ExplorationLog record_exploration(const World& world, const ExperimentConfig& config, std::uint64_t seed, int pairs,
                                  ExperimentProgress* progress = nullptr);

// The outputs a perfect reader of the next frame would give for each pair
// of `log.data` (8 x N, encoded as a model's).
Eigen::MatrixXf noise_free_outputs(const ExplorationLog& log);

}  // namespace corvid::sim
