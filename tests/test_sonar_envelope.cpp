// Where the simulated sonar parts from the thesis's, the model the governor
// shares (issue 36): a beam wider than 40 degrees that hears its edges only
// nearer, thin targets heard less far, multipath's long valid readings off
// a face that sends the burst away, and dropouts that come in runs; and how
// the governor reads a chip's answer inside its minimum range.
#include "sim_support.hpp"

#include "corvid/obstacle_memory.hpp"

#include "corvid/sim/robot.hpp"
#include "corvid/sim/world.hpp"

#include <cmath>
#include <optional>

using namespace corvid;
using namespace corvid::sim;
using namespace corvid::test;

namespace {

constexpr double kLegRadiusM = 0.015;  // heard out to 3.22 m on the axis (sonar_cone.hpp's anchor)
const Pose kPose{10.0, 10.0, 0.0};

// What sonar 1 (looking right, -90 degrees, from (0.075, -0.15) in the
// body) hears of a chair leg whose near side is `surface_m` away at
// `bearing_deg` off its axis.
std::optional<double> leg_heard(const SonarParams& sonar, double surface_m, double bearing_deg) {
  const double axis = -kPi / 2.0 + bearing_deg * kPi / 180.0;
  const double centre_m = surface_m + kLegRadiusM;
  const World w = room_with_leg({10.075 + centre_m * std::cos(axis), 9.85 + centre_m * std::sin(axis)}, kLegRadiusM);
  SimRobot robot(w, RobotParams{}, sonar, 1);
  REQUIRE(robot.set_pose(kPose));
  return robot.true_range_m(1);
}

}  // namespace

TEST_CASE("a beam that falls off is heard at its edge only nearer, and a wider beam hears what 40 degrees misses") {
  SonarParams flat = clean();
  SonarParams falling = clean();
  falling.edge_sensitivity = 0.5;
  // On the axis the fall-off changes nothing.
  CHECK(leg_heard(flat, 3.1, 0.0).has_value());
  CHECK(leg_heard(falling, 3.1, 0.0).has_value());
  // At 18 of the cone's 20 degrees: reach 1 - 0.5 x 0.9^2 = 0.595, 1.92 m.
  CHECK(leg_heard(flat, 3.1, 18.0).has_value());
  CHECK_FALSE(leg_heard(falling, 2.1, 18.0).has_value());
  const auto near = leg_heard(falling, 1.8, 18.0);
  REQUIRE(near);
  CHECK(*near == Approx(1.8).margin(1e-5));
  // 25 degrees off the axis: outside the nominal cone, inside a 60 degree one.
  CHECK_FALSE(leg_heard(flat, 1.0, 25.0).has_value());
  SonarParams wide = clean();
  wide.cone_deg = 60.0;
  const auto heard = leg_heard(wide, 1.0, 25.0);
  REQUIRE(heard);
  CHECK(*heard == Approx(1.0).margin(1e-5));
}

TEST_CASE("thin targets heard at a share of the reference's range") {
  SonarParams half = clean();
  half.thin_range_scale = 0.5;  // 1.61 m for the 3 cm leg
  CHECK(leg_heard(clean(), 1.7, 0.0).has_value());
  CHECK(leg_heard(half, 1.5, 0.0).has_value());
  CHECK_FALSE(leg_heard(half, 1.7, 0.0).has_value());
}

TEST_CASE(
    "multipath: a face that sends the burst away brings it back long with status ok, unless an echo comes first") {
  // The wedge of test_sonar_cone: its apex points at sonar 1 from 0.4 m and
  // both its faces lie 60 degrees off the axis, silent, shadowing the wall.
  const std::string room = "name = \"corner\"\n[[walls]]\npoints = [[0,0],[5,0],[5,5],[0,5]]\n";
  auto w = parse_world(room + "[[obstacles]]\npoints = [[2.575,1.95],[3.075,1.084],[2.075,1.084]]\n", "corner.toml");
  REQUIRE(w.ok());
  const auto robot_with = [&](double multipath, double edge_range_m) {
    SonarParams sonar = clean();
    sonar.edge_range_m = edge_range_m;
    sonar.multipath_probability = multipath;
    SimRobot robot(*w, RobotParams{}, sonar, 7);
    REQUIRE(robot.set_pose({2.5, 2.5, 0.0}));
    return robot;
  };
  SimRobot silent = robot_with(0.0, 0.0);
  CHECK_FALSE(silent.sonar_range_m(1).has_value());
  SimRobot always = robot_with(1.0, 0.0);
  const auto long_m = always.sonar_range_m(1);
  REQUIRE(long_m);
  CHECK(*long_m == Approx(kMultipathStretch * 0.4).margin(1e-6));
  // A perfect sensor would still have heard nothing.
  CHECK_FALSE(always.last_true_range_m(1).has_value());
  // The corner's own echo arrives before the long way round.
  SimRobot corner = robot_with(1.0, 0.5);
  const auto first = corner.sonar_range_m(1);
  REQUIRE(first);
  CHECK(*first == Approx(0.4).margin(1e-6));
  // At a quarter of the rangings, a quarter of them long (4000 draws: sd 0.007).
  SimRobot some = robot_with(0.25, 0.0);
  int long_readings = 0;
  for (int k = 0; k < 4000; ++k) long_readings += some.sonar_range_m(1).has_value() ? 1 : 0;
  CHECK(long_readings / 4000.0 == Approx(0.25).margin(0.03));
}

TEST_CASE("dropouts in runs keep their share, and a run lasts the burst length on average") {
  const World w = room(5.0);
  const auto measure = [&](double burst, double& share, double& mean_run) {
    SonarParams sonar = clean();
    sonar.dropout_probability = 0.1;
    sonar.dropout_burst = burst;
    SimRobot robot(w, RobotParams{}, sonar, 11);
    REQUIRE(robot.set_pose({2.5, 2.5, 0.0}));
    constexpr int kRangings = 20000;
    int dropped = 0, runs = 0;
    bool was = false;
    for (int k = 0; k < kRangings; ++k) {
      const bool lost = !robot.sonar_range_m(0).has_value();
      dropped += lost ? 1 : 0;
      runs += lost && !was ? 1 : 0;
      was = lost;
    }
    share = static_cast<double>(dropped) / kRangings;
    mean_run = static_cast<double>(dropped) / std::max(1, runs);
  };
  double share = 0.0, run = 0.0;
  measure(1.0, share, run);
  CHECK(share == Approx(0.1).margin(0.01));
  // Independent: runs of 1 / (1 - p) = 1.11.
  CHECK(run == Approx(1.11).margin(0.05));
  measure(5.0, share, run);
  CHECK(share == Approx(0.1).margin(0.02));
  CHECK(run == Approx(5.0).margin(0.7));
}

TEST_CASE("a valid reading nearer than inside_minimum_answer_m is taken for a below-minimum one") {
  // What a unit that answers 17-18 cm inside its minimum reports
  // (test_srf02): a valid 0.18 m on sonar 6 (left side, front).
  Frame frame;
  frame.distances_m = Distances::Constant(6.0F);
  frame.status.fill(SensorStatus::no_echo);
  frame.distances_m(6) = 0.18F;
  frame.status[6] = SensorStatus::ok;
  const SafetyParams p;
  ObstacleMemory m;
  m.update(frame, {}, 0.0F, p);
  // One point 0.025 m out on the sonar's axis, as a below-minimum echo leaves.
  REQUIRE(m.size() == 1);
  CHECK(m.point(0).too_close);
  CHECK(m.point(0).y_m == Approx(0.175F).margin(1e-5));
  const float turn_left = m.limit({3.0F, 3.0F}, p).turn_left;
  CHECK(turn_left < 0.05F);
  // It hears nothing past: the point stays while the answer does.
  m.update(frame, {}, 0.0F, p);
  CHECK(m.size() == 1);
  // A reading of 0.40 m hears past it.
  frame.distances_m(6) = 0.40F;
  m.update(frame, {}, 0.0F, p);
  for (int i = 0; i < m.size(); ++i) CHECK_FALSE(m.point(i).too_close);
  // The rule off: the reading's arc at 0.18 m, five points, and a left
  // turn limited only by where they lie.
  SafetyParams off = p;
  off.inside_minimum_answer_m = 0.0F;
  frame.distances_m(6) = 0.18F;
  ObstacleMemory plain;
  plain.update(frame, {}, 0.0F, off);
  CHECK(plain.size() == 5);
  CHECK_FALSE(plain.point(0).too_close);
  CHECK(plain.limit({3.0F, 3.0F}, off).turn_left > turn_left);
}
