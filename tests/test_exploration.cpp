#include "corvid/exploration.hpp"

#include "test_support.hpp"

#include <catch2/catch.hpp>

using namespace corvid;
using corvid::test::frame_at_rest;

namespace {

// An exploring plan as the planner leaves it: each candidate scored and
// predicted, the planner's own uniform draw on hold.
Plan exploring_plan() {
  Plan p;
  p.explored = true;
  for (int a = 0; a < kActionCount; ++a) {
    const auto s = static_cast<std::size_t>(a);
    p.candidates[s] = {0.1F * static_cast<float>(a), 0.0F};
    p.predicted_m[s] = Distances::Constant(1.0F + 0.1F * static_cast<float>(a));
  }
  return p;
}

const Clearance kOpen{5.0F, 5.0F};

}  // namespace

TEST_CASE("exploration strategies by name") {
  for (auto k :
       {ExplorationKind::uniform, ExplorationKind::babble, ExplorationKind::progress, ExplorationKind::disagreement}) {
    CHECK(exploration_from_string(to_string(k)) == k);
  }
  CHECK_FALSE(exploration_from_string("curious").has_value());
}

TEST_CASE("uniform leaves the planner's draw; a step that does not explore is never touched") {
  Explorer uniform;
  Rng rng(1);
  Plan p = exploring_plan();
  CHECK(uniform.choose(p, frame_at_rest(2.0F), kOpen, SafetyParams{}, rng));
  CHECK(p.action == Action::hold);
  ExplorationParams params;
  params.kind = ExplorationKind::disagreement;
  Explorer disagreement(params);
  Plan goal_directed = exploring_plan();
  goal_directed.explored = false;
  goal_directed.spread_m[3] = 1.0F;
  CHECK(disagreement.choose(goal_directed, frame_at_rest(2.0F), kOpen, SafetyParams{}, rng));
  CHECK(goal_directed.action == Action::hold);
}

TEST_CASE("disagreement takes the candidate the members disagree on most, its prediction with it") {
  ExplorationParams params;
  params.kind = ExplorationKind::disagreement;
  params.uniform_floor = 0.0F;
  Explorer e(params);
  Rng rng(2);
  for (int i = 0; i < 50; ++i) {
    Plan p = exploring_plan();
    p.spread_m = {0.01F, 0.02F, 0.01F, 0.05F, 0.0F};
    REQUIRE(e.choose(p, frame_at_rest(2.0F), kOpen, SafetyParams{}, rng));
    CHECK(p.action == Action::turn_left);
    CHECK(p.motors.forward == Approx(0.3F));
    CHECK(p.predicted_next_m(0) == Approx(1.3F));
  }
  // With the floor, about that share still draws uniformly.
  params.uniform_floor = 0.5F;
  Explorer floored(params);
  int others = 0;
  for (int i = 0; i < 2000; ++i) {
    Plan p = exploring_plan();
    p.spread_m = {0.0F, 0.0F, 0.0F, 0.05F, 0.0F};
    floored.choose(p, frame_at_rest(2.0F), kOpen, SafetyParams{}, rng);
    others += p.action != Action::turn_left ? 1 : 0;
  }
  CHECK(others == Approx(2000 * 0.5 * 0.8).epsilon(0.1));
}

TEST_CASE("learning progress: untried regions first, then where the error falls fastest") {
  ExplorationParams params;
  params.kind = ExplorationKind::progress;
  params.uniform_floor = 0.0F;
  Explorer e(params);
  Rng rng(3);
  const Frame far = frame_at_rest(2.0F);  // band 2 for every action
  for (int a = 0; a < kActionCount; ++a) {
    CHECK(Explorer::region(far, kAllActions[static_cast<std::size_t>(a)]) == a * Explorer::kDistanceBands + 2);
  }
  CHECK(Explorer::region(frame_at_rest(0.3F), Action::hold) == 0);
  // Every action tried once, at the same error: no progress anywhere but
  // accelerate, whose error then keeps falling.
  const Distances predicted = Distances::Constant(2.0F);
  for (int a = 0; a < kActionCount; ++a)
    e.observe(Explorer::region(far, kAllActions[static_cast<std::size_t>(a)]), predicted, frame_at_rest(2.3F));
  const int up = Explorer::region(far, Action::accelerate);
  for (float miss : {0.25F, 0.2F, 0.15F, 0.1F}) e.observe(up, predicted, frame_at_rest(2.0F + miss));
  CHECK(e.progress(up) > 0.0F);
  CHECK(e.progress(Explorer::region(far, Action::hold)) == Approx(0.0F));
  Plan p = exploring_plan();
  e.choose(p, far, kOpen, SafetyParams{}, rng);
  CHECK(p.action == Action::accelerate);
  // A region never seen beats any progress.
  const Frame near = frame_at_rest(0.8F);
  Plan q = exploring_plan();
  e.choose(q, near, kOpen, SafetyParams{}, rng);
  CHECK(e.progress(Explorer::region(near, q.action)) == Approx(std::numeric_limits<float>::infinity()));
}

TEST_CASE("babbling drives, reverses from what is close, turns away from what is near, governed") {
  ExplorationParams params;
  params.kind = ExplorationKind::babble;
  Explorer e(params);
  Rng rng(4);
  Plan p = exploring_plan();
  CHECK_FALSE(e.choose(p, frame_at_rest(3.0F), kOpen, SafetyParams{}, rng));  // not a scored candidate
  CHECK(std::abs(p.motors.forward) == Approx(params.babble_speed));
  Frame close = frame_at_rest(3.0F);
  close.distances_m(kFrontRight) = 0.2F;
  p = exploring_plan();
  e.choose(p, close, kOpen, SafetyParams{}, rng);
  CHECK(p.motors.forward == Approx(-params.babble_speed));
  CHECK(p.motors.turn == 0.0F);
  Frame near = frame_at_rest(3.0F);
  near.distances_m(kFrontLeft) = 0.4F;
  near.distances_m(5) = near.distances_m(6) = 0.5F;  // the left is crowded: turn right
  bool turned = false;
  for (int i = 0; i < 20 && !turned; ++i) {
    p = exploring_plan();
    e.choose(p, near, kOpen, SafetyParams{}, rng);
    if (p.motors.forward == 0.0F && p.motors.turn == 1.0F) turned = true;
    // Never forward into what is near, and a turn on the spot is away from
    // the crowded left, never into it (babbling backwards may turn either way).
    CHECK(p.motors.forward <= 0.0F);
    if (p.motors.forward == 0.0F) CHECK(p.motors.turn == 1.0F);
  }
  CHECK(turned);
  // The governor has the last word: nothing ahead may be closer than the margin.
  p = exploring_plan();
  Explorer forward_only(params);
  forward_only.choose(p, frame_at_rest(3.0F), Clearance{0.3F, 5.0F}, SafetyParams{}, rng);
  CHECK(p.motors.forward <= 0.0F);
}
