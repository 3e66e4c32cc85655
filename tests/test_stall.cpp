// A stall seen from the readings (stall_detector.hpp), and what the
// control step does about one: the direction refused, the face felt in
// the obstacle memory, the dead reckoning taken back, a pull away.
#include "alloc_counter.hpp"
#include "step_rig.hpp"

#include "corvid/obstacle_memory.hpp"
#include "corvid/rng.hpp"
#include "corvid/stall_detector.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <optional>

using namespace corvid;

namespace {

constexpr float kDt_s = 0.3F;

// A frame whose sonars read `d` (metres, all ok) but where `no_echo` says.
Frame frame_of(const std::array<float, kSensorCount>& d, std::uint32_t no_echo = 0) {
  Frame f;
  for (int i = 0; i < kSensorCount; ++i) {
    const auto s = static_cast<std::size_t>(i);
    const bool silent = ((no_echo >> i) & 1U) != 0U;
    f.distances_m(i) = silent ? 6.0F : d[s];
    f.status[s] = silent ? SensorStatus::no_echo : SensorStatus::ok;
  }
  return f;
}

// The readings of a robot `x_m` along a straight run in a box: the front
// pair reads the wall ahead, the back pair the one behind, the sides stay.
std::array<float, kSensorCount> box_at(float x_m) {
  return {2.0F - x_m, 0.6F, 0.6F, 1.0F + x_m, 1.0F + x_m, 0.7F, 0.7F, 2.0F - x_m};
}

}  // namespace

TEST_CASE("a robot driven straight whose readings do not move is stalled; one whose readings move is not", "[stall]") {
  const SafetyParams p;
  const float forward = GENERATE(0.5F, -0.5F, 1.0F);
  INFO("forward " << forward);
  const float step_m = forward * p.full_speed_mps * kDt_s;  // 6 or 12 cm a step
  const int steps_needed = static_cast<int>(std::ceil(StallDetector::kTravel_m / std::abs(step_m)));

  StallDetector moving;
  StallDetector stalled;
  float x_m = 0.0F;
  CHECK(moving.update(frame_of(box_at(x_m)), {}, kDt_s, p).direction == 0);
  CHECK(stalled.update(frame_of(box_at(0.0F)), {}, kDt_s, p).direction == 0);
  int found_after = -1;
  for (int i = 1; i <= 6; ++i) {
    x_m += step_m;
    CHECK(moving.update(frame_of(box_at(x_m)), {forward, 0.0F}, kDt_s, p).direction == 0);
    const StallDetector::Stall s = stalled.update(frame_of(box_at(0.0F)), {forward, 0.0F}, kDt_s, p);
    if (s.direction != 0 && found_after < 0) {
      found_after = i;
      CHECK(s.direction == (forward > 0.0F ? 1 : -1));
      CHECK(s.travel_m == Approx(step_m * static_cast<float>(i)));
      CHECK(s.over_s == Approx(kDt_s * static_cast<float>(i)));
    }
  }
  // Found as soon as the commanded travel reached 0.15 m, and again only
  // after as much travel more.
  CHECK(found_after == steps_needed);
}

TEST_CASE("no stall is called where the readings cannot tell: turning, creeping, or no range along the motion",
          "[stall]") {
  const SafetyParams p;
  StallDetector d;
  const Frame still = frame_of(box_at(0.0F));
  d.update(still, {}, kDt_s, p);
  for (int i = 0; i < 20; ++i) {
    // Turning changes every reading by itself; none judged.
    CHECK(d.update(still, {0.5F, 0.5F}, kDt_s, p).direction == 0);
  }
  for (int i = 0; i < 20; ++i) {
    // A creep of 0.6 cm a step never covers 0.15 m within the frames kept.
    CHECK(d.update(still, {0.05F, 0.0F}, kDt_s, p).direction == 0);
  }
  // A corridor: the side sonars read its walls at a constant range while
  // the robot runs along it; the front and back pairs hear nothing (the
  // walls are beyond their specular acceptance). A moving robot reads
  // exactly what a stalled one would: no call.
  const std::uint32_t along_silent = (1U << 0) | (1U << 7) | (1U << 3) | (1U << 4);
  const Frame corridor = frame_of(box_at(0.0F), along_silent);
  for (int i = 0; i < 20; ++i) CHECK(d.update(corridor, {1.0F, 0.0F}, kDt_s, p).direction == 0);
}

TEST_CASE("with the SRF02's noise a moving robot is never called stalled, a stalled one soon is", "[stall]") {
  const SafetyParams p;
  Rng rng(11);
  auto noisy = [&](std::array<float, kSensorCount> d) {
    // 1 cm spread, as the simulator's sonars and the SRF02's resolution.
    for (float& v : d) v += 0.01F * rng.normal();
    return frame_of(d);
  };
  int false_calls = 0, stalls = 0, stalled_steps = 0;
  for (int run = 0; run < 200; ++run) {
    StallDetector moving, stalled;
    float x_m = 0.0F;
    moving.update(noisy(box_at(0.0F)), {}, kDt_s, p);
    stalled.update(noisy(box_at(0.0F)), {}, kDt_s, p);
    bool found = false;
    for (int i = 0; i < 8; ++i) {
      x_m += 0.5F * p.full_speed_mps * kDt_s;
      false_calls += moving.update(noisy(box_at(x_m)), {0.5F, 0.0F}, kDt_s, p).direction != 0 ? 1 : 0;
      if (!found) {
        ++stalled_steps;
        found = stalled.update(noisy(box_at(0.0F)), {0.5F, 0.0F}, kDt_s, p).direction != 0;
      }
    }
    stalls += found ? 1 : 0;
  }
  CHECK(false_calls == 0);
  CHECK(stalls == 200);
  // 3 steps of 6 cm are the least; noise adds under a step on average.
  CHECK(stalled_steps < 200 * 4);
}

TEST_CASE("a stalled robot refuses that way, feels the face, takes the dead reckoning back and pulls away", "[stall]") {
  test::StepRig rig;
  PlannerParams planner = test::rig_planner();
  planner.safety.stall_detection = true;
  // The pull-away's own rule, without the free-space grid: with it (the
  // default) the robot backs no farther than ground it has evidence of,
  // and a stall takes back the ground marked while it pushed.
  planner.safety.back_evidence_s = 0.0F;
  REQUIRE(rig.step.set_planner(planner));
  // Full speed ahead into a room whose readings never change: the fake
  // bus's readings are those of a robot that does not move.
  const test::FullAhead ahead;
  rig.source = &ahead;
  std::optional<std::uint64_t> found_at;
  for (int i = 0; i < 6 && !found_at; ++i) {
    const StepResult& r = rig.run(ControlMode::goal);
    if (r.stalled != 0) found_at = r.step;
  }
  REQUIRE(found_at);
  const StepResult& r = rig.step.last();
  CHECK(r.stalled == 1);
  // It pulls back at once, over no ground it knows of (the trail was taken
  // back with the motion that did not happen): the escape allowance is the
  // readings' own, which see the room behind.
  CHECK(r.escaping);
  CHECK(r.applied.forward < 0.0F);
  CHECK(r.room.ahead_m == 0.0F);
  // The face is in the memory: three points just ahead of the front face.
  int felt = 0;
  for (int i = 0; i < rig.step.memory().size(); ++i) {
    const RememberedPoint& q = rig.step.memory().point(i);
    if (q.sonar < 0 && q.x_m > 0.15F && q.x_m < 0.17F) ++felt;
  }
  CHECK(felt == 3);
  // Pulled 0.10 m away, the way is open again: the escape ends and the
  // stalled direction is let go (the felt points, 0.11 m ahead, still hold
  // the robot short of the face).
  int steps = 0;
  while (rig.run(ControlMode::goal).escaping && steps < 10) ++steps;
  CHECK(steps < 10);
  CHECK(rig.step.last().stalled == 0);
  CHECK(rig.step.last().applied.forward == 0.0F);
  // With the detector off it pushes on.
  test::StepRig off;
  off.source = &ahead;
  for (int i = 0; i < 10; ++i) CHECK(off.run(ControlMode::goal).applied.forward > 0.0F);
}

TEST_CASE("the felt face and the take-back are fixed-size and allocation-free", "[stall]") {
  const SafetyParams p;
  ObstacleMemory memory;
  const test::AllocationCounter allocations;
  for (int i = 0; i < 200; ++i) {
    memory.feel(i % 2 == 0 ? 1 : -1, p);
    memory.undo(0.1F, 0.0F);
  }
  CHECK(allocations.count() == 0);
  CHECK(memory.size() <= p.memory_points);
}
