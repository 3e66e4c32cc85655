// A survey of a world: what the room itself allows, before anything is
// learnt - each goal's reward over random free standing poses, how often
// the sonars hear no echo there, and what an untrained robot earns. It is
// what a world is calibrated on (never the learner's results).
#pragma once

#include "corvid/reward.hpp"
#include "corvid/sim/experiment.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace corvid::sim {

// Standing poses a survey visits unless told otherwise (corvid-sim survey
// --poses takes it as its default too).
constexpr int kSurveyPoses = 3000;

struct SurveyConfig {
  int poses = kSurveyPoses;
  std::uint64_t seed = 1;
  // The untrained robot: this many randomly initialised models (8 hidden
  // units, as phase 1), each evaluated on every goal for `untrained_steps`.
  int untrained_models = 3;
  int untrained_steps = 1000;
  ExperimentConfig experiment;  // the robot and its sonars
};

struct Distribution {
  double mean = 0.0, p10 = 0.0, p50 = 0.0, p90 = 0.0, max = 0.0;
};
Distribution distribution(std::vector<double> values);

struct SurveyResult {
  int poses = 0;
  std::array<Distribution, kGoalCount> reward;  // noise-free readings at standing poses
  double no_echo_share = 0.0;                   // of all readings at those poses
  std::array<double, kGoalCount> untrained_reward{};
};

SurveyResult survey_world(const World& world, const SurveyConfig& config);

}  // namespace corvid::sim
