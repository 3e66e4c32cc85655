// The protocols (the thesis's, the quick one the tests use), the oracle's
// planner, and how many of a selection's trainings the iteration cap stopped.
#include "corvid/sim/experiment.hpp"

namespace corvid::sim {

int SelectionRecord::at_cap() const {
  int n = 0;
  for (const auto& e : runs) n += e.stop == StopReason::iteration_cap ? 1 : 0;
  return n;
}

ExperimentConfig quick_experiment() {
  ExperimentConfig c;
  c.evaluation_steps = 100;
  c.test_log_pairs = 1000;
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
  // Thesis 7.5: each size trained with 2, 4, ..., 16 hidden units, three
  // times each, the best shown - the same selection as after each phase.
  c.generalization_selection = c.selection;
  return c;
}

PlannerParams oracle_planner(const ExperimentConfig& config, int depth) {
  LearnerConfig thesis;
  thesis.safety = config.learner.safety;
  PlannerParams p = planner_params(thesis);
  p.depth = depth;
  return p;
}

}  // namespace corvid::sim
