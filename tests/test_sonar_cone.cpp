// The sonar's cone without gaps: each echo comes from the geometry of the
// whole cone, checked against a dense fan of rays with the same Figure 11
// rule per ray, and a thin chair leg is heard wherever it stands in the cone.
#include "sim_support.hpp"

#include "corvid/sim/robot.hpp"
#include "corvid/sim/sonar_cone.hpp"
#include "corvid/sim/world.hpp"
#include "test_paths.hpp"

#include <cmath>
#include <optional>
#include <string>
#include <vector>

using namespace corvid;
using namespace corvid::sim;
using namespace corvid::test;

namespace {

Vec2 to_world(const Pose& pose, const Vec2& local) {
  const double c = std::cos(pose.heading), s = std::sin(pose.heading);
  return {pose.x + c * local.x - s * local.y, pose.y + s * local.x + c * local.y};
}

// The echoes of faces and round things only, the thesis's model, as the
// fan of rays below hears them: corners silent.
SonarParams faces_only() {
  SonarParams s = clean();
  s.edge_range_m = 0.0;
  return s;
}

// The same room without its round obstacles: the reference casts rays at
// those as true circles.
World without_circles(const World& w) {
  World flat = w;
  flat.obstacles.clear();
  for (const Polygon& o : w.obstacles) {
    if (!o.round) flat.obstacles.push_back(o);
  }
  flat.build_segments();
  return flat;
}

// First hit of a ray on a circle, if any.
std::optional<double> ray_circle(const Vec2& o, const Vec2& dir, const Circle& c) {
  const double wx = c.centre.x - o.x, wy = c.centre.y - o.y;
  const double along = wx * dir.x + wy * dir.y;
  const double off2 = wx * wx + wy * wy - along * along;
  if (off2 > c.radius * c.radius) return std::nullopt;
  const double t = along - std::sqrt(c.radius * c.radius - off2);
  if (t <= 0.0) return std::nullopt;
  return t;
}

// The reference: `rays` rays evenly across the cone, edges included. Each
// stops at the first surface it meets; that surface echoes if it is round
// and within its detection range, or flat and facing within specular_deg
// of the sonar's axis; the nearest echoing ray gives the range.
std::optional<double> dense_reference(const World& world, const World& flat, const SonarParams& sonar, const Pose& pose,
                                      int sensor, int rays) {
  const SonarMount m = default_mounts(RobotParams{})[static_cast<std::size_t>(sensor)];
  const Vec2 o = to_world(pose, m.offset);
  const double axis = pose.heading + m.angle;
  const Vec2 axis_dir{std::cos(axis), std::sin(axis)};
  const double half = sonar.cone_deg * kPi / 360.0;
  const double cos_specular = std::cos(sonar.specular_deg * kPi / 180.0);
  std::optional<double> nearest;
  for (int k = 0; k < rays; ++k) {
    const double a = axis - half + 2.0 * half * k / (rays - 1);
    const Vec2 dir{std::cos(a), std::sin(a)};
    const RayHit hit = cast_ray(flat, o, dir, sonar.max_range_m);
    double d = hit.hit ? hit.distance : sonar.max_range_m;
    bool echoes = hit.hit && (hit.round || -(hit.normal.x * axis_dir.x + hit.normal.y * axis_dir.y) >= cos_specular);
    for (const Circle& c : world.circles) {
      const auto t = ray_circle(o, dir, c);
      if (t && *t < d) {
        d = *t;
        echoes = *t <= round_echo_range_m(c.radius, sonar.thin_reference_radius_m, sonar.thin_reference_range_m,
                                          sonar.max_range_m);
      }
    }
    if (echoes && (!nearest || d < *nearest)) nearest = d;
  }
  return nearest;
}

}  // namespace

TEST_CASE("the cone's echo is the nearest a dense fan of rays finds, in every shipped world") {
  // 4001 rays: 0.01 degrees apart. Where the nearest echoing point lies at
  // the end of a face or of a face's unhidden part, the nearest ray can miss
  // it by one spacing; the distance grows there by at most d tan(i) per
  // radian, i the incidence on the face. An echoing face is within 45
  // degrees of the axis and a ray within 20 of it, so i <= 65 degrees and
  // at d <= 6 m the fan overshoots by at most 6 x 2.15 x 1.75e-4 = 2.3 mm.
  // The cone's own answer is the true least distance: never above the fan's.
  constexpr int kRays = 4001;
  constexpr double kToleranceM = 0.0025;
  const SonarParams sonar = faces_only();
  for (const char* name : {"thesis-arena", "empty-room", "corridor", "cluttered", "oblique", "doorway"}) {
    INFO(name);
    auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/" + name + ".toml");
    REQUIRE(world.ok());
    const World flat = without_circles(*world);
    SimRobot robot(*world, RobotParams{}, sonar, 1);
    Rng rng(11);
    int echoes = 0, compared = 0;
    double worst = 0.0;
    for (int i = 0; i < 60; ++i) {
      const Pose pose = robot.random_free_pose(rng);
      for (int s = 0; s < kSensorCount; ++s) {
        INFO("pose " << pose.x << ", " << pose.y << ", " << pose.heading << " sonar " << s);
        const auto cone = robot.true_range_at(pose, s);
        const auto fan = dense_reference(*world, flat, sonar, pose, s, kRays);
        ++compared;
        REQUIRE(cone.has_value() == fan.has_value());
        if (!cone) continue;
        ++echoes;
        CHECK(*cone <= *fan + 1e-9);
        CHECK(*fan - *cone <= kToleranceM);
        worst = std::max(worst, *fan - *cone);
      }
    }
    INFO("worst difference " << worst << " m over " << compared);
    CHECK(echoes > compared / 2);  // the comparison is mostly of echoes, not of silences
  }
}

TEST_CASE("a 3 cm chair leg anywhere inside the cone is heard at its range, and not just outside the cone") {
  const SonarParams sonar = clean();
  constexpr double kLegRadiusM = 0.015;
  // Heard out to 3.05 m x cbrt(15 / 12.7) = 3.22 m (the dowel anchor).
  const double heard_m =
      round_echo_range_m(kLegRadiusM, sonar.thin_reference_radius_m, sonar.thin_reference_range_m, sonar.max_range_m);
  CHECK(heard_m == Approx(3.22).margin(0.01));
  const double half = sonar.cone_deg * kPi / 360.0;
  Rng rng(5);
  const Pose pose{10.0, 10.0, 0.0};
  for (int trial = 0; trial < 400; ++trial) {
    const int s = static_cast<int>(rng.uniform() * kSensorCount) % kSensorCount;
    const SonarMount m = default_mounts(RobotParams{})[static_cast<std::size_t>(s)];
    const Vec2 o = to_world(pose, m.offset);
    const double axis = pose.heading + m.angle;
    // Bearings across the full width, ranges out to the detection range.
    const double bearing = half * (2.0 * static_cast<double>(rng.uniform()) - 1.0);
    const double surface_m = 0.2 + (heard_m - 0.21) * static_cast<double>(rng.uniform());
    const double centre_m = surface_m + kLegRadiusM;
    const Vec2 leg{o.x + centre_m * std::cos(axis + bearing), o.y + centre_m * std::sin(axis + bearing)};
    INFO("sonar " << s << " bearing " << bearing * 180.0 / kPi << " deg, leg surface at " << surface_m << " m");
    const World inside = room_with_leg(leg, kLegRadiusM);
    SimRobot robot(inside, RobotParams{}, sonar, 1);
    REQUIRE(robot.set_pose(pose));
    const auto heard = robot.true_range_m(s);
    REQUIRE(heard);
    // The file keeps 6 decimals of the centre: micrometres.
    CHECK(*heard == Approx(surface_m).margin(1e-5));

    // Just outside the cone's edge, on the same side: the whole leg beyond
    // the edge by 0.2 degrees. Nothing else is in range: silence.
    const double edge = (bearing >= 0.0 ? 1.0 : -1.0) * (half + std::asin(kLegRadiusM / centre_m) + 0.2 * kPi / 180.0);
    const Vec2 out{o.x + centre_m * std::cos(axis + edge), o.y + centre_m * std::sin(axis + edge)};
    const World outside = room_with_leg(out, kLegRadiusM);
    SimRobot beside(outside, RobotParams{}, sonar, 1);
    REQUIRE(beside.set_pose(pose));
    CHECK_FALSE(beside.true_range_m(s));
  }
}

TEST_CASE("a thin leg is heard out to its detection range and not beyond, a pillar farther") {
  const SonarParams sonar = clean();
  const Pose pose{10.0, 10.0, 0.0};
  // Sonar 1 looks right (-90 degrees) from (0.075, -0.15) in the body.
  auto heard_at = [&](double surface_m, double radius_m) {
    const World w = room_with_leg({10.075, 10.0 - 0.15 - surface_m - radius_m}, radius_m);
    SimRobot robot(w, RobotParams{}, sonar, 1);
    REQUIRE(robot.set_pose(pose));
    return robot.true_range_m(1);
  };
  CHECK(heard_at(3.15, 0.015));
  CHECK_FALSE(heard_at(3.30, 0.015));
  // A 10 cm pillar: 3.05 m x cbrt(50 / 12.7) = 4.81 m.
  CHECK(heard_at(4.75, 0.05));
  CHECK_FALSE(heard_at(4.90, 0.05));
}

TEST_CASE("a face hidden behind a flat face that echoes nothing is not heard") {
  // A board 60 degrees from sonar 1's axis (its normal 60 degrees off)
  // stands across the cone between the sonar and the south wall: it sends
  // the sound away and shadows the wall, which is heard only past the
  // board's lower corner (3.192, 0.171), 2.441 m away instead of 2.35 m straight ahead.
  auto w = parse_world(
      "name = \"board\"\n[[walls]]\npoints = [[0,0],[5,0],[5,5],[0,5]]\n[[obstacles]]\n"
      "points = [[1.975,2.239],[3.175,0.161],[3.192,0.171],[1.992,2.249]]\n",
      "board.toml");
  REQUIRE(w.ok());
  SimRobot robot(*w, RobotParams{}, faces_only(), 1);
  REQUIRE(robot.set_pose({2.5, 2.5, 0.0}));
  const auto d = robot.true_range_m(1);
  REQUIRE(d);
  CHECK(*d == Approx(2.35 / std::sin(std::atan2(2.179, 0.617))).margin(0.002));
  const World flat = without_circles(*w);
  const auto fan = dense_reference(*w, flat, faces_only(), {2.5, 2.5, 0.0}, 1, 4001);
  REQUIRE(fan);
  CHECK(*fan - *d <= 0.0025);
  CHECK(*d <= *fan + 1e-9);
}

TEST_CASE("a box's corner whose faces send the sound away echoes only with edge echoes on, within their range") {
  // A wedge's apex points at sonar 1 (at (2.575, 2.35), looking south)
  // from 0.4 m: its faces lie 60 degrees from the sonar's axis, so they
  // echo nothing, and the wedge (its base corners 21.5 degrees off the
  // axis) shadows the south wall across the whole cone. The corner itself
  // diffracts.
  const std::string room = "name = \"corner\"\n[[walls]]\npoints = [[0,0],[5,0],[5,5],[0,5]]\n";
  const std::string wedge = "[[obstacles]]\npoints = [[2.575,1.95],[3.075,1.084],[2.075,1.084]]\n";
  auto w = parse_world(room + wedge, "corner.toml");
  REQUIRE(w.ok());
  const auto range_with = [&](const World& world, double edge_range_m) {
    SonarParams sonar = clean();
    sonar.edge_range_m = edge_range_m;
    SimRobot robot(world, RobotParams{}, sonar, 1);
    REQUIRE(robot.set_pose({2.5, 2.5, 0.0}));
    return robot.true_range_m(1);
  };
  CHECK_FALSE(range_with(*w, 0.0).has_value());
  const auto near = range_with(*w, 0.5);
  REQUIRE(near.has_value());
  CHECK(*near == Approx(0.4).margin(1e-9));
  CHECK_FALSE(range_with(*w, 0.35).has_value());
  // A board parallel to the wedge's right face, 0.35 m out on the
  // corner's ray and as silent (60 degrees off the axis), its ends outside
  // the cone, hides the corner.
  auto hidden = parse_world(
      room + wedge + "[[obstacles]]\npoints = [[2.45,2.2165],[2.975,1.307],[2.9663,1.302],[2.4413,2.2115]]\n",
      "hidden.toml");
  REQUIRE(hidden.ok());
  CHECK_FALSE(range_with(*hidden, 0.5).has_value());
}

TEST_CASE("a round obstacle wholly behind a sonar's face is not heard, however near its apex") {
  // Found by fuzz_world: a pillar 1 m across whose centre lies 1.6 m behind
  // the transducer, within a radius of both the cone's edge lines, was
  // heard at a negative range through its tangents.
  const SonarParams sonar = clean();
  for (const double behind_m : {1.05, 1.6, 3.0}) {
    INFO(behind_m << " m behind");
    const World w = room_with_leg({10.0 - behind_m, 10.0}, 1.0);
    const std::vector<double> heard_m{sonar.max_range_m};
    Cone cone;
    cone.origin = {10.0, 10.0};
    cone.axis_rad = 0.0;
    cone.half_width_rad = sonar.cone_deg * kPi / 360.0;
    cone.tan_half_width = std::tan(cone.half_width_rad);
    cone.max_range_m = sonar.max_range_m;
    cone.cos_specular = std::cos(sonar.specular_deg * kPi / 180.0);
    cone.edge_range_m = 0.0;
    CHECK_FALSE(cone_echo_m(w, heard_m, cone));
  }
}
