#include "corvid/actions.hpp"

#include <catch2/catch.hpp>

using namespace corvid;

namespace {
// Real robot: forward 1.0/s and turn 2.0/s over 0.3 s -> deltas 0.3 and 0.6.
const ActionParams kRobot{};

void check(MotorState from, Action a, float forward, float turn) {
  const MotorState m = apply_action(from, a, kRobot);
  INFO("from (" << from.forward << ", " << from.turn << ") " << to_string(a));
  CHECK(m.forward == Approx(forward).margin(1e-6));
  CHECK(m.turn == Approx(turn).margin(1e-6));
}
}  // namespace

TEST_CASE("hold keeps the motor state") {
  check({0.3F, 0.0F}, Action::hold, 0.3F, 0.0F);
  check({0.0F, -0.6F}, Action::hold, 0.0F, -0.6F);
}

TEST_CASE("accelerate and decelerate add +/- 0.3 x forward acceleration") {
  check({0.0F, 0.0F}, Action::accelerate, 0.3F, 0.0F);
  check({0.3F, 0.0F}, Action::accelerate, 0.6F, 0.0F);
  check({0.0F, 0.0F}, Action::decelerate, -0.3F, 0.0F);
  check({-0.3F, 0.0F}, Action::decelerate, -0.6F, 0.0F);
}

TEST_CASE("a speed that would change sign stops at zero first") {
  check({0.3F, 0.0F}, Action::decelerate, 0.0F, 0.0F);
  check({0.2F, 0.0F}, Action::decelerate, 0.0F, 0.0F);
  check({-0.1F, 0.0F}, Action::accelerate, 0.0F, 0.0F);
  check({0.0F, -0.3F}, Action::turn_right, 0.0F, 0.0F);
  check({0.0F, 0.5F}, Action::turn_left, 0.0F, 0.0F);
}

TEST_CASE("speeds are clamped to [-1, 1]") {
  check({0.9F, 0.0F}, Action::accelerate, 1.0F, 0.0F);
  check({-0.9F, 0.0F}, Action::decelerate, -1.0F, 0.0F);
  check({0.0F, 0.6F}, Action::turn_right, 0.0F, 1.0F);
  check({0.0F, -0.6F}, Action::turn_left, 0.0F, -1.0F);
  check({0.0F, 1.0F}, Action::turn_right, 0.0F, 1.0F);
}

TEST_CASE("the robot turns only on the spot") {
  check({0.0F, 0.0F}, Action::turn_right, 0.0F, 0.6F);
  check({0.0F, 0.0F}, Action::turn_left, 0.0F, -0.6F);
  // Turning while moving: the turn is forced to zero.
  check({0.3F, 0.0F}, Action::turn_right, 0.3F, 0.0F);
  check({-0.6F, 0.0F}, Action::turn_left, -0.6F, 0.0F);
  // Starting to move while turning: the turn is dropped.
  check({0.0F, 0.6F}, Action::accelerate, 0.3F, 0.0F);
  check({0.0F, -0.6F}, Action::decelerate, -0.3F, 0.0F);
}

TEST_CASE("acceleration parameters scale the deltas") {
  const ActionParams sim{1.0F, 0.5F, 0.3F};
  const MotorState m = apply_action({0.0F, 0.0F}, Action::turn_right, sim);
  CHECK(m.turn == Approx(0.15F));
}
