#include "corvid/reward.hpp"

#include <catch2/catch.hpp>

using namespace corvid;

namespace {
Distances d(std::initializer_list<float> values) {
  Distances out;
  int i = 0;
  for (float v : values) out(i++) = v;
  return out;
}
const RewardParams kThesis{};
}  // namespace

TEST_CASE("hold distance: -|min d - 1.0|") {
  CHECK(reward(Goal::hold_distance, d({2.0F, 1.5F, 0.7F, 3.0F, 2.0F, 2.0F, 2.0F, 2.0F}), kThesis) == Approx(-0.3F));
  CHECK(reward(Goal::hold_distance, Distances::Constant(1.0F), kThesis) == Approx(0.0F));
  CHECK(reward(Goal::hold_distance, Distances::Constant(1.6F), kThesis) == Approx(-0.6F));
}

TEST_CASE("maximize distances: sum of square roots") {
  CHECK(reward(Goal::maximize_distances, Distances::Constant(1.0F), kThesis) == Approx(8.0F));
  CHECK(reward(Goal::maximize_distances, d({4.0F, 0.25F, 1.0F, 0.0F, 9.0F, 1.0F, 1.0F, 1.0F}), kThesis) ==
        Approx(2.0F + 0.5F + 1.0F + 0.0F + 3.0F + 3.0F));
}

TEST_CASE("keep forward distance: -|d0 - 0.8| - |d7 - 0.8|") {
  CHECK(reward(Goal::keep_forward_distance, d({1.0F, 0.1F, 0.1F, 0.1F, 0.1F, 0.1F, 0.1F, 0.5F}), kThesis) ==
        Approx(-0.5F));
  CHECK(reward(Goal::keep_forward_distance, Distances::Constant(0.8F), kThesis) == Approx(0.0F));
}

TEST_CASE("targets are parameters") {
  const RewardParams p{0.5F, 1.0F};
  CHECK(reward(Goal::hold_distance, Distances::Constant(1.0F), p) == Approx(-0.5F));
  CHECK(reward(Goal::keep_forward_distance, Distances::Constant(1.0F), p) == Approx(0.0F));
}

TEST_CASE("goal names round-trip") {
  for (Goal g : kAllGoals) CHECK(goal_from_string(to_string(g)) == g);
  CHECK_FALSE(goal_from_string("drive").has_value());
}
