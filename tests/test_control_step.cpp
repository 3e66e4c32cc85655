// The control step against the register-level fakes: what it makes of
// failing sonars, a dead bus and a stuck reading.
#include "corvid/control_step.hpp"

#include "corvid/actions.hpp"
#include "step_rig.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

using namespace corvid;

using Rig = corvid::test::StepRig;

TEST_CASE("a reading that does not change while the robot is driven is marked stuck, and clears when it moves") {
  Rig rig;
  // Noise-free fakes repeat their reading exactly: give sonars 1-7 a changing
  // world so that only sonar 0 is stuck.
  int tick = 0;
  rig.bus.set_range_source([&](const sim::Srf02Chip& chip) -> std::optional<double> {
    if (chip.address == 0x70) return 180.0;
    return 200.0 + (tick % 7) * 3.0 + chip.address - 0x70;
  });
  int driven = 0;
  for (int i = 0; i < 60 && rig.step.last().record.frame.status[0] != SensorStatus::stuck; ++i) {
    ++tick;
    const StepResult& r = rig.run();
    if (r.record.frame.motors.forward != 0.0F || r.record.frame.motors.turn != 0.0F) ++driven;
  }
  const Frame& f = rig.step.last().record.frame;
  REQUIRE(f.status[0] == SensorStatus::stuck);
  CHECK(driven >= ControlStep::kStuckSteps);
  for (int i = 1; i < kSensorCount; ++i) CHECK(f.status[static_cast<std::size_t>(i)] == SensorStatus::ok);
  // Stuck ahead counts as an obstacle: no forward motion is commanded.
  for (int i = 0; i < 20; ++i) {
    ++tick;
    CHECK(rig.run().plan.motors.forward <= 0.0F);
  }
  // The reading changes: ok again at once.
  rig.bus.set_range_source([&](const sim::Srf02Chip& chip) -> std::optional<double> {
    return 200.0 + (tick % 7) * 3.0 + chip.address - 0x70;
  });
  ++tick;
  CHECK(rig.run().record.frame.status[0] == SensorStatus::ok);
}

TEST_CASE(
    "a robot that stands still, or is driven but does not move, may hear the same readings for ever: not "
    "stuck") {
  Rig rig;
  for (int i = 0; i < 3 * ControlStep::kStuckSteps; ++i) rig.run(ControlMode::paused);
  for (SensorStatus s : rig.step.last().record.frame.status) CHECK(s == SensorStatus::ok);
  CHECK_FALSE(rig.step.last().halted);
  // Driven against a wall (or lifted): nothing changes, and that says the
  // robot, not its sonars, is stuck.
  int driven = 0;
  for (int i = 0; i < 6 * ControlStep::kStuckSteps; ++i) {
    const StepResult& r = rig.run(ControlMode::explore);
    driven += r.record.frame.motors.forward != 0.0F || r.record.frame.motors.turn != 0.0F ? 1 : 0;
    for (SensorStatus s : r.record.frame.status) CHECK(s == SensorStatus::ok);
  }
  CHECK(driven > 2 * ControlStep::kStuckSteps);
  CHECK_FALSE(rig.step.last().halted);
}

TEST_CASE("a dead bus halts the step that first reads it and stops the tracks") {
  Rig rig;
  for (int i = 0; i < 20; ++i) rig.run();
  rig.bus.set_stuck(true);
  const StepResult& r = rig.run();
  CHECK(r.halted);
  CHECK(r.plan.motors.forward == 0.0F);
  CHECK(r.plan.motors.turn == 0.0F);
  CHECK(rig.serial.motor1() == 0.0F);
  CHECK(rig.serial.motor2() == 0.0F);
  rig.bus.set_stuck(false);
  bool resumed = false;
  for (int i = 0; i < 200 && !resumed; ++i) resumed = !rig.run().halted;
  CHECK(resumed);
}

TEST_CASE("a sonar that goes silent keeps blocking for no_echo_hold_s, then counts as far") {
  Rig rig;
  bool silent = false;
  rig.bus.set_range_source([&](const sim::Srf02Chip& chip) -> std::optional<double> {
    if (chip.address == 0x70) return silent ? std::nullopt : std::optional<double>(25.0);  // a wall 25 cm ahead
    // Another 25 cm behind, so the robot can only turn on the spot and the
    // held reading is not moved by its own motion.
    if (chip.address == 0x73) return 25.0;
    return 250.0 + chip.address - 0x70;
  });
  for (int i = 0; i < 3; ++i) CHECK(rig.run().plan.forward_blocked);
  // The echo is gone (a glancing wall reflects it away, or open space):
  // the held 25 cm keeps the robot from driving on for the hold time.
  silent = true;
  int blocked = 0, steps = 0;
  while (steps < 20 && rig.run().plan.forward_blocked) {
    CHECK(rig.step.last().record.frame.status[0] == SensorStatus::no_echo);
    CHECK_FALSE(rig.step.last().halted);
    ++blocked;
    ++steps;
  }
  const float hold_s = PlannerParams{}.safety.no_echo_hold_s;
  const int period_steps = static_cast<int>(hold_s / 0.3F + 0.5F);
  CHECK(blocked >= period_steps - 1);
  CHECK(blocked <= period_steps + 1);
  // After the hold the silence counts as far: forward motion is allowed.
  CHECK_FALSE(rig.step.last().plan.forward_blocked);
  // And an echo again blocks at once.
  silent = false;
  CHECK(rig.run().plan.forward_blocked);
}

namespace {

bool moving(MotorState m) {
  return m.forward != 0.0F || m.turn != 0.0F;
}

}  // namespace

TEST_CASE(
    "after a failed write the frames record the tracks coasting on the last command sent until the driver's "
    "timeout, while the plan ramps up from zero") {
  Rig rig;
  for (int i = 0; i < 100 && !moving(rig.step.last().plan.motors); ++i) rig.run();
  REQUIRE(moving(rig.step.last().plan.motors));
  REQUIRE(rig.step.last().drive_ok);
  const MotorState sent = rig.step.last().plan.motors;
  CHECK(rig.step.last().applied.forward == sent.forward);
  CHECK(rig.step.last().applied.turn == sent.turn);

  rig.serial.set_unplugged(true);
  const ActionParams a;
  int coasting = 0, stopped = 0;
  for (int i = 0; i < 10; ++i) {
    // What the simulated Sabertooth does while this step measures.
    const bool running = rig.serial.motor1() != 0.0F || rig.serial.motor2() != 0.0F;
    const StepResult& r = rig.run();
    CHECK_FALSE(r.drive_ok);
    CHECK(r.halted);
    CHECK_FALSE(moving(r.plan.motors));
    // The frame (the log, the trainer, EchoHold) says what the tracks did.
    CHECK(moving(r.record.frame.motors) == running);
    if (running) {
      CHECK(r.record.frame.motors.forward == sent.forward);
      CHECK(r.record.frame.motors.turn == sent.turn);
      CHECK(r.applied.forward == sent.forward);
      ++coasting;
    } else {
      CHECK_FALSE(moving(r.applied));
      ++stopped;
    }
    // From the second failed step on, planned from standstill: every
    // candidate is one action from zero (the first planned before its
    // write failed).
    for (const MotorState& c : r.plan.candidates) {
      if (i == 0) break;
      CHECK(std::abs(c.forward) <= a.forward_acceleration * a.step_s + 1e-6F);
      CHECK(std::abs(c.turn) <= a.turn_acceleration * a.step_s + 1e-6F);
    }
  }
  // 1 s of serial timeout at about 0.3 s a step.
  CHECK(coasting >= 3);
  CHECK(stopped >= 5);
  rig.serial.set_unplugged(false);
  // Back at the supervisor's next attempt (backed off); stopped until then.
  for (int i = 0; i < 40 && !rig.run().drive_ok; ++i) CHECK_FALSE(moving(rig.step.last().record.frame.motors));
  const StepResult& first = rig.step.last();
  REQUIRE(first.drive_ok);
  CHECK_FALSE(first.halted);
  CHECK_FALSE(moving(first.record.frame.motors));
  // One action's worth of acceleration from standstill (ActionParams{}:
  // 1.0/s forward, 2.0/s turn, 0.3 s step), not the speed before the loss.
  CHECK(std::abs(first.plan.motors.forward) <= a.forward_acceleration * a.step_s + 1e-6F);
  CHECK(std::abs(first.plan.motors.turn) <= a.turn_acceleration * a.step_s + 1e-6F);
}

TEST_CASE("a step later than the driver's serial timeout records the tracks as stopped by it") {
  Rig rig;
  for (int i = 0; i < 100 && !moving(rig.step.last().plan.motors); ++i) rig.run();
  REQUIRE(moving(rig.step.last().plan.motors));
  // SabertoothConfig{}: 1 s serial timeout.
  rig.clock.advance_ms(1200);
  CHECK_FALSE(moving(rig.run().record.frame.motors));
}

TEST_CASE("on a bus held low each transfer costs the adapter timeout, and the step stays bounded by it") {
  Rig rig;
  rig.bus.set_adapter_timeout(&rig.clock, 10);
  for (int i = 0; i < 5; ++i) rig.run();
  rig.bus.set_stuck(true);
  std::int64_t longest_ns = 0;
  for (int i = 0; i < 40; ++i) {
    const StepResult& r = rig.run();
    longest_ns = std::max(longest_ns, r.finished_ns - r.started_ns);
    CHECK(r.halted);
  }
  constexpr std::int64_t kMs = 1'000'000;
  // The fake did block: more than the two 70 ms ranging waits.
  CHECK(longest_ns > 2 * 70 * kMs);
  // At most the eight triggers and eight reads of one cycle time out.
  CHECK(longest_ns <= (2 * 70 + 16 * 10) * kMs);
  WARN("longest step with the bus held low (10 ms adapter timeout): " << longest_ns / 1000 << " us");
}

namespace {

// Plans as the planner does, then commands `creep` instead when it is set
// (as a governor limit shrinking towards an obstacle does); remembers the
// motor state each plan started from.
class CreepingSource final : public PlanSource {
 public:
  explicit CreepingSource(const ForwardModel& model) : model_(model) {}
  Plan plan(const Planner& planner, const History& history, const Clearance& room, Goal goal, float epsilon,
            Rng& rng) const override {
    planned_from = history.last.motors;
    Plan p = planner.plan(model_, history, room, goal, epsilon, rng);
    if (creep) p.motors = *creep;
    return p;
  }
  std::optional<MotorState> creep;
  mutable MotorState planned_from;

 private:
  const ForwardModel& model_;
};

}  // namespace

TEST_CASE(
    "a command the tracks get no power from is a standstill: sent, recorded and planned on as one, so that the "
    "robot can turn on the spot next") {
  Rig rig;
  CreepingSource source(rig.model);
  rig.source = &source;
  // The rig's Sabertooth: deadband 0.02, full power 1 (SabertoothConfig{}).
  source.creep = MotorState{0.015F, 0.0F};
  const StepResult& crept = rig.run(ControlMode::goal);
  CHECK_FALSE(moving(crept.plan.motors));
  CHECK_FALSE(moving(crept.applied));
  CHECK(rig.serial.motor1() == 0.0F);
  CHECK(rig.serial.motor2() == 0.0F);

  source.creep.reset();
  const StepResult& next = rig.run(ControlMode::goal);
  CHECK_FALSE(moving(source.planned_from));
  CHECK_FALSE(moving(next.record.frame.motors));
  // From standstill the turn candidates turn (from any forward speed, the
  // actions would keep the turn at zero). A candidate's slot is its
  // action's value, kAllActions' order.
  CHECK(next.plan.candidates[static_cast<std::size_t>(Action::turn_right)].turn > 0.0F);
  CHECK(next.plan.candidates[static_cast<std::size_t>(Action::turn_left)].turn < 0.0F);

  // At the deadband the tracks move: the command is kept as it is.
  source.creep = MotorState{0.02F, 0.0F};
  const StepResult& slow = rig.run(ControlMode::goal);
  CHECK(slow.plan.motors.forward == 0.02F);
  CHECK(slow.applied.forward == 0.02F);
  CHECK(rig.serial.motor1() > 0.0F);
  // A reload's deadband counts from the next command on.
  REQUIRE(rig.link.set_power_limits(0.05F, 1.0F));
  source.creep = MotorState{0.04F, 0.0F};
  CHECK_FALSE(moving(rig.run(ControlMode::goal).applied));
}
