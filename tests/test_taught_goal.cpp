#include "corvid/reward.hpp"
#include "corvid/taught_goal.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>
#include <vector>

using namespace corvid;

namespace {

Frame taught_frame(std::initializer_list<float> values) {
  Frame f;
  int i = 0;
  for (float v : values) f.distances_m(i++) = v;
  return f;
}

Distances taught_distances(std::initializer_list<float> values) {
  return taught_frame(values).distances_m;
}

}  // namespace

TEST_CASE("taught goal names: short, plain, never a programmed goal's") {
  CHECK(TaughtGoal::name_error("dock") == nullptr);
  CHECK(TaughtGoal::name_error("kitchen-door_2") == nullptr);
  CHECK(TaughtGoal::name_error("") != nullptr);
  CHECK(TaughtGoal::name_error("Dock") != nullptr);
  CHECK(TaughtGoal::name_error("a b") != nullptr);
  CHECK(TaughtGoal::name_error(std::string(32, 'a')) != nullptr);
  CHECK(TaughtGoal::name_error(std::string(31, 'a')) == nullptr);
  CHECK(TaughtGoal::name_error("hold_distance") != nullptr);
  CHECK(TaughtGoal::name_error("taught") != nullptr);
  CHECK_THROWS_AS(TaughtGoal("no way"), std::invalid_argument);
  CHECK(TaughtGoal("dock").name() == "dock");
}

TEST_CASE("one teaching: the mean and spread of its frames, capped at 2.5 m") {
  TaughtGoal goal("dock");
  std::vector<Frame> frames{taught_frame({0.5F, 1.0F, 1.0F, 1.0F, 1.0F, 1.0F, 3.0F, 0.5F}),
                            taught_frame({0.7F, 1.0F, 1.0F, 1.0F, 1.0F, 1.0F, 4.0F, 0.5F})};
  frames[1].status[5] = SensorStatus::no_echo;  // at the cap, whatever it reports
  REQUIRE(goal.teach(frames.data(), 2).ok());
  REQUIRE(goal.examples() == 1);
  const TaughtExample& e = goal.example(0);
  CHECK(e.frames == 2);
  CHECK(e.mean_m(0) == Approx(0.6F));
  CHECK(e.spread_m(0) == Approx(0.1F).margin(1e-4));
  CHECK(e.mean_m(5) == Approx(1.75F));
  CHECK(e.mean_m(6) == Approx(kTaughtRangeCap_m));
  CHECK(e.spread_m(6) == Approx(0.0F).margin(1e-4));
  CHECK(goal.weights().sum() == Approx(1.0F));
}

TEST_CASE("a sonar that varies over the examples weighs less") {
  TaughtGoal goal("corner");
  Frame a = taught_frame({0.5F, 0.8F, 1.2F, 2.0F, 2.0F, 1.2F, 0.8F, 0.5F});
  Frame b = a;
  b.distances_m(3) = 1.0F;  // a door open once, shut once
  REQUIRE(goal.teach(&a, 1).ok());
  REQUIRE(goal.teach(&b, 1).ok());
  const Distances& w = goal.weights();
  // Sonar 3's spread is 0.5 m against the others' 0: 1/0.55 against 1/0.05.
  CHECK(w(3) * 11.0F == Approx(w(0)).epsilon(1e-3));  // NEON rounds the spreads a little apart
  CHECK(w(0) == Approx(w(7)));
  // So a reading off on sonar 3 costs less than the same error on sonar 0.
  Distances off3 = a.distances_m, off0 = a.distances_m;
  off3(3) += 0.4F;
  off0(0) += 0.4F;
  CHECK(goal.reward(off3) > goal.reward(off0));
}

TEST_CASE("the reward is minus the weighted distance to the nearest example") {
  TaughtGoal goal("two-places");
  const Frame here = taught_frame({0.5F, 0.5F, 0.5F, 0.5F, 0.5F, 0.5F, 0.5F, 0.5F});
  const Frame there = taught_frame({2.0F, 2.0F, 2.0F, 2.0F, 2.0F, 2.0F, 2.0F, 2.0F});
  REQUIRE(goal.teach(&here, 1).ok());
  REQUIRE(goal.teach(&there, 1).ok());
  CHECK(goal.reward(here.distances_m) == Approx(0.0F));
  CHECK(goal.reward(there.distances_m) == Approx(0.0F));
  CHECK(goal.nearest(Distances::Constant(0.7F)) == 0);
  CHECK(goal.nearest(Distances::Constant(1.5F)) == 1);
  // Equal weights here: the mean absolute difference.
  CHECK(goal.reward(Distances::Constant(0.7F)) == Approx(-0.2F));
  CHECK(goal.reward(taught_distances({0.5F, 0.5F, 0.5F, 0.5F, 1.3F, 0.5F, 0.5F, 0.5F})) == Approx(-0.1F));
  // Past the cap everything is alike: a no-echo's 6 m costs what 2.5 m does.
  CHECK(goal.reward(Distances::Constant(6.0F)) == Approx(goal.reward(Distances::Constant(2.5F))));
  // Through the programmed goals' entry point, and without a goal.
  RewardParams params;
  params.taught = &goal;
  CHECK(reward(Goal::taught, Distances::Constant(0.7F), params) == Approx(-0.2F));
  CHECK(reward(Goal::taught, Distances::Constant(0.7F), RewardParams{}) == 0.0F);
  CHECK(std::isnan(goal.reward(Distances::Constant(std::nanf("")))));
  CHECK(TaughtGoal("empty").reward(Distances::Constant(1.0F)) == -kTaughtRangeCap_m);
}

TEST_CASE("teachings refused leave the goal as it was") {
  TaughtGoal goal("dock");
  Frame bad = taught_frame({0.5F, 0.5F, 0.5F, 0.5F, 0.5F, 0.5F, 0.5F, 0.5F});
  bad.status[2] = SensorStatus::bus_error;
  const auto refused = goal.teach(&bad, 1);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().find("sonar 2") != std::string::npos);
  CHECK(goal.examples() == 0);
  CHECK_FALSE(goal.teach(&bad, 0).ok());
  // A second frame where sonar 2 answered makes the teaching whole.
  Frame good = bad;
  good.status[2] = SensorStatus::ok;
  const std::vector<Frame> both{bad, good};
  REQUIRE(goal.teach(both.data(), 2).ok());
  CHECK(goal.example(0).frames == 2);
  for (int k = 1; k < kMaxTaughtExamples; ++k) REQUIRE(goal.teach(&good, 1).ok());
  const auto full = goal.teach(&good, 1);
  REQUIRE_FALSE(full.ok());
  CHECK(full.error().find("16 examples") != std::string::npos);
  CHECK(goal.examples() == kMaxTaughtExamples);
  TaughtExample outside;
  outside.frames = 1;
  outside.mean_m(0) = 3.0F;
  CHECK_FALSE(TaughtGoal("x").add(outside).ok());
  outside.mean_m(0) = 1.0F;
  outside.spread_m(1) = -0.1F;
  CHECK_FALSE(TaughtGoal("x").add(outside).ok());
}
