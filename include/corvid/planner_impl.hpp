// Template definitions of the planner's search (included by planner.hpp).
#pragma once

#include "corvid/encoding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace corvid {

namespace detail {

// Engines predict from the sensorimotor history alone and keep no state of
// their own per node of the tree.
struct NoState {};

// The engine protocol. `State` is whatever an engine knows about a node
// beyond its frames (nothing, for a model; the simulator's true pose, for
// the oracle), `root()` the state now.
//   context(history, state)         the root's context, from its frames;
//   shared(previous, last)          what all children of a node with frame
//                                   `last` and parent frame `previous` share
//                                   (their older frame and oldest frame);
//   context(shared, last, state)    a child's context, from that share;
//   outcome(context, candidate, next)  one candidate's output; it fills in
//                                   the child's state. It must be a pure
//                                   function of its arguments: siblings whose
//                                   governed candidates coincide share one call.

// Any function ModelInput -> ModelOutput: the context is the encoded
// history in the thesis's layout, completed with each candidate.
template <typename Predict>
struct FunctionEngine {
  const Predict& predict;
  using State = NoState;
  using Shared = FrameInputs;
  using Context = ModelInput;
  State root() const { return {}; }
  Shared shared(const Frame&, const Frame& last) const {
    FrameInputs x;
    encode_frame(last, x);
    return x;
  }
  Context context(const Shared& older, const Frame& last, const State&) const {
    ModelInput input;
    input.template head<kFrameInputs>() = older;
    encode_frame(last, input.template segment<kFrameInputs>(kFrameInputs));
    return input;
  }
  Context context(const History& h, const State& state) const {
    return context(shared(h.before, h.previous), h.last, state);
  }
  ModelOutput outcome(Context input, MotorState candidate, State&) const {
    input(kInputSize - 2) = candidate.forward;
    input(kInputSize - 1) = candidate.turn;
    return predict(input);
  }
};

// The forward model at its padded fixed size: the older frame's share of
// the hidden layer (with the bias) once per parent, the newer frame's once
// per node, and each candidate adds only its two inputs. A layout's change
// inputs need both frames' distances, so the share carries the older's;
// its oldest frame is the parent's parent, so the share adds its part too.
template <typename Hidden>
struct ModelShare {
  Hidden older;
  Distances older_m;
};

template <typename Fixed>
struct ModelEngine {
  Fixed model;
  using State = NoState;
  using Shared = ModelShare<typename Fixed::Hidden>;
  using Context = typename Fixed::Hidden;
  State root() const { return {}; }
  Shared shared(const Frame& previous, const Frame& last) const {
    FrameInputs x;
    encode_frame(last, x);
    Shared out{model.older(x), last.distances_m};
    if (model.oldest_frame()) {
      encode_frame(previous, x);
      out.older += model.oldest(x);
    }
    return out;
  }
  Context context(const Shared& older, const Frame& last, const State&) const {
    FrameInputs x;
    encode_frame(last, x);
    Context h = older.older + model.newer(x);
    if (model.change_inputs()) h += model.change(encode_change(older.older_m, last.distances_m));
    return h;
  }
  Context context(const History& h, const State& state) const {
    return context(shared(h.before, h.previous), h.last, state);
  }
  ModelOutput outcome(const Context& history, MotorState candidate, State&) const {
    return model.predict_from(history, candidate);
  }
};

// An ensemble: each member's share and context as the single model's, the
// candidates' outputs averaged; the child's state carries the members'
// spread, which the search charges as risk.
struct SpreadState {
  float spread_m = 0.0F;
};

template <int P>
struct EnsembleEngine {
  const ForwardEnsemble& ensemble;
  using Member = ModelEngine<FixedForwardModel<P>>;
  using State = SpreadState;
  using Shared = std::array<typename Member::Shared, kMaxEnsemble>;
  using Context = std::array<typename Member::Context, kMaxEnsemble>;
  State root() const { return {}; }
  Member member(int i) const { return Member{FixedForwardModel<P>(ensemble.member(i))}; }
  Shared shared(const Frame& previous, const Frame& last) const {
    Shared out;
    for (int i = 0; i < ensemble.size(); ++i) out[static_cast<std::size_t>(i)] = member(i).shared(previous, last);
    return out;
  }
  Context context(const Shared& older, const Frame& last, const State&) const {
    Context out;
    for (int i = 0; i < ensemble.size(); ++i) {
      const auto slot = static_cast<std::size_t>(i);
      out[slot] = member(i).context(older[slot], last, NoState{});
    }
    return out;
  }
  Context context(const History& h, const State& state) const {
    return context(shared(h.before, h.previous), h.last, state);
  }
  ModelOutput outcome(const Context& history, MotorState candidate, State& next) const {
    const int n = ensemble.size();
    ModelOutput sum = ModelOutput::Zero();
    ModelOutput square = ModelOutput::Zero();
    NoState none;
    for (int i = 0; i < n; ++i) {
      const ModelOutput y = member(i).outcome(history[static_cast<std::size_t>(i)], candidate, none);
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

inline Clearance Planner::node_room(const Frame& node, const Clearance& parent_room) const {
  const Clearance seen = clearance(node.distances_m, node.status, params_.safety);
  const Clearance kept = moved(parent_room, node.motors.forward, params_.actions.step_s, params_.safety);
  return {std::min(seen.ahead_m, kept.ahead_m), std::min(seen.behind_m, kept.behind_m)};
}

// Two candidates a node's children share one subtree for: equal as the
// governor left them (moving, the turn actions leave the motors as hold
// does; at a wall or at full speed, accelerate does).
inline bool same_candidate(MotorState a, MotorState b) {
  return a.forward == b.forward && a.turn == b.turn;
}

inline Frame Planner::child_frame(const Frame& parent, MotorState candidate, const Distances& predicted_m,
                                  int step_ms) {
  Frame next;
  next.timestamp_ms = parent.timestamp_ms + step_ms;
  next.motors = candidate;
  next.distances_m = predicted_m;
  // A sensor that is not ok now is not trusted in the prediction either,
  // so the governor keeps treating it as an obstacle further down the tree.
  next.status = parent.status;
  return next;
}

template <typename Engine>
void Planner::expand(const Engine& engine, const typename Engine::Context& context, const Frame& previous,
                     const Frame& last, const Clearance& room, int level, Goal goal, Counts& counts,
                     Children<Engine>& out) const {
  const float weight = params_.level_weights[static_cast<std::size_t>(level - 1)];
  const bool inner = level < params_.depth;
  // Only a node with grandchildren needs what its children share.
  std::optional<typename Engine::Shared> shared;
  if (inner) shared.emplace(engine.shared(previous, last));
  std::array<int, kActionCount> subtree_leaves{};
  for (int i = 0; i < kActionCount; ++i) {
    const auto slot = static_cast<std::size_t>(i);
    const MotorState candidate =
        govern(apply_action(last.motors, kAllActions[slot], params_.actions), room, params_.safety);
    out.candidates[slot] = candidate;
    std::size_t twin = 0;
    while (twin < slot && !same_candidate(out.candidates[twin], candidate)) ++twin;
    if (twin < slot) {
      out.predicted_m[slot] = out.predicted_m[twin];
      out.states[slot] = out.states[twin];
      out.values[slot] = out.values[twin];
      counts.leaves += subtree_leaves[twin];
      continue;
    }
    ++counts.passes;
    out.predicted_m[slot] = decode_prediction(last.distances_m, engine.outcome(context, candidate, out.states[slot]));
    float value = weight * (reward(goal, out.predicted_m[slot], params_.rewards) -
                            params_.spread_penalty * detail::node_spread(out.states[slot], 0));
    const int leaves_before = counts.leaves;
    if (inner) {
      const Frame next = child_frame(last, candidate, out.predicted_m[slot], params_.step_ms);
      value += search(engine, *shared, last, next, out.states[slot], room, level + 1, goal, counts);
    } else {
      ++counts.leaves;
    }
    subtree_leaves[slot] = counts.leaves - leaves_before;
    out.values[slot] = value;
  }
}

template <typename Engine>
float Planner::search(const Engine& engine, const typename Engine::Shared& shared, const Frame& parent,
                      const Frame& last, const typename Engine::State& state, const Clearance& parent_room, int level,
                      Goal goal, Counts& counts) const {
  const Clearance room = node_room(last, parent_room);
  Children<Engine> children;
  expand(engine, engine.context(shared, last, state), parent, last, room, level, goal, counts, children);
  float best = -std::numeric_limits<float>::infinity();
  for (float value : children.values) best = std::max(best, value);
  return best;
}

template <typename Engine>
Plan Planner::plan_engine(const Engine& engine, const History& history, const Clearance& room, Goal goal, float epsilon,
                          Rng& rng) const {
  Children<Engine> children;
  Counts counts;
  expand(engine, engine.context(history, engine.root()), history.previous, history.last, room, 1, goal, counts,
         children);
  return choose(children, counts, history.last, room, goal, epsilon, rng);
}

template <typename Engine>
Plan Planner::plan_held(const Engine& engine, const History& history, const Clearance& room, Goal goal, int steps,
                        float epsilon, Rng& rng) const {
  steps = std::clamp(steps, 1, kMaxPlanDepth);
  Children<Engine> children;
  Counts counts;
  const Frame& last = history.last;
  const typename Engine::Context root = engine.context(history, engine.root());
  for (int i = 0; i < kActionCount; ++i) {
    const auto slot = static_cast<std::size_t>(i);
    // Each level governs the held action from its own node, as the tree
    // governs every candidate.
    Frame parent = history.previous;
    Frame node = last;
    Clearance room_here = room;
    typename Engine::Context context = root;
    float value = 0.0F;
    for (int level = 1; level <= steps; ++level) {
      const MotorState candidate =
          govern(apply_action(node.motors, kAllActions[slot], params_.actions), room_here, params_.safety);
      typename Engine::State state{};
      const Distances predicted = decode_prediction(node.distances_m, engine.outcome(context, candidate, state));
      ++counts.passes;
      value += params_.level_weights[static_cast<std::size_t>(level - 1)] *
               (reward(goal, predicted, params_.rewards) - params_.spread_penalty * detail::node_spread(state, 0));
      if (level == 1) {
        children.candidates[slot] = candidate;
        children.predicted_m[slot] = predicted;
        children.states[slot] = state;
      }
      if (level == steps) break;
      const typename Engine::Shared older = engine.shared(parent, node);
      const Frame next = child_frame(node, candidate, predicted, params_.step_ms);
      room_here = node_room(next, room_here);
      context = engine.context(older, next, state);
      parent = node;
      node = next;
    }
    ++counts.leaves;
    children.values[slot] = value;
  }
  return choose(children, counts, last, room, goal, epsilon, rng);
}

template <typename Engine>
Plan Planner::choose(const Children<Engine>& children, const Counts& counts, const Frame& last, const Clearance& room,
                     Goal goal, float epsilon, Rng& rng) const {
  Plan result;
  result.forward_blocked = params_.safety.enabled && govern({1.0F, 0.0F}, room, params_.safety).forward <= 0.0F;
  result.leaves = counts.leaves;
  result.passes = counts.passes;
  int best = -1;
  float best_total = -std::numeric_limits<float>::infinity();
  for (int i = 0; i < kActionCount; ++i) {
    const auto slot = static_cast<std::size_t>(i);
    result.candidates[slot] = children.candidates[slot];
    result.predicted_m[slot] = children.predicted_m[slot];
    result.spread_m[slot] = detail::node_spread(children.states[slot], 0);
    const float total = children.values[slot];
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
  result.motors = children.candidates[chosen];
  result.predicted_next_m = children.predicted_m[chosen];
  result.predicted_reward = reward(goal, children.predicted_m[chosen], params_.rewards);
  result.predicted_total = result.action_totals[chosen];
  return result;
}

}  // namespace corvid
