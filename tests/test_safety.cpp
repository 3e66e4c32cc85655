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

TEST_CASE("a sensor that is not ok counts as an obstacle at minimum range") {
  Frame f = open_room();
  f.status[7] = SensorStatus::failed;
  CHECK(forward_after(f, 0.6F) == Approx(0.0F));
  CHECK(forward_after(f, -0.6F) == Approx(-0.6F));
  f = open_room();
  f.status[4] = SensorStatus::no_echo;
  CHECK(forward_after(f, -0.6F) == Approx(0.0F));
}

TEST_CASE("turning on the spot is not limited; disabled governor passes everything") {
  Frame f = open_room();
  f.distances_m.setConstant(0.2F);
  CHECK(govern({0.0F, 1.0F}, f, kDefaults).turn == Approx(1.0F));
  SafetyParams off = kDefaults;
  off.enabled = false;
  CHECK(govern({1.0F, 0.0F}, f, off).forward == Approx(1.0F));
}
