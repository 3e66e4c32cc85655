// What the governor takes as evidence: the free-space grid (backing only
// over ground a sonar measured free or the body covered, unknown counted as
// occupied), and how much of a cone a remembered point needs before a
// reading past it clears it (the dead reckoning's drift).
#include "alloc_counter.hpp"

#include "corvid/driven_trail.hpp"
#include "corvid/free_space.hpp"
#include "corvid/obstacle_memory.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace corvid;

namespace {

constexpr float kFrame_s = 0.1F;

SafetyParams evidence_on() {
  SafetyParams p;
  p.back_evidence_s = 10.0F;
  return p;
}

// Every sonar reading `range_m` with status ok.
Frame all_reading(float range_m) {
  Frame f;
  f.status.fill(SensorStatus::ok);
  f.distances_m.setConstant(range_m);
  return f;
}

// Only sonar `sensor` reads, `range_m`; the others are stale.
Frame sonar_alone(int sensor, float range_m) {
  Frame f;
  f.status.fill(SensorStatus::stale);
  if (sensor >= 0) {
    f.status[static_cast<std::size_t>(sensor)] = SensorStatus::ok;
    f.distances_m(sensor) = range_m;
  }
  return f;
}

void feed(FreeSpace& space, const Frame& f, MotorState m, int frames, const SafetyParams& p) {
  for (int i = 0; i < frames; ++i) space.update(f, m, kFrame_s, p);
}

}  // namespace

TEST_CASE("off, the rule allows any backing", "[free_space]") {
  SafetyParams p;
  p.back_evidence_s = 0.0F;
  FreeSpace space;
  feed(space, all_reading(2.0F), {}, 5, p);
  CHECK(space.back_limit(p) == 1.0F);
  CHECK(space.free_cells(1e9F) == 0);
}

TEST_CASE("the back pair's cones leave the wedge behind the body's middle unknown", "[free_space]") {
  // Standing still with every sonar reading 2 m: the cones measure their
  // ground free, but right behind the back face's middle lies ground no
  // cone holds (the pair is toed out 15 degrees, out to 0.86 m), so the
  // robot may not back at all.
  const SafetyParams p = evidence_on();
  FreeSpace space;
  feed(space, all_reading(2.0F), {}, 3, p);
  CHECK(space.free_cells(1e9F) > 200);
  CHECK(space.behind_free_m(p) == 0.0F);
  CHECK(space.back_limit(p) == 0.0F);
}

TEST_CASE("ground driven over or seen free before a turn may be backed over", "[free_space]") {
  const SafetyParams p = evidence_on();
  SECTION("driven forward 0.4 m: the footprint's ground, 3 cm short at either end") {
    // The sonars silent (no evidence of their own) and a stopping time long
    // enough that the trail, not the cap, ends the ground: from the start
    // footprint's back end less 3 cm (in 5 cm cells, 0.10 m behind the
    // start's centre) to the back face 0.25 m ahead of it, 0.35 m, less
    // half a sample.
    SafetyParams far = p;
    far.turn_lookahead_s = 2.0F;
    Frame silent;
    silent.status.fill(SensorStatus::no_echo);
    silent.distances_m.setConstant(6.0F);
    FreeSpace space;
    feed(space, silent, {0.5F, 0.0F}, 20, far);
    CHECK(space.behind_free_m(far) == Approx(0.3375F).margin(1e-3));
    // With the 0.7 s stopping time (0.28 m at full speed) it is full speed.
    CHECK(space.back_limit(p) == Approx(1.0F));
  }
  SECTION("half a turn on the spot frees only what the corners swept") {
    // Every cone starts too far out, and the side pair too far apart, to
    // hold a 5 cm cell right behind the back face even while turning: the
    // ring round the body is known only where the footprint went (the
    // corners sweep 0.21 m from the centre, 6 cm past the back face's
    // middle, less towards its sides).
    FreeSpace space;
    // Full turn speed (2 rad/s): 16 frames of 0.1 s are 3.2 rad.
    feed(space, all_reading(2.0F), {0.0F, 1.0F}, 16, p);
    CHECK(space.behind_free_m(p) < 0.06F);
    // Then 0.3 m forward: that ground is known, however the robot faced.
    feed(space, all_reading(2.0F), {0.5F, 0.0F}, 15, p);
    CHECK(space.behind_free_m(p) >= 0.27F);
  }
}

TEST_CASE("an echo makes its arc unknown again, whatever another cone said", "[free_space]") {
  const SafetyParams p = evidence_on();
  FreeSpace space;
  feed(space, all_reading(2.0F), {0.5F, 0.0F}, 20, p);
  REQUIRE(space.behind_free_m(p) > 0.27F);
  // The back-right sonar (3: at the back face, looking 165 degrees right of
  // ahead) hears something 0.25 m away; its arc crosses the path behind.
  Frame f = all_reading(2.0F);
  f.distances_m(3) = 0.25F;
  space.update(f, {}, kFrame_s, p);
  CHECK(space.behind_free_m(p) < 0.2F);
  CHECK(space.back_limit(p) < 0.72F);
  // A below-minimum echo from the back-left sonar: anything from the back
  // face out, so nothing behind may be backed into at once.
  FreeSpace near_one;
  feed(near_one, all_reading(2.0F), {0.5F, 0.0F}, 20, p);
  Frame felt = all_reading(2.0F);
  felt.status[4] = SensorStatus::below_minimum;
  felt.distances_m(4) = 0.15F;
  near_one.update(felt, {}, kFrame_s, p);
  CHECK(near_one.behind_free_m(p) == 0.0F);
}

TEST_CASE("a stall takes back what was marked while it lasted; a rule turned off keeps nothing", "[free_space]") {
  const SafetyParams p = evidence_on();
  FreeSpace space;
  feed(space, all_reading(2.0F), {0.5F, 0.0F}, 20, p);
  REQUIRE(space.behind_free_m(p) > 0.27F);
  // Commanded back 0.2 m over 1 s that never happened: the ground marked in
  // that second (the trail behind included) is unknown again.
  feed(space, all_reading(2.0F), {-0.5F, 0.0F}, 10, p);
  space.undo(-0.2F, 1.0F);
  CHECK(space.behind_free_m(p) == 0.0F);
  // Off and on again (a reload): nothing of the old ground is trusted.
  feed(space, all_reading(2.0F), {0.5F, 0.0F}, 20, p);
  REQUIRE(space.behind_free_m(p) > 0.27F);
  SafetyParams off = p;
  off.back_evidence_s = 0.0F;
  space.update(all_reading(2.0F), {}, kFrame_s, off);
  CHECK(space.free_cells(1e9F) == 0);
  space.update(all_reading(2.0F), {}, kFrame_s, p);
  CHECK(space.behind_free_m(p) == 0.0F);
}

TEST_CASE("evidence ages out; the grid follows a robot that drives far", "[free_space]") {
  // By the clock, so that standing ages it too (the default ages it only
  // with motion: the last case).
  SafetyParams p = evidence_on();
  p.ground_ages_standing = true;
  FreeSpace space;
  // 4 m forward at full speed, far past the 3.2 m grid: it is shifted
  // along and the newest ground behind stays.
  feed(space, all_reading(2.0F), {1.0F, 0.0F}, 100, p);
  CHECK(space.behind_free_m(p) == Approx(0.28F).margin(1e-4));
  // Standing, the sonars all silent (no evidence), past back_evidence_s.
  Frame silent;
  silent.status.fill(SensorStatus::no_echo);
  silent.distances_m.setConstant(6.0F);
  feed(space, silent, {}, 90, p);
  CHECK(space.behind_free_m(p) > 0.2F);
  feed(space, silent, {}, 20, p);
  CHECK(space.behind_free_m(p) == 0.0F);
}

TEST_CASE("the grid's step allocates nothing", "[free_space]") {
  const SafetyParams p = evidence_on();
  FreeSpace space;
  const Frame f = all_reading(0.6F);
  const test::AllocationCounter allocations;
  feed(space, f, {0.3F, 0.4F}, 50, p);
  const float limit = space.back_limit(p);
  CHECK(allocations.count() == 0);
  CHECK(limit >= 0.0F);
}

TEST_CASE("a point that may have drifted is cleared only by a cone that holds its drift too", "[drift]") {
  // Sonar 7 (front left) hears something 0.6 m out: five points across its
  // cone, the outer two 4 degrees in from its edges. The robot goes 5 cm
  // forward and back (no net motion, 0.1 m of it), then sonar 7 hears 1.2 m.
  const auto points_at = [](float share, float reading_m) {
    SafetyParams p;
    p.memory_drift_share = share;
    ObstacleMemory m;
    m.update(sonar_alone(7, 0.6F), {}, 0.0F, p);
    m.update(sonar_alone(-1, 0.0F), {0.5F, 0.0F}, 0.25F, p);
    m.update(sonar_alone(-1, 0.0F), {-0.5F, 0.0F}, 0.25F, p);
    m.update(sonar_alone(7, reading_m), {}, 0.0F, p);
    int at_old_range = 0;
    for (int i = 0; i < m.size(); ++i) {
      at_old_range += std::abs(std::hypot(m.point(i).x_m - 0.15F, m.point(i).y_m - 0.075F) - 0.6F) < 1e-3F ? 1 : 0;
    }
    return at_old_range;
  };
  // Taken where the dead reckoning put them, all five are heard past.
  CHECK(points_at(0.0F, 1.2F) == 0);
  // At half the motion (5 cm), the outer two lie 0.042 m inside the edges,
  // less than their radius (0.042) and drift: they stay.
  CHECK(points_at(0.5F, 1.2F) == 2);
  // A reading of 0.68 m is past the points by 8 cm, 5 cm more than the
  // echo's noise: enough for points where they were put, not for points
  // that may lie 5 cm farther.
  CHECK(points_at(0.0F, 0.68F) == 0);
  CHECK(points_at(0.5F, 0.68F) == 5);
}

TEST_CASE("the ground known free ages only with motion; the memory's points keep the clock", "[free_space][drift]") {
  // By the clock, a robot held in front lost the ground behind after
  // back_evidence_s and its trail after escape_trail_s; aged by motion,
  // standing keeps both, and driving (a creep is enough) ages them. A
  // remembered point times out by the clock either way: its timeout is
  // what frees a robot held by a ghost.
  Frame silent;
  silent.status.fill(SensorStatus::no_echo);
  silent.distances_m.setConstant(6.0F);
  const MotorState stand{}, creep{0.001F, 0.0F};
  for (const bool ages_standing : {true, false}) {
    SafetyParams p = evidence_on();
    p.ground_ages_standing = ages_standing;
    FreeSpace space;
    ObstacleMemory memory;
    DrivenTrail trail;
    feed(space, all_reading(2.0F), {1.0F, 0.0F}, 20, p);
    for (int i = 0; i < 20; ++i) trail.update({1.0F, 0.0F}, kFrame_s, p);
    memory.update(sonar_alone(7, 0.6F), stand, 0.0F, p);
    REQUIRE(memory.size() > 0);
    REQUIRE(trail.escape_limit(p) > 0.0F);
    // 31 s standing: past the memory's 10 s, the grid's 10 s and the
    // escape trail's 30 s.
    for (int i = 0; i < 310; ++i) {
      space.update(silent, stand, kFrame_s, p);
      memory.update(sonar_alone(-1, 0.0F), stand, kFrame_s, p);
      trail.update(stand, kFrame_s, p);
    }
    CAPTURE(ages_standing);
    CHECK(memory.size() == 0);
    CHECK((space.behind_free_m(p) > 0.2F) == !ages_standing);
    CHECK((trail.escape_limit(p) > 0.0F) == !ages_standing);
    for (int i = 0; i < 310; ++i) {
      space.update(silent, creep, kFrame_s, p);
      trail.update(creep, kFrame_s, p);
    }
    CHECK(space.behind_free_m(p) == 0.0F);
    CHECK(trail.escape_limit(p) == 0.0F);
  }
}
