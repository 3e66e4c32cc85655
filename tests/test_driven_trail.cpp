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
  DrivenTrail trail;
  drive(trail, {0.5F, 0.0F}, 5, p);
  REQUIRE(trail.behind_free_m() > 0.2F);
  // Standing still keeps no new pose; the old ones age out, the oldest
  // (1.5 s old, 0.3 m back) first.
  drive(trail, {}, 4, p);
  CHECK(trail.behind_free_m() == Approx(0.27F).margin(1e-4));
  drive(trail, {}, 2, p);
  CHECK(trail.behind_free_m() == Approx(0.21F).margin(1e-4));
  drive(trail, {}, 5, p);
  CHECK(trail.behind_free_m() == 0.0F);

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
