#include "corvid/ensemble.hpp"
#include "corvid/planner.hpp"
#include "corvid/reward.hpp"

#include "alloc_counter.hpp"

#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace corvid;
using corvid::test::frame_at_rest;

namespace {

// No hidden weights: every input predicts tanh(bias) (the output units
// are tanh too, as Encog's are).
ForwardModel constant_change(float bias) {
  ForwardModel m(2);
  m.output_bias().setConstant(bias);
  return m;
}

}  // namespace

TEST_CASE("equation 1's weights are parameters: 1:1 scores r1 + r2") {
  Rng rng(1);
  const Frame last = frame_at_rest(1.5F);
  PlannerParams p;
  p.level_weights = {1.0F, 1.0F, 0.0F, 0.0F};
  const Plan plan = Planner(p).plan(ForwardModel(2), last, last, Goal::hold_distance, 0.0F, rng);
  for (float total : plan.action_totals) CHECK(total == Approx(2.0F * -0.5F));
  p.level_weights = {1.0F, 2.0F, 3.0F, 4.0F};
  p.level_weights[0] = -1.0F;
  CHECK_THROWS(Planner(p));
  p.level_weights[0] = 1.0F;
  p.spread_penalty = -0.1F;
  CHECK_THROWS(Planner(p));
}

TEST_CASE("an ensemble plans on its members' mean and charges their spread") {
  Rng rng(1);
  const Frame last = frame_at_rest(1.5F);
  ForwardEnsemble e(constant_change(0.2F));
  REQUIRE(e.add(constant_change(-0.2F)));
  CHECK(e.size() == 2);
  CHECK_FALSE(e.add(ForwardModel(4)));  // another hidden size is refused
  const float kSpread = std::tanh(0.2F) * 0.10F;
  PlannerParams p;
  p.depth = 1;
  // The mean predicts no change: r = -|1.5 - 1| = -0.5 for every action.
  const Plan plain = Planner(p).plan(e, last, last, clearance(last.distances_m, last.status, p.safety),
                                     Goal::hold_distance, 0.0F, rng);
  for (float total : plain.action_totals) CHECK(total == Approx(-0.5F));
  for (int a = 0; a < kActionCount; ++a) {
    // Members at +-tanh(0.2) (encoded, x 10 cm): that is their standard deviation.
    CHECK(plain.spread_m[static_cast<std::size_t>(a)] == Approx(kSpread));
    CHECK(plain.predicted_m[static_cast<std::size_t>(a)](0) == Approx(1.5F));
  }
  p.spread_penalty = 10.0F;  // 10 x ~2 cm off each leaf
  const Plan risky = Planner(p).plan(e, last, last, clearance(last.distances_m, last.status, p.safety),
                                     Goal::hold_distance, 0.0F, rng);
  for (float total : risky.action_totals) CHECK(total == Approx(-0.5F - 10.0F * kSpread));
  // Depth 2: both levels pay, by their weights: 1 x (-0.7) + 2 x (-0.7).
  p.depth = 2;
  const Plan deep = Planner(p).plan(e, last, last, clearance(last.distances_m, last.status, p.safety),
                                    Goal::hold_distance, 0.0F, rng);
  for (float total : deep.action_totals) CHECK(total == Approx(3.0F * (-0.5F - 10.0F * kSpread)));
}

TEST_CASE("a one-member ensemble is exactly the single model, and plans without the heap") {
  Rng a(3), b(3);
  Rng init(9);
  const ForwardModel m = ForwardModel::random(6, init);
  const ForwardEnsemble one(m);
  Frame last = frame_at_rest(1.2F);
  last.distances_m(2) = 0.7F;
  const Planner planner;
  const Clearance room = clearance(last.distances_m, last.status, planner.params().safety);
  const Plan x = planner.plan(m, last, last, room, Goal::keep_forward_distance, 0.0F, a);
  const Plan y = planner.plan(one, last, last, room, Goal::keep_forward_distance, 0.0F, b);
  CHECK(x.action == y.action);
  for (std::size_t i = 0; i < kActionCount; ++i) CHECK(x.action_totals[i] == y.action_totals[i]);

  ForwardEnsemble five(m);
  for (int k = 0; k < 4; ++k) five.add(ForwardModel::random(6, init));
  PlannerParams p;
  p.spread_penalty = 1.0F;
  const Planner risky(p);
  test::AllocationCounter counter;
  const Plan z = risky.plan(five, last, last, room, Goal::hold_distance, 0.0F, a);
  CHECK(counter.count() == 0);
  CHECK(z.leaves == 25);
  CHECK(z.spread_m[0] > 0.0F);
}

TEST_CASE("ensemble members: the selected model first, the rest trained on bootstrap resamples") {
  Rng rng(5);
  Dataset data;
  const Eigen::Index n = 200;
  data.inputs = test::random_matrix(kInputSize, n, rng);
  // A learnable rule: every distance changes with the candidate forward speed.
  data.targets = (0.5F * data.inputs.row(kInputSize - 2)).replicate(kOutputSize, 1);
  data.changes_m = data.targets * 0.1F;
  data.last_timestamp_ms.assign(static_cast<std::size_t>(n), 0);
  const ForwardModel selected = ForwardModel::random(4, rng);
  EnsembleParams params;
  params.members = 4;
  params.train.max_iterations = 200;
  const ForwardEnsemble e = train_ensemble(selected, data, params);
  REQUIRE(e.size() == 4);
  CHECK(e.member(0) == selected);
  for (int i = 1; i < e.size(); ++i) {
    CHECK(e.member(i).hidden() == 4);
    CHECK(e.member(i) != selected);
    for (int j = 1; j < i; ++j) CHECK(e.member(i) != e.member(j));
  }
  // The mean of the members is their average output.
  const ModelInput x = data.inputs.col(0);
  ModelOutput mean = ModelOutput::Zero();
  for (int i = 0; i < e.size(); ++i) mean += e.member(i).predict(x) / 4.0F;
  CHECK((e.predict(x) - mean).norm() < 1e-5F);
  CHECK((e.predict_batch(data.inputs, data.layout).col(0) - mean).norm() < 1e-5F);
}
