// The planner against a straightforward evaluation of thesis equation 1:
// every path of the tree expanded on its own, the network computed by
// loops in double precision over its hidden() units (no split pass, no
// padded fixed size, no subtree shared between coinciding candidates). The
// building blocks both use (apply_action, govern, clearance, moved,
// encode_input, decode_prediction, reward) have tests of their own; this
// one checks the search and the inference the planner builds from them,
// in the thesis's input layout, with the change inputs and with a third
// frame of history.
#include "corvid/ensemble.hpp"
#include "corvid/planner.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <vector>

using namespace corvid;

namespace {

ModelOutput reference_pass(const ForwardModel& m, const LayoutInput& x) {
  std::array<double, kMaxHidden> h{};
  for (int j = 0; j < m.hidden(); ++j) {
    double a = static_cast<double>(m.hidden_bias()(j));
    for (int i = 0; i < m.input_size(); ++i) {
      a += static_cast<double>(m.input_weights()(j, i)) * static_cast<double>(x(i));
    }
    h[static_cast<std::size_t>(j)] = std::tanh(a);
  }
  ModelOutput y;
  for (int o = 0; o < kOutputSize; ++o) {
    double a = static_cast<double>(m.output_bias()(o));
    for (int j = 0; j < m.hidden(); ++j) {
      a += static_cast<double>(m.output_weights()(o, j)) * h[static_cast<std::size_t>(j)];
    }
    y(o) = static_cast<float>(std::tanh(a));
  }
  return y;
}

struct Reference {
  const std::vector<ForwardModel>& members;
  const PlannerParams& params;
  Goal goal;

  // The members' mean output, and their spread in metres (the standard
  // deviation over members, averaged over the eight sonars).
  ModelOutput predict(const LayoutInput& x, double& spread_m) const {
    std::vector<ModelOutput> y;
    for (const ForwardModel& m : members) y.push_back(reference_pass(m, x));
    const double n = static_cast<double>(members.size());
    ModelOutput mean;
    spread_m = 0.0;
    for (int o = 0; o < kOutputSize; ++o) {
      double sum = 0.0;
      for (const ModelOutput& v : y) sum += static_cast<double>(v(o));
      const double mu = sum / n;
      double square = 0.0;
      for (const ModelOutput& v : y) square += (static_cast<double>(v(o)) - mu) * (static_cast<double>(v(o)) - mu);
      mean(o) = static_cast<float>(mu);
      spread_m += std::sqrt(square / n) / kOutputSize * static_cast<double>(kOutputChangeScale_m);
    }
    return mean;
  }

  // w_level x (r - lambda x spread) of taking `action` at a node, plus the
  // best of the paths below it.
  // `before` is the frame ahead of `previous`: a node's grandparent.
  double path(const Frame& before, const Frame& previous, const Frame& last, const Clearance& room, int level,
              Action action, Distances* next_m = nullptr) const {
    const MotorState c = govern(apply_action(last.motors, action, params.actions), room, params.safety);
    double spread_m = 0.0;
    const ModelOutput y = predict(encode_input(before, previous, last, c, members.front().layout()), spread_m);
    Frame next;
    next.timestamp_ms = last.timestamp_ms + params.step_ms;
    next.motors = c;
    next.distances_m = decode_prediction(last.distances_m, y);
    next.status = last.status;
    if (next_m != nullptr) *next_m = next.distances_m;
    double value = static_cast<double>(params.level_weights[static_cast<std::size_t>(level - 1)]) *
                   (static_cast<double>(reward(goal, next.distances_m, params.rewards)) -
                    static_cast<double>(params.spread_penalty) * spread_m);
    if (level < params.depth) {
      // The child's clearance: what it shows, never more than this node's
      // moved by the motion that led there.
      const Clearance seen = clearance(next.distances_m, next.status, params.safety);
      const Clearance kept = moved(room, c.forward, params.actions.step_s, params.safety);
      const Clearance child{std::min(seen.ahead_m, kept.ahead_m), std::min(seen.behind_m, kept.behind_m)};
      double best = -std::numeric_limits<double>::infinity();
      for (Action a : kAllActions) best = std::max(best, path(previous, last, next, child, level + 1, a));
      value += best;
    }
    return value;
  }
};

// Motor states the robot reaches (steps of 0.3 forward, 0.6 turning, on
// the spot only) and, a quarter of the time, any the governor may leave.
MotorState random_motors(Rng& rng) {
  if (rng.uniform() < 0.25F) return {rng.uniform(-1.0F, 1.0F), 0.0F};
  static constexpr float kForward[] = {-1.0F, -0.9F, -0.6F, -0.3F, 0.0F, 0.0F, 0.0F, 0.3F, 0.6F, 0.9F, 1.0F};
  static constexpr float kTurn[] = {-1.0F, -0.6F, 0.0F, 0.6F, 1.0F};
  const float forward = kForward[rng.below(static_cast<std::uint32_t>(std::size(kForward)))];
  return {forward, forward == 0.0F ? kTurn[rng.below(static_cast<std::uint32_t>(std::size(kTurn)))] : 0.0F};
}

Frame random_frame(Rng& rng, MotorState motors) {
  Frame f;
  f.motors = motors;
  for (int i = 0; i < kSensorCount; ++i) {
    const float u = rng.uniform();
    const auto slot = static_cast<std::size_t>(i);
    if (u < 0.1F) {
      f.distances_m(i) = 6.0F;
      f.status[slot] = SensorStatus::no_echo;
    } else if (u < 0.15F) {
      f.distances_m(i) = rng.uniform(0.1F, 3.0F);
      f.status[slot] = SensorStatus::failed;
    } else {
      f.distances_m(i) = rng.uniform(0.15F, 3.5F);
    }
  }
  return f;
}

}  // namespace

TEST_CASE("the planner's scores and choice equal a straightforward evaluation of equation 1") {
  Rng rng(2026);
  int states = 0;
  int same_choice = 0;
  int near_ties = 0;
  // The planner's float32 sums against the double reference: worst 1.2e-6
  // on x86_64, 4.2e-5 under armhf's NEON (float32 vector arithmetic, other
  // rounding). A wrongly shared or skipped subtree is off by whole rewards.
  constexpr double kScoreTolerance = 1e-4;
  double worst = 0.0;
  for (int trial = 0; trial < 1500; ++trial) {
    PlannerParams params;
    params.depth = trial % 10 == 0 ? 1 : (trial % 10 == 1 ? 3 : 2);
    if (trial % 7 == 0) params.level_weights = {rng.uniform(0.0F, 2.0F), rng.uniform(0.0F, 3.0F), 1.0F, 1.0F};
    if (trial % 11 == 0) params.safety.enabled = false;
    const int hidden = 1 + static_cast<int>(rng.below(kMaxHidden));
    const int members = trial % 4 == 0 ? 2 + static_cast<int>(rng.below(4)) : 1;
    if (members > 1 && trial % 8 == 0) params.spread_penalty = rng.uniform(0.0F, 3.0F);
    std::vector<ForwardModel> models;
    // A third of the trials read the change inputs too, two in five a third
    // frame (issue 23).
    const InputLayout layout{trial % 3 == 2, trial % 5 >= 3 ? 3 : 2};
    for (int k = 0; k < members; ++k) {
      models.push_back(ForwardModel::random(hidden, rng, rng.uniform(0.2F, 2.0F), layout));
    }
    ForwardEnsemble ensemble;
    for (const ForwardModel& m : models) REQUIRE(ensemble.add(m));

    const Frame previous = random_frame(rng, random_motors(rng));
    Frame last = random_frame(rng, random_motors(rng));
    last.timestamp_ms = 300;
    Clearance room = clearance(last.distances_m, last.status, params.safety);
    // Held readings through no-echoes (EchoHold) give the root less room
    // than its frame shows.
    if (trial % 5 == 0) room.ahead_m = std::min(room.ahead_m, rng.uniform(0.2F, 1.5F));
    const Goal goal = kAllGoals[static_cast<std::size_t>(trial % kGoalCount)];

    // Its own stream, so the other draws stay the trials they were.
    Rng oldest_rng(static_cast<std::uint64_t>(trial) + 7U);
    Frame before = random_frame(oldest_rng, random_motors(oldest_rng));
    before.timestamp_ms = -300;

    const Planner planner(params);
    Rng unused(1);
    const History history{before, previous, last};
    const Plan plan = members > 1 ? planner.plan(ensemble, history, room, goal, 0.0F, unused)
                                  : planner.plan(models[0], history, room, goal, 0.0F, unused);
    const Reference reference{models, params, goal};
    std::array<double, kActionCount> expected{};
    int best = 0;
    for (int a = 0; a < kActionCount; ++a) {
      const auto slot = static_cast<std::size_t>(a);
      Distances next_m;
      expected[slot] = reference.path(before, previous, last, room, 1, kAllActions[slot], &next_m);
      const double error = std::fabs(static_cast<double>(plan.action_totals[slot]) - expected[slot]);
      worst = std::max(worst, error / (1.0 + std::fabs(expected[slot])));
      CHECK(plan.action_totals[slot] == Approx(expected[slot]).epsilon(kScoreTolerance).margin(kScoreTolerance));
      CHECK((plan.predicted_m[slot] - next_m).cwiseAbs().maxCoeff() <= 1e-5F);
      // Ties go to the first action, as the planner breaks them.
      if (expected[slot] > expected[static_cast<std::size_t>(best)]) best = a;
    }
    CHECK(plan.leaves == (params.depth == 1 ? 5 : params.depth == 2 ? 25 : 125));
    REQUIRE_FALSE(plan.model_failed);
    ++states;
    if (static_cast<int>(plan.action) == best) {
      ++same_choice;
    } else {
      // Only a near-tie may go the other way, and then by rounding alone.
      ++near_ties;
      WARN("near-tie: trial " << trial << " planner " << static_cast<int>(plan.action) << " reference " << best
                              << " gap "
                              << expected[static_cast<std::size_t>(best)] -
                                     expected[static_cast<std::size_t>(static_cast<int>(plan.action))]);
      CHECK(expected[static_cast<std::size_t>(best)] -
                expected[static_cast<std::size_t>(static_cast<int>(plan.action))] <=
            kScoreTolerance * (1.0 + std::fabs(expected[static_cast<std::size_t>(best)])));
    }
  }
  INFO("states " << states << ", same choice " << same_choice << ", worst relative error " << worst);
  CHECK(near_ties <= states / 200);
  WARN("reference corpus: " << states << " states, " << same_choice << " same choice, " << near_ties
                            << " near-ties, worst relative score error " << worst);
}

TEST_CASE("coinciding governed candidates share one subtree: 14 passes moving, 26 from rest, 25 leaves each") {
  Rng rng(4);
  const ForwardModel model = ForwardModel::random(8, rng);
  const Planner planner;
  Frame last;
  last.distances_m = Distances::Constant(3.0F);
  // Moving at 0.3: the turn actions leave the motors as hold does (the
  // robot turns on the spot only), so the root has three distinct children;
  // of theirs, the stopped one has five and the moving ones three each.
  last.motors = {0.3F, 0.0F};
  Rng a(1);
  const Plan moving = planner.plan(model, last, last, Goal::hold_distance, 0.0F, a);
  CHECK(moving.passes == 3 + 3 + 5 + 3);
  CHECK(moving.leaves == 25);
  CHECK(moving.action_totals[static_cast<std::size_t>(Action::turn_left)] ==
        moving.action_totals[static_cast<std::size_t>(Action::hold)]);
  // From rest all five differ; below them 5 + 3 + 3 + 5 + 5.
  last.motors = {};
  const Plan rest = planner.plan(model, last, last, Goal::hold_distance, 0.0F, a);
  CHECK(rest.passes == 5 + 21);
  CHECK(rest.leaves == 25);
}
