// The governor's obstacle memory: points on each echo's arc, moved by the
// commanded motion, forgotten by age or when a sonar hears past them, and
// the limits they put on driving and turning.
#include "step_rig.hpp"

#include "corvid/body.hpp"
#include "corvid/exploration.hpp"
#include "corvid/obstacle_memory.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace corvid;

namespace {

constexpr float kDeg = 3.14159265F / 180.0F;

// A frame in which only the sonars given a range report one; the others
// are stale (no reading: they neither place nor clear points).
Frame only(std::initializer_list<std::pair<int, float>> readings, SensorStatus status = SensorStatus::ok) {
  Frame f;
  f.status.fill(SensorStatus::stale);
  for (const auto& [sensor, range_m] : readings) {
    f.status[static_cast<std::size_t>(sensor)] = status;
    f.distances_m(sensor) = range_m;
  }
  return f;
}

int too_close_points(const ObstacleMemory& m) {
  int n = 0;
  for (int i = 0; i < m.size(); ++i) n += m.point(i).too_close ? 1 : 0;
  return n;
}

Frame silent() {
  return only({});
}

// Index of the point nearest (x, y).
int nearest_to(const ObstacleMemory& m, float x, float y) {
  int best = -1;
  float best_d = 1e9F;
  for (int i = 0; i < m.size(); ++i) {
    const float d = std::hypot(m.point(i).x_m - x, m.point(i).y_m - y);
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

// What the sonars read with a 3 cm leg at (x, y) in the robot frame and a
// far wall (3 m) beyond it: a sonar hears the leg when its centre lies in
// the cone (the exact cone), else the wall.
Frame leg_at(float x, float y) {
  Frame f;
  f.distances_m = Distances::Constant(3.0F);
  for (int i = 0; i < kSensorCount; ++i) {
    const SonarPlacement& p = kSonarPlacements[static_cast<std::size_t>(i)];
    const float dx = x - static_cast<float>(p.x_m), dy = y - static_cast<float>(p.y_m);
    float off = std::atan2(dy, dx) - static_cast<float>(p.axis_deg) * kDeg;
    off = std::remainder(off, 2.0F * 3.14159265F);
    if (std::abs(off) <= static_cast<float>(kSonarCone_deg) / 2.0F * kDeg)
      f.distances_m(i) = std::hypot(dx, dy) - 0.015F;
  }
  return f;
}

}  // namespace

TEST_CASE("an echo leaves five points on its cone's arc at the measured range, each covering its stretch") {
  const SafetyParams p;
  ObstacleMemory m;
  m.update(only({{7, 1.0F}}), {}, 0.0F, p);
  REQUIRE(m.size() == ObstacleMemory::kPointsPerEcho);
  // Sonar 7 sits at (0.15, 0.075) looking 15 degrees left; the 40 degree
  // cone in five stretches of 8 degrees: bearings -1, 7, 15, 23, 31.
  const float bearings_deg[] = {-1.0F, 7.0F, 15.0F, 23.0F, 31.0F};
  for (float b : bearings_deg) {
    const float x = 0.15F + std::cos(b * kDeg), y = 0.075F + std::sin(b * kDeg);
    INFO("bearing " << b);
    const int i = nearest_to(m, x, y);
    CHECK(m.point(i).x_m == Approx(x).margin(1e-5));
    CHECK(m.point(i).y_m == Approx(y).margin(1e-5));
    CHECK(m.point(i).radius_m == Approx(std::sin(4.0F * kDeg)));  // 0.0698 m: half a stretch at 1 m
    CHECK(m.point(i).age_s == 0.0F);
  }
  // Beyond stop_margin_m + 1 m an echo limits nothing: no points.
  ObstacleMemory far;
  far.update(only({{7, 1.35F}}), {}, 0.0F, p);
  CHECK(far.size() == 0);
}

TEST_CASE("points move with the commanded motion: back by the advance, turned against the robot's turn") {
  const SafetyParams p;  // 0.4 m/s, 1 rad/s at full speed
  ObstacleMemory m;
  m.update(only({{7, 1.0F}}), {}, 0.0F, p);
  // The central point: (0.15 + cos 15, 0.075 + sin 15) = (1.115926, 0.333819).
  const int i = nearest_to(m, 1.115926F, 0.333819F);
  REQUIRE(m.point(i).x_m == Approx(1.115926F));
  // Half speed ahead for 0.3 s: 0.5 * 0.4 * 0.3 = 0.06 m nearer.
  m.update(silent(), {0.5F, 0.0F}, 0.3F, p);
  CHECK(m.point(i).x_m == Approx(1.055926F));
  CHECK(m.point(i).y_m == Approx(0.333819F));
  CHECK(m.point(i).age_s == Approx(0.3F));
  // Half speed right for 0.3 s: the robot turns 0.15 rad clockwise, the
  // point 0.15 rad counter-clockwise about the centre:
  // x = 1.055926 cos 0.15 - 0.333819 sin 0.15 = 0.994184,
  // y = 1.055926 sin 0.15 + 0.333819 cos 0.15 = 0.487866.
  m.update(silent(), {0.0F, 0.5F}, 0.3F, p);
  CHECK(m.point(i).x_m == Approx(0.994184F));
  CHECK(m.point(i).y_m == Approx(0.487866F));
  // Backwards at full speed for 0.3 s: 0.12 m farther.
  m.update(silent(), {-1.0F, 0.0F}, 0.3F, p);
  CHECK(m.point(i).x_m == Approx(1.114184F));
}

TEST_CASE("points are forgotten after memory_timeout_s") {
  SafetyParams p;
  p.memory_timeout_s = 1.0F;
  ObstacleMemory m;
  m.update(only({{7, 1.0F}}), {}, 0.0F, p);
  for (int step = 1; step <= 3; ++step) {
    m.update(silent(), {}, 0.3F, p);
    CHECK(m.size() == 5);  // 0.9 s old at most
  }
  m.update(silent(), {}, 0.3F, p);
  CHECK(m.size() == 0);  // 1.2 s
  MemorySnapshot seen;
  m.snapshot(seen);
  REQUIRE(seen.forgotten == 5);
  CHECK(seen.forgotten_points[0].why == Forgotten::timeout);
  CHECK(seen.forgotten_points[0].placed_by == 7);
  CHECK(seen.forgotten_points[0].cleared_by == -1);
  // The governor off, or no points asked for: nothing is kept.
  p.memory_points = 0;
  m.update(only({{7, 1.0F}}), {}, 0.0F, p);
  CHECK(m.size() == 0);
}

TEST_CASE("a point beside the body that no cone covers outlives the timeout; one in a cone or far out does not") {
  SafetyParams p;
  p.memory_timeout_s = 1.0F;
  // Sonar 6's below-minimum point, (0.075, 0.175), on its axis.
  ObstacleMemory in_cone, blind, far;
  for (ObstacleMemory* m : {&in_cone, &blind}) {
    m->update(only({{6, 0.16F}}, SensorStatus::below_minimum), {}, 0.0F, p);
  }
  // Backing 0.05 m takes it to (0.125, 0.175), beside the front-left
  // corner, 0.215 m from the centre (inside the 0.226 m circle the corners
  // sweep): between sonar 7's cone (it lies 104 degrees off the forward
  // axis from sonar 7, which sees -5 to 35) and sonar 6's (27 degrees from
  // it; 70 to 110).
  blind.update(silent(), {-0.125F, 0.0F}, 1.0F, p);
  REQUIRE(blind.size() == 1);
  CHECK(blind.point(0).x_m == Approx(0.125F).margin(1e-5));
  // Sonar 1 hears a wall 0.3 m out on the right; backing 0.3 m puts its
  // points around (0.375, -0.45), 0.59 m out, in the blind wedge between
  // sonar 0 and sonar 1 too.
  far.update(only({{1, 0.3F}}), {}, 0.0F, p);
  far.update(silent(), {-0.75F, 0.0F}, 1.0F, p);
  REQUIRE(far.size() == 5);
  for (ObstacleMemory* m : {&in_cone, &blind, &far}) m->update(silent(), {}, 1.5F, p);
  CHECK(in_cone.size() == 0);
  CHECK(far.size() == 0);
  CHECK(blind.size() == 1);
  // Still kept much later, and still limiting a left turn into it.
  for (int k = 0; k < 100; ++k) blind.update(silent(), {}, 0.3F, p);
  REQUIRE(blind.size() == 1);
  CHECK(blind.limit({3.0F, 3.0F}, p).turn_left < 1.0F);
  // Driving 0.05 m forward brings it back onto sonar 6's axis; there it
  // ages out (at the next frame: a point's age is judged where it was).
  blind.update(silent(), {0.125F, 0.0F}, 1.0F, p);
  REQUIRE(blind.size() == 1);
  blind.update(silent(), {}, 0.3F, p);
  CHECK(blind.size() == 0);
}

TEST_CASE("a sonar that hears past a point clears it; one whose cone does not cover the point does not") {
  const SafetyParams p;
  ObstacleMemory m;
  m.update(only({{7, 0.6F}, {6, 0.5F}}), {}, 0.0F, p);
  REQUIRE(m.size() == 10);
  // Sonar 7 now hears 1.2 m: nothing on its arc at 0.6 m (its cone covers
  // all five points) and its new echo leaves five at 1.2 m. Sonar 6's
  // points, beside the robot, are outside sonar 7's cone and stay.
  m.update(only({{7, 1.2F}}), {}, 0.3F, p);
  CHECK(m.size() == 10);
  int at_old_range = 0, at_new_range = 0, beside = 0;
  for (int i = 0; i < m.size(); ++i) {
    const float from_seven = std::hypot(m.point(i).x_m - 0.15F, m.point(i).y_m - 0.075F);
    const float from_six = std::hypot(m.point(i).x_m - 0.075F, m.point(i).y_m - 0.15F);
    at_old_range += std::abs(from_seven - 0.6F) < 1e-3F ? 1 : 0;
    at_new_range += std::abs(from_seven - 1.2F) < 1e-3F ? 1 : 0;
    beside += std::abs(from_six - 0.5F) < 1e-3F ? 1 : 0;
  }
  CHECK(at_old_range == 0);
  CHECK(at_new_range == 5);
  CHECK(beside == 5);
  // The snapshot says which went and why: sonar 7's own five, heard past
  // by sonar 7 at 1.2 m.
  MemorySnapshot seen;
  m.snapshot(seen);
  REQUIRE(seen.forgotten == 5);
  for (int k = 0; k < seen.forgotten; ++k) {
    const ForgottenPoint& gone = seen.forgotten_points[static_cast<std::size_t>(k)];
    CHECK(gone.why == Forgotten::heard_past);
    CHECK(gone.placed_by == 7);
    CHECK(gone.cleared_by == 7);
    CHECK(gone.cleared_reading_m == Approx(1.2F));
    CHECK(std::hypot(gone.at_m[0] - 0.15F, gone.at_m[1] - 0.075F) == Approx(0.6F).margin(1e-3));
  }
  // Within 5 cm of the point is not past it (noise, dead reckoning): the
  // points at 0.6 m stay beside the new ones at 0.648 m (too far apart to
  // be taken for the same: 0.048 m > 0.648 sin 4).
  ObstacleMemory close;
  close.update(only({{7, 0.6F}}), {}, 0.0F, p);
  close.update(only({{7, 0.648F}}), {}, 0.3F, p);
  CHECK(close.size() == 10);
}

TEST_CASE("only a sonar looking the way a point was heard clears it: a flat face is silent from the side") {
  const SafetyParams p;
  ObstacleMemory m;
  // Sonar 7 (at (0.15, 0.075), looking 15 degrees left) hears something
  // 1.0 m out; its cone's left point, 31 degrees, is at (1.007, 0.590).
  m.update(only({{7, 1.0F}}), {}, 0.0F, p);
  REQUIRE(m.size() == 5);
  // Driving 0.93 m on brings that point beside sonar 6 (at (0.075, 0.15),
  // looking left, 90 degrees): 0.44 m out on its axis. Sonar 6 hears 1.2 m,
  // past it; but it looks 75 degrees away from the way the point was
  // heard, and a face that echoed to sonar 7 need not echo to it.
  m.update(silent(), {1.0F, 0.0F}, 0.93F / 0.4F, p);
  const int left = nearest_to(m, 0.077F, 0.590F);
  REQUIRE(left >= 0);
  REQUIRE(std::hypot(m.point(left).x_m - 0.077F, m.point(left).y_m - 0.590F) < 2e-3F);
  m.update(only({{6, 1.2F}}), {}, 0.0F, p);
  const int kept = nearest_to(m, 0.077F, 0.590F);
  CHECK(std::hypot(m.point(kept).x_m - 0.077F, m.point(kept).y_m - 0.590F) < 2e-3F);
  // The same point heard by sonar 6 itself is cleared by its reading past it.
  ObstacleMemory side;
  side.update(only({{6, 0.44F}}), {}, 0.0F, p);
  REQUIRE(side.size() == 5);
  side.update(only({{6, 1.2F}}), {}, 0.0F, p);
  CHECK(side.size() == 5);  // only the five new ones at 1.2 m
  CHECK(side.point(nearest_to(side, 0.075F, 0.59F)).y_m > 1.0F);
}

TEST_CASE("a leg that went into the blind wedge between the front cones still stops the robot") {
  // The front pair's cones (15 degrees toed out, 40 wide) leave the centre
  // line unseen nearer than 0.075 m / tan 5 = 0.86 m from the front face.
  // A leg 0.95 m ahead is heard at the cones' inner edges; driving on at
  // full speed (0.12 m a step) it is unseen from the next step on, and the
  // sonars hear the wall 3 m away.
  SafetyParams p;
  p.back_over_trail_s = 60.0F;  // backing only over the ground it came over
  ObstacleMemory m;
  EchoHold hold;
  DrivenTrail trail;
  float leg_x = 0.15F + 0.95F;
  MotorState commanded{};
  Clearance room{};
  for (int step = 0; step < 7; ++step) {
    const Frame f = leg_at(leg_x, 0.0F);
    INFO("step " << step << ", leg " << leg_x - 0.15F << " m ahead of the front face");
    if (step == 0) {
      CHECK(f.distances_m(0) < 1.0F);
      CHECK(f.distances_m(7) < 1.0F);
    } else {
      CHECK(f.distances_m(0) == 3.0F);  // unseen
      CHECK(f.distances_m(7) == 3.0F);
    }
    hold.update(f, commanded, step == 0 ? 0.0F : 0.3F, p);
    m.update(f, commanded, step == 0 ? 0.0F : 0.3F, p);
    trail.update(commanded, step == 0 ? 0.0F : 0.3F, p);
    room = governed_room(hold, m, trail, f, p);
    // This frame alone allows full speed from the first unseen step on.
    if (step > 0) CHECK(govern({1.0F, 0.0F}, f, p).forward == 1.0F);
    commanded = {1.0F, 0.0F};
    leg_x -= 0.12F;
  }
  // The leg is now 0.23 m ahead of the front face (the last frame's), less
  // than the stop margin: no advance. What holds it are the points at the
  // cones' inner edges (bearing 1 degree off the centre line, at the 0.938 m
  // heard, radius 0.938 sin 4), moved 0.72 m nearer: the gap to the front
  // face is 0.938 cos 1 - 0.72 - 0.938 sin 4 = 0.152 m.
  const float heard_m = std::hypot(0.95F, 0.075F) - 0.015F;
  CHECK(room.ahead_m == Approx(heard_m * std::cos(1.0F * kDeg) - 0.72F - heard_m * std::sin(4.0F * kDeg)).margin(2e-3));
  CHECK(govern({1.0F, 0.0F}, room, p).forward == 0.0F);
  // Backing away is free: the memory holds nothing behind, and the robot
  // came 0.72 m the other way (the driven trail).
  CHECK(govern({-1.0F, 0.0F}, room, p).forward == -1.0F);
  // The memory off: the same frames would let it drive on.
  SafetyParams off = p;
  off.memory_points = 0;
  CHECK(m.limit(hold.clearance(leg_at(leg_x + 0.12F, 0.0F), off), off).ahead_m == 3.0F);
}

TEST_CASE("a point inside the circle the footprint sweeps limits turning towards it, not away from it") {
  SafetyParams p;  // 0.03 m turn margin, 0.7 s lookahead, 1 rad/s
  ObstacleMemory m;
  // Sonar 6 (left side, front; at (0.075, 0.15)) hears something 5 cm
  // away, beside the front-left corner. No SRF02 measures that near (the
  // next case); with inside_minimum_answer_m off, the memory takes it as
  // given, and this is the arc's geometry at it.
  p.inside_minimum_answer_m = 0.0F;
  m.update(only({{6, 0.05F}}), {}, 0.0F, p);
  REQUIRE(m.size() == 5);
  const Clearance room = m.limit({3.0F, 3.0F}, p);
  // Binding: the point at bearing 74 degrees from sonar 6, (0.0888, 0.1981),
  // 0.2171 m from the centre, radius 0.01 m. The footprint grown by its
  // radius (0.16 x 0.16 half-sides) holds the circle of that radius from
  // asin(0.16 / 0.2171) = 47.49 degrees down in the first quadrant; the
  // point, at 65.86 degrees, is 18.37 degrees from it clockwise, less the
  // margin 0.03 / 0.2171 rad (7.92 degrees): 10.45 degrees = 0.1824 rad in
  // 0.7 s, 0.261 of full turn speed. A left turn turns the front-left corner
  // into it; a right turn takes it away.
  CHECK(room.turn_left == Approx(0.2606F).margin(2e-3));
  CHECK(room.turn_right == 1.0F);
  CHECK(govern({0.0F, -1.0F}, room, p).turn == Approx(-0.2606F).margin(2e-3));
  CHECK(govern({0.0F, 1.0F}, room, p).turn == 1.0F);
  // Beside the body, not in its path: straight motion is not limited.
  CHECK(room.ahead_m == 3.0F);
  CHECK(room.behind_m == 3.0F);

  // 10 cm away the points lie outside the swept circle (0.212 m + radius):
  // turning is free both ways.
  ObstacleMemory outside;
  outside.update(only({{6, 0.10F}}), {}, 0.0F, p);
  REQUIRE(outside.size() == 5);
  const Clearance free_room = outside.limit({3.0F, 3.0F}, p);
  CHECK(free_room.turn_left == 1.0F);
  CHECK(free_room.turn_right == 1.0F);
}

TEST_CASE("a below-minimum echo is placed where the nearest obstacle could be, and limits turning into it") {
  const SafetyParams p;
  const float minimum_m = 0.16F;
  // Sonar 6 reads below its minimum range: something is nearer than
  // 0.16 m, anywhere in its cone. One point on its axis 0.025 m out, at
  // (0.075, 0.175): 0.1904 m from the centre, inside the 0.226 m circle the
  // corners (grown by its 0.01 m radius) sweep. At 66.80 degrees it is 9.60
  // degrees clockwise of where the front-left corner's arc ends
  // (asin(0.16 / 0.1904) = 57.20), less the 0.03 / 0.1904 rad margin
  // (9.03 degrees): 0.57 degrees = 0.0100 rad in 0.7 s, 0.014 of full turn
  // speed. The other way the back-left corner is 56.0 degrees off.
  ObstacleMemory m;
  m.update(only({{6, minimum_m}}, SensorStatus::below_minimum), {}, 0.0F, p);
  REQUIRE(m.size() == 1);
  CHECK(m.point(0).x_m == Approx(0.075F).margin(1e-5));
  CHECK(m.point(0).y_m == Approx(0.175F).margin(1e-5));
  CHECK(m.point(0).too_close);
  Clearance room = m.limit({3.0F, 3.0F}, p);
  CHECK(room.turn_left == Approx(0.0143F).margin(1e-3));
  CHECK(room.turn_right == 1.0F);
  CHECK(room.ahead_m == 3.0F);  // beside the body, not in its path
  CHECK(m.nearest_m() == Approx(0.015F).margin(1e-5));

  // Sonar 5 (left side, rear) too: a face along the left side. Either turn
  // swings a corner into it; driving out along it stays free.
  m.update(only({{5, minimum_m}, {6, minimum_m}}, SensorStatus::below_minimum), {}, 0.0F, p);
  REQUIRE(m.size() == 2);
  room = m.limit({3.0F, 3.0F}, p);
  CHECK(room.turn_left == Approx(0.0143F).margin(1e-3));
  CHECK(room.turn_right == Approx(0.0143F).margin(1e-3));
  CHECK(room.ahead_m == 3.0F);
  CHECK(room.behind_m == 3.0F);

  // Back sonar 4 (at (-0.15, 0.075), 165 degrees) below its minimum: the
  // point at (-0.1741, 0.0815) stops a left turn, which swings the
  // back-left corner into it, and backing up; a right turn stays free.
  ObstacleMemory back;
  back.update(only({{4, minimum_m}}, SensorStatus::below_minimum), {}, 0.0F, p);
  REQUIRE(back.size() == 1);
  room = back.limit({3.0F, 3.0F}, p);
  CHECK(room.turn_left < 0.05F);
  CHECK(room.turn_right == 1.0F);
  CHECK(room.behind_m == Approx(0.0141F).margin(1e-3));

  // The same sonar reading a range again has heard past it: gone, even
  // though the point is not wholly inside its cone (an arc's point would be
  // kept). Another sonar's reading does not clear it.
  m.update(only({{5, 0.5F}}), {}, 0.0F, p);
  REQUIRE(too_close_points(m) == 1);
  CHECK(m.point(nearest_to(m, 0.075F, 0.175F)).too_close);
  m.update(only({{6, 0.5F}}), {}, 0.0F, p);
  CHECK(too_close_points(m) == 0);
  // Still below its minimum while the robot creeps along: the point is
  // refreshed where it was (the robot moved less than a point's width),
  // not piled up.
  ObstacleMemory creeping;
  for (int k = 0; k < 20; ++k) {
    creeping.update(only({{6, minimum_m}}, SensorStatus::below_minimum), {0.1F, 0.0F}, 0.3F, p);
  }
  CHECK(creeping.size() == 1);
}

TEST_CASE("exploration's babbling is held to the memory's turn limits") {
  ExplorationParams e;
  e.kind = ExplorationKind::babble;
  Explorer explorer(e);
  Rng rng(4);
  Frame last;
  last.distances_m = Distances::Constant(3.0F);
  Clearance no_turn{3.0F, 3.0F};
  no_turn.turn_left = 0.0F;
  no_turn.turn_right = 0.0F;
  no_turn.ahead_m = 0.2F;  // and nothing ahead to drive into
  for (int i = 0; i < 200; ++i) {
    Plan plan;
    plan.explored = true;
    explorer.choose(plan, last, no_turn, SafetyParams{}, rng);
    CHECK(plan.motors.turn == 0.0F);
    CHECK(plan.motors.forward <= 0.0F);
  }
}

namespace {
// A source of plans that ignores the governor: full speed ahead, always.
class Reckless final : public PlanSource {
 public:
  Plan plan(const Planner&, const History&, const Clearance&, Goal, float, Rng&) const override {
    Plan p;
    p.motors = {1.0F, 0.0F};
    p.action = Action::accelerate;
    return p;
  }
};
}  // namespace

TEST_CASE("the control step holds whatever chose the motors to the governor before commanding the tracks") {
  test::StepRig rig;
  const Reckless reckless;
  rig.source = &reckless;
  CHECK(rig.run(ControlMode::goal).plan.motors.forward == 1.0F);  // open room: allowed
  rig.bus.chip(0x77)->range_cm = 20.0;                            // front-left: 0.20 m, inside the stop margin
  rig.run(ControlMode::goal);
  const StepResult& r = rig.run(ControlMode::goal);
  CHECK(r.plan.motors.forward == 0.0F);
  CHECK(r.applied.forward == 0.0F);
  CHECK(rig.serial.motor1() == 0.0F);
  CHECK(rig.serial.motor2() == 0.0F);
  // And the memory it governed with is in the result, for the status.
  CHECK(r.memory.count > 0);
  CHECK(r.memory.shown == std::min(r.memory.count, MemorySnapshot::kShown));
}
