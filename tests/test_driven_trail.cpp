// The driven trail: backing only over ground the footprint covered, as
// fast as keeps the back face on it over the stopping time.
#include "alloc_counter.hpp"

#include "corvid/body.hpp"
#include "corvid/driven_trail.hpp"
#include "corvid/obstacle_memory.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace corvid;

namespace {

constexpr float kStep_s = 0.3F;

// The rule is off by default (safety.hpp); on as a user would turn it on.
SafetyParams trail_on() {
  SafetyParams p;
  p.back_over_trail_s = 60.0F;
  return p;
}

// Drives `steps` steps under `m`, as the control step updates the trail.
void drive(DrivenTrail& trail, MotorState m, int steps, const SafetyParams& p) {
  for (int i = 0; i < steps; ++i) trail.update(m, kStep_s, p);
}

}  // namespace

TEST_CASE("a robot that has not moved may not back; one that came forward may back as far as it came", "[trail]") {
  const SafetyParams p = trail_on();
  DrivenTrail trail;
  drive(trail, {}, 3, p);
  CHECK(trail.behind_free_m() == 0.0F);
  CHECK(trail.back_limit(p) == 0.0F);
  CHECK(govern({-1.0F, 0.0F}, Clearance{5.0F, 5.0F, 1.0F, 1.0F, trail.back_limit(p)}, p).forward == 0.0F);

  // Half speed for five steps: 0.3 m straight ahead. The kept footprints
  // are taken 3 cm short at either end (the commanded motion leads the
  // tracks' ramp), so 0.27 m of it counts.
  drive(trail, {0.5F, 0.0F}, 5, p);
  CHECK(trail.behind_free_m() == Approx(0.27F).margin(1e-4));
  // Over the 0.7 s stopping time full speed covers 0.28 m.
  CHECK(trail.back_limit(p) == Approx(0.27F / 0.28F).margin(1e-3));
  const MotorState backing = govern({-1.0F, 0.0F}, Clearance{5.0F, 5.0F, 1.0F, 1.0F, trail.back_limit(p)}, p);
  CHECK(backing.forward == Approx(-0.27F / 0.28F).margin(1e-3));

  // Backing uses it up.
  drive(trail, {-0.5F, 0.0F}, 2, p);
  CHECK(trail.behind_free_m() == Approx(0.15F).margin(1e-3));
}

TEST_CASE("the trail turns with the robot", "[trail]") {
  const SafetyParams p = trail_on();
  DrivenTrail trail;
  drive(trail, {0.5F, 0.0F}, 5, p);
  // A quarter turn on the spot: the trail now lies to the robot's side,
  // and the circle the turn swept reaches only a few centimetres past the
  // back face.
  const int quarter = static_cast<int>(std::lround(3.14159265F / 2.0F / (p.full_turn_rps * kStep_s * 0.5F)));
  drive(trail, {0.0F, 0.5F}, quarter, p);
  CHECK(trail.behind_free_m() < 0.05F);
  // Turned back: the trail is behind it again.
  drive(trail, {0.0F, -0.5F}, quarter, p);
  CHECK(trail.behind_free_m() == Approx(0.27F).margin(1e-3));
}

TEST_CASE("the trail is forgotten after back_over_trail_s, and the rule can be turned off", "[trail]") {
  SafetyParams p = trail_on();
  p.back_over_trail_s = 3.0F;
  // By the clock, so that standing ages it (by default only motion does:
  // tests/test_governor_evidence.cpp).
  p.ground_ages_standing = true;
  DrivenTrail trail;
  drive(trail, {0.5F, 0.0F}, 5, p);
  REQUIRE(trail.behind_free_m() > 0.2F);
  // Standing still keeps no new pose; the old ones age out, the oldest
  // (1.5 s old, 0.3 m back) first.
  drive(trail, {}, 4, p);
  CHECK(trail.behind_free_m(p.back_over_trail_s) == Approx(0.27F).margin(1e-4));
  drive(trail, {}, 2, p);
  CHECK(trail.behind_free_m(p.back_over_trail_s) == Approx(0.21F).margin(1e-4));
  drive(trail, {}, 5, p);
  CHECK(trail.behind_free_m(p.back_over_trail_s) == 0.0F);
  CHECK(trail.back_limit(p) == 0.0F);
  // The escape's longer memory of the same ground (escape_trail_s) still
  // holds all of it.
  CHECK(trail.behind_free_m(p.escape_trail_s) == Approx(0.27F).margin(1e-4));

  p.back_over_trail_s = 0.0F;
  CHECK(trail.back_limit(p) == 1.0F);
  p.back_over_trail_s = 20.0F;
  p.enabled = false;
  CHECK(trail.back_limit(p) == 1.0F);
}

TEST_CASE("a long drive keeps the newest stretch of trail, without allocating", "[trail]") {
  SafetyParams p = trail_on();
  p.back_over_trail_s = 600.0F;
  DrivenTrail trail;
  const test::AllocationCounter allocations;
  // A quarter speed, 3 cm a step, keeps a pose every 6 cm: 400 steps are
  // 12 m, far past the 128 poses; the newest 7.7 m are kept.
  drive(trail, {0.25F, 0.0F}, 400, p);
  CHECK(allocations.count() == 0);
  CHECK(trail.size() == DrivenTrail::kCapacity);
  CHECK(trail.behind_free_m() == Approx(0.06F * 128.0F - 0.03F).margin(0.01));
}

TEST_CASE("the escape: backing over driven ground stays allowed where a side sonar forbids it", "[trail]") {
  SafetyParams p;  // the defaults: back_over_trail_s off, the escape on
  REQUIRE(p.back_over_trail_s == 0.0F);
  REQUIRE(p.escape_trail_s > 0.0F);
  DrivenTrail trail;
  // A right-side sonar hears a box inside its minimum: with its side offset
  // it bounds both ahead and behind at 0.26 m, under the 0.30 m margin.
  Clearance boxed{0.26F, 0.26F, 0.0F, 0.0F};
  boxed.behind_direct_m = 1.5F;  // the back pair hears the room
  const auto backing = [&](const Clearance& c) { return govern({-1.0F, 0.0F}, c, p).forward; };
  boxed.escape_back = trail.escape_limit(p);
  CHECK(boxed.escape_back == 0.0F);
  CHECK(backing(boxed) == 0.0F);  // it came from nowhere: nothing to back over

  // It came 0.3 m straight ahead: 0.27 m of that counts, as for back_over_trail_s.
  drive(trail, {0.5F, 0.0F}, 5, p);
  boxed.escape_back = trail.escape_limit(p);
  CHECK(boxed.escape_back == Approx(0.27F / 0.28F).margin(1e-3));
  CHECK(backing(boxed) == Approx(-0.27F / 0.28F).margin(1e-3));
  // Forward and the turns stay as forbidden as they were.
  CHECK(govern({1.0F, 0.0F}, boxed, p).forward == 0.0F);
  CHECK(govern({0.0F, 1.0F}, boxed, p).turn == 0.0F);

  // Something the back pair hears on that ground now (a person behind)
  // still counts: no nearer than the stop margin, creeping in the slow zone.
  boxed.behind_direct_m = 0.35F;
  CHECK(backing(boxed) == Approx(-0.05F).margin(1e-4));
  boxed.behind_direct_m = 0.25F;
  CHECK(backing(boxed) == 0.0F);

  // Off: the readings alone decide again.
  boxed.behind_direct_m = 1.5F;
  p.escape_trail_s = 0.0F;
  boxed.escape_back = trail.escape_limit(p);
  CHECK(boxed.escape_back == 0.0F);
  CHECK(backing(boxed) == 0.0F);
  // Standing, it is kept however long (the ground ages only with motion);
  // by the clock, it is forgotten once older than escape_trail_s.
  p.escape_trail_s = 3.0F;
  drive(trail, {}, 11, p);
  CHECK(trail.escape_limit(p) > 0.0F);
  p.ground_ages_standing = true;
  drive(trail, {}, 11, p);
  CHECK(trail.escape_limit(p) == 0.0F);
}
