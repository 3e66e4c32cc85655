// Template definitions of the planner's search (included by planner.hpp).
#pragma once

#include "corvid/encoding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace corvid {

template <typename Predict>
Frame Planner::outcome(const Predict& predict, const Frame& previous, const Frame& last, MotorState candidate) const {
  ModelInput input;
  encode_input_into(previous, last, candidate, input);
  Frame next;
  next.timestamp_ms = last.timestamp_ms + params_.step_ms;
  next.motors = candidate;
  next.distances_m = decode_prediction(last.distances_m, predict(input));
  // A sensor that is not ok now is not trusted in the prediction either, so
  // the governor keeps treating it as an obstacle further down the tree.
  next.status = last.status;
  return next;
}

template <typename Predict>
inline float Planner::search(const Predict& predict, const Frame& previous, const Frame& last, int level, Goal goal,
                             int& leaves) const {
  const Clearance room = clearance(last.distances_m, last.status, params_.safety);
  float best = -std::numeric_limits<float>::infinity();
  for (Action action : kAllActions) {
    const MotorState candidate = govern(apply_action(last.motors, action, params_.actions), room, params_.safety);
    const Frame next = outcome(predict, previous, last, candidate);
    float value = static_cast<float>(level) * reward(goal, next.distances_m, params_.rewards);
    if (level < params_.depth) {
      value += search(predict, last, next, level + 1, goal, leaves);
    } else {
      ++leaves;
    }
    best = std::max(best, value);
  }
  return best;
}

template <typename Predict>
Plan Planner::plan_with(const Predict& predict, const Frame& previous, const Frame& last, Goal goal, float epsilon,
                        Rng& rng) const {
  Plan result;
  const Clearance room = clearance(last.distances_m, last.status, params_.safety);
  std::array<MotorState, kActionCount> candidates{};
  std::array<Frame, kActionCount> outcomes{};
  int best = -1;
  float best_total = -std::numeric_limits<float>::infinity();
  for (int i = 0; i < kActionCount; ++i) {
    const auto slot = static_cast<std::size_t>(i);
    candidates[slot] = govern(apply_action(last.motors, kAllActions[slot], params_.actions), room, params_.safety);
    outcomes[slot] = outcome(predict, previous, last, candidates[slot]);
    float total = reward(goal, outcomes[slot].distances_m, params_.rewards);
    if (params_.depth > 1) {
      total += search(predict, last, outcomes[slot], 2, goal, result.leaves);
    } else {
      ++result.leaves;
    }
    result.action_totals[slot] = total;
    // A NaN never compares greater, so a broken model cannot win here.
    if (std::isfinite(total) && total > best_total) {
      best_total = total;
      best = i;
    }
  }

  if (epsilon > 0.0F && rng.uniform() < epsilon) {
    best = static_cast<int>(rng.below(kActionCount));
    result.explored = true;
  } else if (best < 0) {
    // No finite score: the model is broken. Stop rather than guess.
    result.model_failed = true;
    result.action = Action::hold;
    result.motors = MotorState{};
    result.predicted_total = 0.0F;
    result.predicted_next_m = last.distances_m;
    return result;
  }
  const auto chosen = static_cast<std::size_t>(best);
  result.action = kAllActions[chosen];
  result.motors = candidates[chosen];
  result.predicted_next_m = outcomes[chosen].distances_m;
  result.predicted_reward = reward(goal, outcomes[chosen].distances_m, params_.rewards);
  result.predicted_total = result.action_totals[chosen];
  return result;
}

}  // namespace corvid
