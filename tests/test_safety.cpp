#include "corvid/safety.hpp"

#include <catch2/catch.hpp>

using namespace corvid;

namespace {
Frame open_room() {
  Frame f;
  f.distances_m = Distances::Constant(3.0F);
  return f;
}
const SafetyParams kDefaults{};

float forward_after(const Frame& f, float forward) {
  return govern({forward, 0.0F}, f, kDefaults).forward;
}
}  // namespace

TEST_CASE("open space: nothing is limited") {
  const Frame f = open_room();
  CHECK(forward_after(f, 1.0F) == Approx(1.0F));
  CHECK(forward_after(f, -1.0F) == Approx(-1.0F));
}

TEST_CASE("forward speed is clamped to nearest obstacle ahead minus 0.30 m") {
  Frame f = open_room();
  f.distances_m(0) = 0.5F;
  CHECK(forward_after(f, 0.9F) == Approx(0.2F));
  CHECK(forward_after(f, 0.1F) == Approx(0.1F));
  f.distances_m(0) = 0.25F;
  CHECK(forward_after(f, 0.9F) == Approx(0.0F));
  // Going backwards is not limited by what is ahead.
  CHECK(forward_after(f, -0.9F) == Approx(-0.9F));
}

TEST_CASE("below 0.4 m the robot creeps (thesis: slow down below 0.4 m)") {
  Frame f = open_room();
  f.distances_m(7) = 0.38F;  // ramp alone would allow 0.08
  CHECK(forward_after(f, 1.0F) == Approx(0.08F));
  SafetyParams slow = kDefaults;
  slow.stop_margin_m = 0.2F;  // ramp would allow 0.18, the slow zone 0.10
  CHECK(govern({1.0F, 0.0F}, f, slow).forward == Approx(0.10F));
}

TEST_CASE("side sensors count 0.10 m farther away") {
  Frame f = open_room();
  f.distances_m(1) = 0.55F;  // front-right side: 0.65 - 0.30 = 0.35
  CHECK(forward_after(f, 1.0F) == Approx(0.35F));
  f = open_room();
  f.distances_m(5) = 0.55F;  // rear-left side limits reversing
  CHECK(forward_after(f, -1.0F) == Approx(-0.35F));
  CHECK(forward_after(f, 1.0F) == Approx(1.0F));
}

TEST_CASE("reversing is clamped by the nearest obstacle behind") {
  Frame f = open_room();
  f.distances_m(3) = 0.6F;
  CHECK(forward_after(f, -0.9F) == Approx(-0.3F));
  CHECK(forward_after(f, 0.9F) == Approx(0.9F));
}

TEST_CASE("a failed sensor counts as an obstacle at minimum range, a no-echo as the range it reports") {
  Frame f = open_room();
  f.status[7] = SensorStatus::failed;
  CHECK(forward_after(f, 0.6F) == Approx(0.0F));
  CHECK(forward_after(f, -0.6F) == Approx(-0.6F));
  for (SensorStatus s : {SensorStatus::bus_error, SensorStatus::stale, SensorStatus::stuck}) {
    f = open_room();
    f.status[0] = s;
    CHECK(forward_after(f, 0.6F) == Approx(0.0F));
  }
  f = open_room();
  f.status[4] = SensorStatus::no_echo;
  f.distances_m(4) = 6.0F;  // the driver reports a no-echo as its maximum range
  CHECK(forward_after(f, -0.6F) == Approx(-0.6F));
  // Below the minimum range is an echo from something very close.
  f = open_room();
  f.status[3] = SensorStatus::below_minimum;
  f.distances_m(3) = 0.15F;
  CHECK(forward_after(f, -0.6F) == Approx(0.0F));
}

namespace {
Frame silent_front(const Frame& base) {
  Frame f = base;
  f.status[0] = SensorStatus::no_echo;
  f.distances_m(0) = 6.0F;
  return f;
}
}  // namespace

TEST_CASE("a no-echo keeps the last valid reading, moved by the commanded motion, for no_echo_hold_s") {
  SafetyParams p = kDefaults;  // 1.5 s hold, full speed 0.4 m/s
  EchoHold hold;
  Frame seen = open_room();
  seen.distances_m(0) = 0.9F;  // a wall 0.9 m ahead, then it goes silent
  hold.update(seen, {0.0F, 0.0F}, 0.3F, p);
  CHECK(hold.clearance(seen, p).ahead_m == Approx(0.9F));
  const Frame silent = silent_front(seen);
  // Driving at half speed for 0.3 s: 0.06 m nearer.
  hold.update(silent, {0.5F, 0.0F}, 0.3F, p);
  CHECK(hold.holding(0, p));
  CHECK(hold.clearance(silent, p).ahead_m == Approx(0.84F));
  CHECK(govern({1.0F, 0.0F}, hold.clearance(silent, p), p).forward == Approx(0.54F));
  // Reversing moves it away again; side sonars are not moved.
  hold.update(silent, {-0.5F, 0.0F}, 0.3F, p);
  CHECK(hold.clearance(silent, p).ahead_m == Approx(0.9F));
  // 0.6 s old so far, 1.2 s after this: still held; at 1.8 s the hold has
  // expired and the silence is far.
  hold.update(silent, {0.0F, 0.0F}, 0.6F, p);
  CHECK(hold.clearance(silent, p).ahead_m == Approx(0.9F));
  hold.update(silent, {0.0F, 0.0F}, 0.6F, p);
  CHECK_FALSE(hold.holding(0, p));
  CHECK(hold.clearance(silent, p).ahead_m == Approx(3.0F));  // the nearest other front-facing sonar
  // A valid reading starts it again.
  hold.update(seen, {0.0F, 0.0F}, 0.3F, p);
  hold.update(silent, {0.0F, 0.0F}, 0.3F, p);
  CHECK(hold.clearance(silent, p).ahead_m == Approx(0.9F));
}

TEST_CASE("a sonar that never had an echo, or failed since, holds nothing") {
  const SafetyParams p = kDefaults;
  EchoHold hold;
  const Frame silent = silent_front(open_room());
  hold.update(silent, {}, 0.3F, p);
  CHECK_FALSE(hold.holding(0, p));
  CHECK(hold.clearance(silent, p).ahead_m == Approx(3.0F));
  Frame seen = open_room();
  seen.distances_m(0) = 0.5F;
  hold.update(seen, {}, 0.3F, p);
  Frame failed = seen;
  failed.status[0] = SensorStatus::failed;
  hold.update(failed, {}, 0.3F, p);
  CHECK(hold.clearance(failed, p).ahead_m == Approx(p.invalid_distance_m));
  hold.update(silent, {}, 0.3F, p);
  CHECK(hold.clearance(silent, p).ahead_m == Approx(3.0F));
  hold.reset();
  hold.update(seen, {}, 0.3F, p);
  hold.update(silent, {}, 0.3F, p);
  CHECK(hold.clearance(silent, p).ahead_m == Approx(0.5F));
}

TEST_CASE("moved clearance: what is ahead comes nearer when driving forward") {
  const Clearance c{1.0F, 2.0F};
  const Clearance m = moved(c, 0.5F, 0.3F, kDefaults);
  CHECK(m.ahead_m == Approx(0.94F));
  CHECK(m.behind_m == Approx(2.06F));
}

TEST_CASE("turning on the spot is not limited; disabled governor passes everything") {
  Frame f = open_room();
  f.distances_m.setConstant(0.2F);
  CHECK(govern({0.0F, 1.0F}, f, kDefaults).turn == Approx(1.0F));
  SafetyParams off = kDefaults;
  off.enabled = false;
  CHECK(govern({1.0F, 0.0F}, f, off).forward == Approx(1.0F));
}
