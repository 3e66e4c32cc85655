// Template definitions of the planner's search (included by planner.hpp).
#pragma once

#include "corvid/encoding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace corvid {

namespace detail {

// Engines predict from the sensorimotor history alone and keep no state of
// their own per node of the tree.
struct NoState {};

// Any function ModelInput -> ModelOutput: the context is the encoded
// history, completed with each candidate.
template <typename Predict>
struct FunctionEngine {
  const Predict& predict;
  using State = NoState;
  using Context = ModelInput;
  State root() const { return {}; }
  Context context(const Frame& previous, const Frame& last, const State&) const {
    ModelInput input;
    encode_input_into(previous, last, MotorState{}, input);
    return input;
  }
  ModelOutput outcome(Context input, MotorState candidate, State&) const {
    input(kInputSize - 2) = candidate.forward;
    input(kInputSize - 1) = candidate.turn;
    return predict(input);
  }
};

// The forward model itself: the history's share of the hidden layer is
// computed once per parent, each candidate adds only its two inputs.
//
// The engine protocol: `State` is whatever an engine knows about a node
// beyond its frames (nothing, for a model; the simulator's true pose, for
// the oracle), `root()` the state now; `context(previous, last, state)` is
// computed once per parent, `outcome(context, candidate, child)` predicts
// one candidate's output and fills in the child's state.
struct ModelEngine {
  const ForwardModel& model;
  using State = NoState;
  using Context = ForwardModel::HistoryActivation;
  State root() const { return {}; }
  Context context(const Frame& previous, const Frame& last, const State&) const {
    ModelInput input;
    encode_input_into(previous, last, MotorState{}, input);
    return model.history_activation(input);
  }
  ModelOutput outcome(const Context& history, MotorState candidate, State&) const {
    return model.predict_from(history, candidate);
  }
};

// An ensemble: each member's history activation once per parent, the
// candidates' outputs averaged; the child's state carries the members'
// spread, which the search charges as risk.
struct SpreadState {
  float spread_m = 0.0F;
};

struct EnsembleEngine {
  const ForwardEnsemble& ensemble;
  using State = SpreadState;
  using Context = std::array<ForwardModel::HistoryActivation, kMaxEnsemble>;
  State root() const { return {}; }
  Context context(const Frame& previous, const Frame& last, const State&) const {
    ModelInput input;
    encode_input_into(previous, last, MotorState{}, input);
    Context history;
    for (int i = 0; i < ensemble.size(); ++i) {
      history[static_cast<std::size_t>(i)] = ensemble.member(i).history_activation(input);
    }
    return history;
  }
  ModelOutput outcome(const Context& history, MotorState candidate, State& next) const {
    const int n = ensemble.size();
    ModelOutput sum = ModelOutput::Zero();
    ModelOutput square = ModelOutput::Zero();
    for (int i = 0; i < n; ++i) {
      const ModelOutput y = ensemble.member(i).predict_from(history[static_cast<std::size_t>(i)], candidate);
      sum += y;
      square += y.cwiseProduct(y);
    }
    const float k = static_cast<float>(std::max(n, 1));
    const ModelOutput mean = sum / k;
    const ModelOutput variance = (square / k - mean.cwiseProduct(mean)).cwiseMax(0.0F);
    next.spread_m = variance.cwiseSqrt().mean() * kOutputChangeScale_m;
    return mean;
  }
};

// The risk an engine's node carries: an ensemble's spread, nothing for
// engines without one (a single model, the oracle).
template <typename State>
auto node_spread(const State& state, int) -> decltype(state.spread_m) {
  return state.spread_m;
}
template <typename State>
float node_spread(const State&, long) {
  return 0.0F;
}

}  // namespace detail

template <typename Predict>
Plan Planner::plan_with(const Predict& predict, const Frame& previous, const Frame& last, Goal goal, float epsilon,
                        Rng& rng) const {
  return plan_engine(detail::FunctionEngine<Predict>{predict}, previous, last,
                     clearance(last.distances_m, last.status, params_.safety), goal, epsilon, rng);
}

template <typename Engine, typename Context>
Frame Planner::outcome(const Engine& engine, const Context& context, const Frame& last, MotorState candidate,
                       typename Engine::State& next_state) const {
  Frame next;
  next.timestamp_ms = last.timestamp_ms + params_.step_ms;
  next.motors = candidate;
  next.distances_m = decode_prediction(last.distances_m, engine.outcome(context, candidate, next_state));
  // A sensor that is not ok now is not trusted in the prediction either, so
  // the governor keeps treating it as an obstacle further down the tree.
  next.status = last.status;
  return next;
}

inline Clearance Planner::node_room(const Frame& node, const Clearance& parent_room) const {
  const Clearance seen = clearance(node.distances_m, node.status, params_.safety);
  const Clearance kept = moved(parent_room, node.motors.forward, params_.actions.step_s, params_.safety);
  return {std::min(seen.ahead_m, kept.ahead_m), std::min(seen.behind_m, kept.behind_m)};
}

template <typename Engine>
float Planner::search(const Engine& engine, const Frame& previous, const Frame& last,
                      const typename Engine::State& state, const Clearance& parent_room, int level, Goal goal,
                      int& leaves) const {
  const Clearance room = node_room(last, parent_room);
  const auto context = engine.context(previous, last, state);
  float best = -std::numeric_limits<float>::infinity();
  for (Action action : kAllActions) {
    const MotorState candidate = govern(apply_action(last.motors, action, params_.actions), room, params_.safety);
    typename Engine::State next_state{};
    const Frame next = outcome(engine, context, last, candidate, next_state);
    float value =
        params_.level_weights[static_cast<std::size_t>(level - 1)] *
        (reward(goal, next.distances_m, params_.rewards) - params_.spread_penalty * detail::node_spread(next_state, 0));
    if (level < params_.depth) {
      value += search(engine, last, next, next_state, room, level + 1, goal, leaves);
    } else {
      ++leaves;
    }
    best = std::max(best, value);
  }
  return best;
}

template <typename Engine>
Plan Planner::plan_engine(const Engine& engine, const Frame& previous, const Frame& last, const Clearance& room,
                          Goal goal, float epsilon, Rng& rng) const {
  Plan result;
  const typename Engine::State state = engine.root();
  const auto context = engine.context(previous, last, state);
  result.forward_blocked = params_.safety.enabled && govern({1.0F, 0.0F}, room, params_.safety).forward <= 0.0F;
  std::array<MotorState, kActionCount> candidates{};
  std::array<Frame, kActionCount> outcomes{};
  std::array<typename Engine::State, kActionCount> states{};
  int best = -1;
  float best_total = -std::numeric_limits<float>::infinity();
  for (int i = 0; i < kActionCount; ++i) {
    const auto slot = static_cast<std::size_t>(i);
    candidates[slot] = govern(apply_action(last.motors, kAllActions[slot], params_.actions), room, params_.safety);
    outcomes[slot] = outcome(engine, context, last, candidates[slot], states[slot]);
    const float spread = detail::node_spread(states[slot], 0);
    result.candidates[slot] = candidates[slot];
    result.predicted_m[slot] = outcomes[slot].distances_m;
    result.spread_m[slot] = spread;
    float total = params_.level_weights[0] *
                  (reward(goal, outcomes[slot].distances_m, params_.rewards) - params_.spread_penalty * spread);
    if (params_.depth > 1) {
      total += search(engine, last, outcomes[slot], states[slot], room, 2, goal, result.leaves);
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
