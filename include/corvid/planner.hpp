// Action selection of thesis 4.3-4.4 / 5.4.4: from the last two frames the
// forward model predicts the outcome of each of the five actions, then of
// each action from each outcome, and so on to `depth`; a path scores
// 1 x r(t+1) + 2 x r(t+2) + ... and the first action of the best path is
// taken. At depth 2 that is 25 leaves and 30 forward passes. The weights of
// that sum (thesis equation 1) are parameters; so is a risk term for
// ensembles: each level's reward less lambda x the members' spread.
#pragma once

#include "corvid/actions.hpp"
#include "corvid/ensemble.hpp"
#include "corvid/forward_model.hpp"
#include "corvid/reward.hpp"
#include "corvid/rng.hpp"
#include "corvid/safety.hpp"
#include "corvid/types.hpp"

#include <array>

namespace corvid {

// The search recurses on the stack, so any depth up to this bound runs
// without touching the heap (5^4 = 625 leaves).
inline constexpr int kMaxPlanDepth = 4;

struct PlannerParams {
  int depth = 2;
  // Thesis equation 1: r(t+k) counts `level_weights[k-1]` times; the
  // thesis's 1, 2, 3, ... favour the outcome further ahead.
  std::array<float, kMaxPlanDepth> level_weights{1.0F, 2.0F, 3.0F, 4.0F};
  // An ensemble's leaves score reward - spread_penalty x spread (metres of
  // predicted distance, the members' standard deviation averaged over the
  // eight sonars); 0 plans on the mean alone.
  float spread_penalty = 0.0F;
  // Time step used to stamp predicted frames (they are never logged).
  int step_ms = 300;
  ActionParams actions;
  SafetyParams safety;
  RewardParams rewards;
};

// Why `params` cannot plan (a depth outside 1..kMaxPlanDepth, a level
// weight or the spread penalty negative or not finite), or nullptr when it
// can. The one check both the Planner's constructor and a reload at a step
// boundary use; a static string, so the loop may call it.
const char* planner_params_error(const PlannerParams& params);

// The measured frames a plan starts from. `before` is the frame ahead of
// `previous`: only a model with three frames of history reads it, and the
// two-frame calls below pass `previous` for it (as a run's first pair has).
struct History {
  const Frame& before;
  const Frame& previous;
  const Frame& last;
};

struct Plan {
  Action action = Action::hold;
  MotorState motors;              // governed motor state to command
  float predicted_reward = 0.0F;  // r(t+1) of the chosen action's outcome
  float predicted_total = 0.0F;   // best path score behind the chosen action
  Distances predicted_next_m = Distances::Zero();
  bool explored = false;         // chosen at random (exploration), not by score
  bool model_failed = false;     // the model produced no finite score: stopped
  bool forward_blocked = false;  // the governor allowed no forward motion at all
  int leaves = 0;                // leaves of the search tree (5^depth), each scored
  // Forward passes made: fewer than the tree's 5 + 25 + ... nodes where a
  // node's governed candidates coincide, whose subtrees are scored once.
  int passes = 0;
  std::array<float, kActionCount> action_totals{};
  // Each candidate as governed, its predicted next distances, and the
  // spread of an ensemble's members on it (0 for one model): what an
  // exploration strategy chooses from.
  std::array<MotorState, kActionCount> candidates{};
  std::array<Distances, kActionCount> predicted_m{};
  std::array<float, kActionCount> spread_m{};
};

class Planner {
 public:
  // Throws std::invalid_argument for what planner_params_error refuses.
  explicit Planner(const PlannerParams& params = {});

  const PlannerParams& params() const { return params_; }

  // With probability `epsilon` the executed action is drawn at random from
  // the five (still safety-governed); scores are computed either way, so a
  // step costs the same whether it explores or not.
  // The root's clearance is the measured frame's, or `room` when the
  // caller knows more (held readings through no-echoes: EchoHold).
  Plan plan(const ForwardModel& model, const Frame& previous, const Frame& last, Goal goal, float epsilon,
            Rng& rng) const;
  Plan plan(const ForwardModel& model, const Frame& previous, const Frame& last, const Clearance& room, Goal goal,
            float epsilon, Rng& rng) const;
  // On an ensemble's mean, with the spread penalty.
  Plan plan(const ForwardEnsemble& ensemble, const Frame& previous, const Frame& last, const Clearance& room, Goal goal,
            float epsilon, Rng& rng) const;
  // From three frames, for a model of any layout.
  Plan plan(const ForwardModel& model, const History& history, const Clearance& room, Goal goal, float epsilon,
            Rng& rng) const;
  Plan plan(const ForwardEnsemble& ensemble, const History& history, const Clearance& room, Goal goal, float epsilon,
            Rng& rng) const;

  // The same search over any inference engine: `predict` maps a ModelInput
  // to a ModelOutput. plan() uses the forward model; the benchmarks plug in
  // other engines to compare the very same step.
  template <typename Predict>
  Plan plan_with(const Predict& predict, const Frame& previous, const Frame& last, Goal goal, float epsilon,
                 Rng& rng) const;

  // The search over an engine (the protocol is in planner_impl.hpp):
  // the simulator's oracle plugs in here, carrying the true state of each
  // node of the tree.
  template <typename Engine>
  Plan plan_engine(const Engine& engine, const History& history, const Clearance& room, Goal goal, float epsilon,
                   Rng& rng) const;
  template <typename Engine>
  Plan plan_engine(const Engine& engine, const Frame& previous, const Frame& last, const Clearance& room, Goal goal,
                   float epsilon, Rng& rng) const {
    return plan_engine(engine, History{previous, previous, last}, room, goal, epsilon, rng);
  }

  // Not the thesis's tree: each of the five actions held for `steps` steps
  // (1..kMaxPlanDepth), every path scored by equation 1 with the levels'
  // weights, the first action of the best taken. As far ahead as depth
  // `steps`, on 5 x steps predictions instead of 5^steps leaves (it sees
  // no path that changes its action on the way).
  template <typename Engine>
  Plan plan_held(const Engine& engine, const History& history, const Clearance& room, Goal goal, int steps,
                 float epsilon, Rng& rng) const;
  template <typename Engine>
  Plan plan_held(const Engine& engine, const Frame& previous, const Frame& last, const Clearance& room, Goal goal,
                 int steps, float epsilon, Rng& rng) const {
    return plan_held(engine, History{previous, previous, last}, room, goal, steps, epsilon, rng);
  }

 private:
  struct Counts {
    int leaves = 0;
    int passes = 0;
  };
  // The five children of one node: governed candidates, predicted
  // distances, engine states and path scores (own reward and the best below).
  template <typename Engine>
  struct Children {
    std::array<MotorState, kActionCount> candidates{};
    std::array<Distances, kActionCount> predicted_m{};
    std::array<typename Engine::State, kActionCount> states{};
    std::array<float, kActionCount> values{};
  };
  // A node's children, from its context; `previous` is the node's parent
  // frame, which its grandchildren's oldest frame is.
  template <typename Engine>
  void expand(const Engine& engine, const typename Engine::Context& context, const Frame& previous, const Frame& last,
              const Clearance& room, int level, Goal goal, Counts& counts, Children<Engine>& out) const;
  template <typename Engine>
  float search(const Engine& engine, const typename Engine::Shared& shared, const Frame& parent, const Frame& last,
               const typename Engine::State& state, const Clearance& parent_room, int level, Goal goal,
               Counts& counts) const;
  // The plan from a root's scored children: the best finite path's first
  // action (or, with probability `epsilon`, one at random).
  template <typename Engine>
  Plan choose(const Children<Engine>& children, const Counts& counts, const Frame& last, const Clearance& room,
              Goal goal, float epsilon, Rng& rng) const;
  // The frame a node's child stands for: the candidate's motors, the
  // predicted distances, the parent's sensor status.
  static Frame child_frame(const Frame& parent, MotorState candidate, const Distances& predicted_m, int step_ms);
  // A node's clearance: what its frame shows, but never more than its
  // parent's moved by the motion that led to it, so an obstacle a held
  // reading stands for does not vanish further down the tree.
  Clearance node_room(const Frame& node, const Clearance& parent_room) const;

  PlannerParams params_;
};

}  // namespace corvid

#include "corvid/planner_impl.hpp"
