#include "corvid/planner.hpp"

#include "alloc_counter.hpp"

#include <catch2/catch.hpp>

#include <limits>

using namespace corvid;

namespace {
constexpr int kCandidateForward = 2 * kFrameInputs;

// A model that "knows" that driving forward opens every distance (gain > 0)
// or closes it (gain < 0): hidden unit 0 reads the candidate forward speed.
ForwardModel forward_opens_space(float gain) {
  ForwardModel m(2);
  m.input_weights()(0, kCandidateForward) = 2.0F;
  for (int i = 0; i < kOutputSize; ++i) m.output_weights()(i, 0) = gain;
  return m;
}

Frame at_rest(float distance_m) {
  Frame f;
  f.distances_m = Distances::Constant(distance_m);
  return f;
}
}  // namespace

TEST_CASE("planner picks the action whose predicted outcome is best") {
  const Planner planner;
  Rng rng(1);
  const Frame last = at_rest(2.0F);
  const Plan up = planner.plan(forward_opens_space(1.0F), last, last, Goal::maximize_distances, 0.0F, rng);
  CHECK(up.action == Action::accelerate);
  CHECK(up.motors.forward == Approx(0.3F));
  CHECK_FALSE(up.explored);
  // The chosen action's own outcome is reported: every distance grows.
  CHECK((up.predicted_next_m.array() > 2.0F).all());
  CHECK(up.predicted_reward == Approx(reward(Goal::maximize_distances, up.predicted_next_m, RewardParams{})));

  const Plan back = planner.plan(forward_opens_space(-1.0F), last, last, Goal::maximize_distances, 0.0F, rng);
  CHECK(back.action == Action::decelerate);
  CHECK(back.motors.forward == Approx(-0.3F));
}

TEST_CASE("depth 2 evaluates exactly 25 leaves and scores 1 x r1 + 2 x r2") {
  const Planner planner;
  Rng rng(1);
  const Frame last = at_rest(2.0F);
  const ForwardModel zero(4);  // predicts no change: r1 = r2 = r(now)
  const Plan plan = planner.plan(zero, last, last, Goal::maximize_distances, 0.0F, rng);
  CHECK(plan.leaves == 25);
  const float r_now = reward(Goal::maximize_distances, last.distances_m, RewardParams{});
  for (float total : plan.action_totals) CHECK(total == Approx(3.0F * r_now));
  // All equal: the first action (hold) wins ties.
  CHECK(plan.action == Action::hold);
}

TEST_CASE("other depths: 5 and 125 leaves, weights 1..n") {
  Rng rng(1);
  const Frame last = at_rest(1.5F);
  PlannerParams p;
  p.depth = 1;
  const Plan one = Planner(p).plan(ForwardModel(2), last, last, Goal::hold_distance, 0.0F, rng);
  CHECK(one.leaves == 5);
  CHECK(one.action_totals[0] == Approx(-0.5F));
  p.depth = 3;
  const Plan three = Planner(p).plan(ForwardModel(2), last, last, Goal::hold_distance, 0.0F, rng);
  CHECK(three.leaves == 125);
  CHECK(three.action_totals[0] == Approx(6.0F * -0.5F));
  p.depth = kMaxPlanDepth + 1;
  CHECK_THROWS(Planner(p));
}

TEST_CASE("candidates are safety-governed before they are scored") {
  const Planner planner;
  Rng rng(1);
  Frame last = at_rest(3.0F);
  last.distances_m(0) = 0.3F;  // wall right in front: no advance allowed
  const Plan plan = planner.plan(forward_opens_space(1.0F), last, last, Goal::maximize_distances, 0.0F, rng);
  CHECK(plan.motors.forward <= 0.0F);
  CHECK(plan.action != Action::accelerate);  // governed to zero it ties with hold, which comes first
}

TEST_CASE("exploration picks a governed random action, reproducibly by seed") {
  const Planner planner;
  Frame last = at_rest(3.0F);
  last.distances_m(0) = 0.3F;
  int counts[kActionCount] = {};
  Rng rng(99);
  for (int i = 0; i < 500; ++i) {
    const Plan p = planner.plan(forward_opens_space(1.0F), last, last, Goal::maximize_distances, 1.0F, rng);
    CHECK(p.explored);
    CHECK(p.motors.forward <= 0.0F);
    ++counts[static_cast<int>(p.action)];
  }
  for (int c : counts) CHECK(c > 60);  // each of the five drawn about 100 times

  Rng a(5);
  Rng b(5);
  for (int i = 0; i < 20; ++i) {
    CHECK(planner.plan(ForwardModel(2), last, last, Goal::hold_distance, 0.5F, a).action ==
          planner.plan(ForwardModel(2), last, last, Goal::hold_distance, 0.5F, b).action);
  }
}

TEST_CASE("a model that outputs NaN stops the robot") {
  const Planner planner;
  Rng rng(1);
  ForwardModel broken(2);
  broken.output_bias()(0) = std::numeric_limits<float>::quiet_NaN();
  Frame last = at_rest(2.0F);
  last.motors.forward = 0.6F;
  const Plan plan = planner.plan(broken, last, last, Goal::hold_distance, 0.0F, rng);
  CHECK(plan.model_failed);
  CHECK(plan.motors.forward == 0.0F);
  CHECK(plan.motors.turn == 0.0F);
}

TEST_CASE("one plan step makes no heap allocation") {
  Rng rng(3);
  const ForwardModel model = ForwardModel::random(16, rng);
  const Planner planner;
  Frame previous = at_rest(1.2F);
  Frame last = at_rest(1.1F);
  last.status[2] = SensorStatus::stale;
  std::size_t allocations = 0;
  {
    corvid::test::AllocationCounter counter;
    for (int i = 0; i < 10; ++i) {
      const Plan plan = planner.plan(model, previous, last, Goal::keep_forward_distance, 0.1F, rng);
      last.motors = plan.motors;
    }
    allocations = counter.count();
  }
  CHECK(allocations == 0);
}

TEST_CASE("planning through the forward model equals planning through any engine with the same function") {
  Rng rng(8);
  const ForwardModel model = ForwardModel::random(8, rng);
  const Planner planner;
  Frame previous = at_rest(1.3F);
  Frame last = at_rest(1.2F);
  last.distances_m(2) = 0.6F;
  last.motors = {0.3F, 0.0F};
  Rng a(1), b(1);
  const Plan fast = planner.plan(model, previous, last, Goal::hold_distance, 0.0F, a);
  const Plan generic = planner.plan_with([&](const ModelInput& x) { return model.predict(x); }, previous, last,
                                         Goal::hold_distance, 0.0F, b);
  CHECK(fast.action == generic.action);
  CHECK(fast.leaves == generic.leaves);
  for (int i = 0; i < kActionCount; ++i) {
    CHECK(fast.action_totals[static_cast<std::size_t>(i)] ==
          Approx(generic.action_totals[static_cast<std::size_t>(i)]).margin(1e-4));
  }
}
