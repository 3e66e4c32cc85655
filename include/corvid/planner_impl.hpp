// Template definitions of the planner's search (included by planner.hpp).
#pragma once

#include "corvid/encoding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace corvid {

namespace detail {

// Any function ModelInput -> ModelOutput: the context is the encoded
// history, completed with each candidate.
template <typename Predict>
struct FunctionEngine {
  const Predict& predict;
  using Context = ModelInput;
  Context context(const Frame& previous, const Frame& last) const {
    ModelInput input;
    encode_input_into(previous, last, MotorState{}, input);
    return input;
  }
  ModelOutput outcome(Context input, MotorState candidate) const {
    input(kInputSize - 2) = candidate.forward;
    input(kInputSize - 1) = candidate.turn;
    return predict(input);
  }
};

// The forward model itself: the history's share of the hidden layer is
// computed once per parent, each candidate adds only its two inputs.
struct ModelEngine {
  const ForwardModel& model;
  using Context = ForwardModel::HistoryActivation;
  Context context(const Frame& previous, const Frame& last) const {
    ModelInput input;
    encode_input_into(previous, last, MotorState{}, input);
    return model.history_activation(input);
  }
  ModelOutput outcome(const Context& history, MotorState candidate) const {
    return model.predict_from(history, candidate);
  }
};

}  // namespace detail

template <typename Predict>
Plan Planner::plan_with(const Predict& predict, const Frame& previous, const Frame& last, Goal goal, float epsilon,
                        Rng& rng) const {
  return plan_engine(detail::FunctionEngine<Predict>{predict}, previous, last, goal, epsilon, rng);
}

template <typename Engine, typename Context>
Frame Planner::outcome(const Engine& engine, const Context& context, const Frame& last, MotorState candidate) const {
  Frame next;
  next.timestamp_ms = last.timestamp_ms + params_.step_ms;
  next.motors = candidate;
  next.distances_m = decode_prediction(last.distances_m, engine.outcome(context, candidate));
  // A sensor that is not ok now is not trusted in the prediction either, so
  // the governor keeps treating it as an obstacle further down the tree.
  next.status = last.status;
  return next;
}

template <typename Engine>
float Planner::search(const Engine& engine, const Frame& previous, const Frame& last, int level, Goal goal,
                      int& leaves) const {
  const Clearance room = clearance(last.distances_m, last.status, params_.safety);
  const auto context = engine.context(previous, last);
  float best = -std::numeric_limits<float>::infinity();
  for (Action action : kAllActions) {
    const MotorState candidate = govern(apply_action(last.motors, action, params_.actions), room, params_.safety);
    const Frame next = outcome(engine, context, last, candidate);
    float value = static_cast<float>(level) * reward(goal, next.distances_m, params_.rewards);
    if (level < params_.depth) {
      value += search(engine, last, next, level + 1, goal, leaves);
    } else {
      ++leaves;
    }
    best = std::max(best, value);
  }
  return best;
}

template <typename Engine>
Plan Planner::plan_engine(const Engine& engine, const Frame& previous, const Frame& last, Goal goal, float epsilon,
                          Rng& rng) const {
  Plan result;
  const Clearance room = clearance(last.distances_m, last.status, params_.safety);
  const auto context = engine.context(previous, last);
  std::array<MotorState, kActionCount> candidates{};
  std::array<Frame, kActionCount> outcomes{};
  int best = -1;
  float best_total = -std::numeric_limits<float>::infinity();
  for (int i = 0; i < kActionCount; ++i) {
    const auto slot = static_cast<std::size_t>(i);
    candidates[slot] = govern(apply_action(last.motors, kAllActions[slot], params_.actions), room, params_.safety);
    outcomes[slot] = outcome(engine, context, last, candidates[slot]);
    float total = reward(goal, outcomes[slot].distances_m, params_.rewards);
    if (params_.depth > 1) {
      total += search(engine, last, outcomes[slot], 2, goal, result.leaves);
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
