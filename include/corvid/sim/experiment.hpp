// The thesis's experiment (chapter 6) on the simulated robot: learning
// phases at 0, 100, 1000 and 5000 training steps, each followed by an
// evaluation of the three goals, plus the generalisation analysis of 7.5.
#pragma once

#include "corvid/metrics.hpp"
#include "corvid/sim/robot.hpp"
#include "corvid/sim/world.hpp"
#include "corvid/trainer.hpp"

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace corvid::sim {

struct ExperimentConfig {
  std::vector<int> phase_steps{0, 100, 1000, 5000};  // total training steps before each evaluation
  int evaluation_steps = 1000;                       // per goal
  int goal_every_steps = 100;                        // curriculum: a new goal every 30 s
  float curriculum_epsilon = 0.5F;
  std::vector<int> generalization_pairs{50, 100, 200, 500, 1000, 2000, 5000};
  SelectionParams selection;                 // model selection after each phase
  SelectionParams generalization_selection;  // per training-set size
  SimConfig sim;
  int initial_hidden = 8;
  std::string log_directory;  // empty: frames are not logged
};

// The --quick protocol for tests and smoke runs: same phases, short
// evaluations and small model selections.
ExperimentConfig quick_experiment();
// The full protocol as corvid-sim runs it; restarts and max_iterations of
// the per-phase model selection when positive.
ExperimentConfig thesis_experiment(int restarts = 0, int max_iterations = 0);

struct GoalResult {
  RewardSummary reward;
  double collisions_per_1000_steps = 0.0;
};

struct PhaseResult {
  int phase = 0;
  int training_steps = 0;
  int training_pairs = 0;
  int hidden = 0;
  std::array<GoalResult, kGoalCount> goals;
  double collisions_per_1000_steps = 0.0;
  PredictionMetrics prediction;  // of the phase's model on its evaluation frames
};

struct GeneralizationResult {
  int training_pairs = 0;
  PredictionMetrics held_out;
};

struct SeedResult {
  std::uint64_t seed = 0;
  std::vector<PhaseResult> phases;
  std::vector<GeneralizationResult> generalization;
  double wall_seconds = 0.0;
  std::uint64_t total_steps = 0;
};

struct ExperimentProgress {
  std::atomic<std::uint64_t> steps{0};
  std::atomic<int> seeds_done{0};
};

SeedResult run_seed(const World& world, const ExperimentConfig& config, std::uint64_t seed,
                    ExperimentProgress* progress = nullptr);

// Steps one seed's protocol takes, for progress displays.
std::uint64_t protocol_steps(const ExperimentConfig& config);

}  // namespace corvid::sim
