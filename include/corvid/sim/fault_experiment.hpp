// How well the forward model's residuals reveal a sick sonar
// (fault_detection.hpp), on the simulated robot: a model learnt as in the
// thesis's phases, then a long fault-free run (false alarms) and injected
// faults (detection delay): an offset of +40 cm, a reading frozen at its
// current value while the robot moves, two sonars' wires swapped.
#pragma once

#include "corvid/sim/experiment.hpp"

#include <string>
#include <vector>

namespace corvid::sim {

enum class SonarFault : std::uint8_t { offset, frozen, swapped };
const char* to_string(SonarFault fault);

struct FaultExperimentConfig {
  ExperimentConfig experiment;    // world, selection, curriculum; its learner's fault detection is switched on
  int learning_steps = 5000;      // before the model is trained (the thesis's phase 4)
  int fault_free_steps = 100000;  // for false alarms
  int trials_per_fault = 16;      // each on a sonar drawn at random
  int observe_steps = 300;        // after injection, at most (90 s)
  int recover_steps = 200;        // fault cleared, before the next trial
  float offset_cm = 40.0F;
  FaultDetectionParams detection;  // enabled whatever it says
};

struct FaultTrial {
  SonarFault fault = SonarFault::offset;
  int sonar = 0;               // the faulty one (for swapped: the first of the pair)
  int other = -1;              // swapped: the second
  int delay_steps = -1;        // to the first suspect (or stuck) status on a faulty sonar; -1: not detected
  bool by_stuck_rule = false;  // the control step's exact-repeat rule saw it first
  bool cleared = false;        // suspect status gone by the end of the recovery
};

struct FaultExperimentResult {
  std::uint64_t seed = 0;
  int fault_free_steps = 0;
  int false_alarm_episodes = 0;  // suspect episodes on the fault-free run
  double false_alarms_per_hour = 0.0;
  int suspect_steps = 0;  // sonar-steps spent suspect on the fault-free run
  std::vector<FaultTrial> trials;
};

FaultExperimentResult run_fault_experiment(const World& world, const FaultExperimentConfig& config, std::uint64_t seed);

}  // namespace corvid::sim
