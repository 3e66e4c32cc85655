// What frees a robot the governor holds: the standstill detector that says
// it is blocked (StepResult::blocked_steps), and the pause and corvidctl
// forget that clear what the governor remembers of the room
// (ControlStep::forget_surroundings).
#include "corvid/control_step.hpp"

#include "step_rig.hpp"

#include <catch2/catch.hpp>

#include <optional>

using namespace corvid;

using Rig = corvid::test::StepRig;

namespace {

// Full speed ahead, always: the governor alone decides what happens (a
// reckless plan source, as a test of the governor and nothing else).
class FullAhead final : public PlanSource {
 public:
  Plan plan(const Planner&, const History& history, const Clearance&, Goal, float, Rng&) const override {
    Plan p;
    p.action = Action::accelerate;
    p.motors = MotorState{1.0F, 0.0F};
    p.predicted_next_m = history.last.distances_m;
    return p;
  }
};

bool moving(const MotorState& m) {
  return m.forward != 0.0F || m.turn != 0.0F;
}

// Sonar 0 (front right) hears a wall 25 cm ahead until `silent`; sonar 3
// (behind) one 25 cm behind, so that the robot cannot back away from it.
// The rest hear the rig's open room.
void wall_ahead(Rig& rig, const bool& silent) {
  rig.bus.set_range_source([&silent](const sim::Srf02Chip& chip) -> std::optional<double> {
    if (chip.address == 0x70) return silent ? std::nullopt : std::optional<double>(25.0);
    if (chip.address == 0x73) return 25.0;
    return 250.0 + chip.address - 0x70;
  });
}

}  // namespace

TEST_CASE("a robot asked to drive that cannot advance counts blocked steps; paused it counts none") {
  Rig rig;
  const FullAhead ahead;
  rig.source = &ahead;
  bool silent = false;
  wall_ahead(rig, silent);
  for (std::uint64_t i = 1; i <= 5; ++i) {
    const StepResult& r = rig.run(ControlMode::goal);
    CHECK_FALSE(moving(r.applied));
    CHECK(r.blocked_steps == i);
  }
  // Paused, not advancing is what it was told: not blocked.
  CHECK(rig.run(ControlMode::paused).blocked_steps == 0U);
  CHECK(rig.run(ControlMode::goal).blocked_steps == 1U);
  // Open space ahead: it drives, and is blocked no more.
  rig.bus.set_range_source(
      [](const sim::Srf02Chip& chip) -> std::optional<double> { return 250.0 + chip.address - 0x70; });
  std::uint64_t blocked = 1;
  for (int i = 0; i < 3 && blocked > 0; ++i) blocked = rig.run(ControlMode::goal).blocked_steps;
  CHECK(blocked == 0U);
  CHECK(moving(rig.step.last().applied));
}

TEST_CASE("a held echo keeps the robot blocked until the hold ends; a pause or corvidctl forget frees it at once") {
  const bool pause = GENERATE(false, true);
  INFO((pause ? "a pause" : "forget_surroundings"));
  Rig rig;
  const FullAhead ahead;
  rig.source = &ahead;
  bool silent = false;
  wall_ahead(rig, silent);
  for (int i = 0; i < 3; ++i) REQUIRE_FALSE(moving(rig.run(ControlMode::goal).applied));
  // The echo is gone (a glancing wall reflects it away): the held 25 cm
  // still blocks, as it must while it may be true.
  silent = true;
  CHECK_FALSE(moving(rig.run(ControlMode::goal).applied));
  CHECK(rig.step.last().blocked_steps == 4U);
  // Someone frees the robot by hand, and says so.
  if (pause) {
    rig.run(ControlMode::paused);
  } else {
    rig.step.forget_surroundings();
  }
  const StepResult& r = rig.run(ControlMode::goal);
  CHECK(r.applied.forward > 0.0F);
  CHECK(r.blocked_steps == 0U);
  // What the sonars hear now still counts: the echo back, blocked again.
  silent = false;
  bool stopped = false;
  for (int i = 0; i < 3 && !stopped; ++i) stopped = !moving(rig.run(ControlMode::goal).applied);
  CHECK(stopped);
}
