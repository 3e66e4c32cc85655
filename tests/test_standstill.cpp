// What frees a robot the governor holds: the standstill detector that says
// it is blocked (StepResult::blocked_steps), and the pause and corvidctl
// forget that clear what the governor remembers of the room
// (ControlStep::forget_surroundings).
#include "corvid/control_step.hpp"

#include "step_rig.hpp"

#include <catch2/catch.hpp>

#include <numeric>
#include <optional>
#include <vector>

using namespace corvid;

using Rig = corvid::test::StepRig;
using corvid::test::FullAhead;

namespace {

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

namespace {

// After a drive across open space, a box beside the front right: sonar 0
// hears it 25 cm ahead, the right-side pair (1, 2) inside their minimum,
// which with their side offset bounds backing as well as advancing. The
// rest hear the rig's open room.
void box_at_front_right(Rig& rig) {
  rig.bus.set_range_source([](const sim::Srf02Chip& chip) -> std::optional<double> {
    if (chip.address == 0x70) return 25.0;
    if (chip.address == 0x71 || chip.address == 0x72) return 8.0;
    return 250.0 + chip.address - 0x70;
  });
}

// The robot's own commanded travel over a step (metres, signed).
double travel_m(const StepResult& r, std::int64_t next_ms) {
  return static_cast<double>(r.applied.forward) * static_cast<double>(kFullForwardSpeed_mps) *
         static_cast<double>(next_ms - r.record.frame.timestamp_ms) / 1000.0;
}

}  // namespace

TEST_CASE("a deadlock is escaped: blocked for escape_after_s, the robot backs out over the ground it came by") {
  Rig rig;
  const FullAhead ahead;
  rig.source = &ahead;
  PlannerParams planner = test::rig_planner();
  SafetyParams& safety = planner.safety;
  const bool came_by = GENERATE(true, false);
  const bool escape_on = GENERATE(true, false);
  INFO((came_by ? "drove there" : "started there") << ", escape " << (escape_on ? "on" : "off"));
  if (!escape_on) safety.escape_after_s = 0.0F;
  // The escape's own mechanics, without the drift rule and the free-space
  // grid. With the grid on (the default), with or without the drift rule,
  // the points the escapes' backing moved before the front right corner
  // are never cleared, and this plan source, which only ever asks for
  // straight ahead, stands before them for good once the trail is used up
  // (600 steps tried, 3 escapes, 0.56 m of the 0.6 m it came); the planner
  // may turn away, and `corvidctl forget` or a pause clears the memory.
  // Open (issue 36).
  safety.memory_drift_share = 0.0F;
  safety.back_evidence_s = 0.0F;
  REQUIRE(rig.step.set_planner(planner));
  double driven_m = 0.0;
  if (came_by) {
    // 0.5 m of open room, straight ahead.
    while (driven_m < 0.5) {
      const StepResult& r = rig.run(ControlMode::goal);
      REQUIRE(r.applied.forward > 0.0F);
      driven_m += travel_m(r, rig.clock.now_ms());
    }
  }
  box_at_front_right(rig);
  std::int64_t blocked_from_ms = -1, escape_at_ms = -1;
  std::vector<double> backed_m;  // each escape's
  bool was_escaping = false;
  for (int i = 0; i < 60; ++i) {
    const StepResult r = rig.run(ControlMode::goal);
    const std::int64_t at_ms = r.record.frame.timestamp_ms;
    CHECK(r.applied.forward <= 0.0F);  // never an advance towards the box
    if (r.blocked_steps == 1U && blocked_from_ms < 0) blocked_from_ms = at_ms;
    if (r.escaping) {
      CHECK(r.applied.forward < 0.0F);
      CHECK(r.applied.forward >= -0.5F);
      CHECK(r.applied.turn == 0.0F);
      if (!was_escaping) backed_m.push_back(0.0);
      if (escape_at_ms < 0) escape_at_ms = at_ms;
      backed_m.back() -= travel_m(r, rig.clock.now_ms());
    } else {
      CHECK(r.applied.forward == 0.0F);
    }
    was_escaping = r.escaping;
  }
  const double all_m = std::accumulate(backed_m.begin(), backed_m.end(), 0.0);
  if (came_by && escape_on) {
    // Each after it had stood blocked 3 s again (the step after that much),
    // 0.2 m at a time until the ground it knows runs out, never past it.
    REQUIRE(backed_m.size() >= 2U);
    CHECK(escape_at_ms - blocked_from_ms >= 3000);
    CHECK(escape_at_ms - blocked_from_ms <= 3000 + 400);
    for (std::size_t e = 0; e + 1 < backed_m.size(); ++e) CHECK(backed_m[e] == Approx(0.2).margin(0.07));
    CHECK(all_m > driven_m - 0.15);
    CHECK(all_m <= driven_m);
  } else {
    // Nothing to back over, or told not to: it stands, blocked, as before.
    CHECK(backed_m.empty());
    CHECK(rig.step.last().blocked_steps == 60U);
  }
  // The box gone, it drives on. Standing still, the right-side pair hears
  // past what it heard inside its minimum at once; after an escape those
  // points have moved with the backing into the blind wedge before the
  // front right corner, where they hold it until the next escape backs
  // them into sonar 0's cone (which hears past them).
  rig.bus.set_range_source(
      [](const sim::Srf02Chip& chip) -> std::optional<double> { return 250.0 + chip.address - 0x70; });
  int steps = 0;
  while (rig.run(ControlMode::goal).applied.forward <= 0.0F && steps < 30) ++steps;
  CHECK(steps < (came_by && escape_on ? 30 : 1));
}
