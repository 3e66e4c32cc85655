// Movers (world.hpp): round obstacles that pace a path, as a person walks
// through a room. Each simulated robot walks its own copy of them with its
// clock; the sonars hear them where they are; they wait for the robot
// rather than walk into it, so a collision is always the robot's.
#include "corvid/sim/robot.hpp"
#include "corvid/sim/world.hpp"
#include "sim_support.hpp"

#include <catch2/catch.hpp>

#include <string>

using namespace corvid::sim;
using corvid::test::clean;
using corvid::test::error_of;

namespace {

// An 8 m room; a walker 20 cm across paces y = 4 from x = 1 to 7 at 0.5 m/s.
World walked_room() {
  auto w = parse_world(
      "name = \"walked\"\n[[walls]]\npoints = [[0,0],[8,0],[8,8],[0,8]]\n"
      "[[movers]]\nname = \"walker\"\nradius = 0.1\nspeed_mps = 0.5\npath = [[1, 4], [7, 4]]\n",
      "walked.toml");
  REQUIRE(w.ok());
  return *w;
}

void run_s(SimRobot& robot, double seconds) {
  for (int i = 0; i < static_cast<int>(seconds * 100.0 + 0.5); ++i) robot.advance(0.01);
}

Vec2 walker(const SimRobot& robot) {
  return robot.world().circles.at(0).centre;
}

}  // namespace

TEST_CASE("a mover paces its path to the end and back, at its speed") {
  const World w = walked_room();
  REQUIRE(w.movers.size() == 1);
  const Mover& m = w.movers[0];
  CHECK(m.path_m == 6.0);
  for (const auto& [travelled, x] :
       {std::pair{0.0, 1.0}, {3.0, 4.0}, {6.0, 7.0}, {9.0, 4.0}, {12.0, 1.0}, {13.5, 2.5}}) {
    INFO("travelled " << travelled);
    CHECK(w.mover_at(m, travelled).x == Approx(x));
    CHECK(w.mover_at(m, travelled).y == Approx(4.0));
  }
  // A path of legs: 3 m east, then 4 m north.
  auto bent = parse_world(
      "name = \"bent\"\n[[walls]]\npoints = [[0,0],[8,0],[8,8],[0,8]]\n"
      "[[movers]]\nradius = 0.1\nspeed_mps = 1\npath = [[1, 1], [4, 1], [4, 5]]\n",
      "bent.toml");
  REQUIRE(bent.ok());
  const Mover& b = bent->movers[0];
  CHECK(bent->mover_at(b, 5.0).x == Approx(4.0));
  CHECK(bent->mover_at(b, 5.0).y == Approx(3.0));
  CHECK(bent->mover_at(b, 12.0).x == Approx(3.0));  // 2 m back along the first leg
  CHECK(bent->mover_at(b, 12.0).y == Approx(1.0));
}

TEST_CASE("each robot walks its own movers with its clock, and its sonars hear them where they are") {
  const World w = walked_room();
  SimRobot robot(w, RobotParams{}, clean(), 1);
  SimRobot other(w, RobotParams{}, clean(), 1);
  // Facing the walker's line from 2 m below it, at its middle.
  REQUIRE(robot.set_pose({4.0, 2.0, corvid::test::kPi / 2.0}));
  const auto before = robot.true_range_m(0);
  run_s(robot, 1.0);
  CHECK(walker(robot).x == Approx(1.5));
  CHECK(walker(robot).y == Approx(4.0));
  // Its polygon moved with it, and the world it was made from did not.
  CHECK(robot.world().obstacles[0].points[0].x == Approx(1.6));
  CHECK(w.circles[0].centre.x == 1.0);
  CHECK(walker(other).x == 1.0);
  run_s(robot, 5.0);  // at x = 4, in front of the robot
  CHECK(walker(robot).x == Approx(4.0));
  const auto heard = robot.true_range_m(0);
  REQUIRE(heard.has_value());
  CHECK(*heard < 1.9);
  CHECK(*heard > 1.5);
  CHECK((!before.has_value() || *before > 3.0));
  // A robot standing far off the path: the walker turns at the end.
  run_s(robot, 9.0);  // 6 + 9 s: 7.5 m, 1.5 m back from x = 7
  CHECK(walker(robot).x == Approx(5.5));
  CHECK(robot.collisions() == 0);
}

TEST_CASE("a mover waits for a robot in its way, walks on when it leaves, turns back when it does not") {
  const World w = walked_room();
  // Standing across the walker's line at x = 4, facing +y: the walker
  // (from x = 1 at 0.5 m/s) comes up to it after about 5 s.
  SimRobot robot(w, RobotParams{}, clean(), 1);
  REQUIRE(robot.set_pose({4.0, 4.0, corvid::test::kPi / 2.0}));
  run_s(robot, 6.0);
  const double waiting_x = walker(robot).x;
  // A step short: the body's half-width, the walker's radius and
  // kMoverWait_m, less one tick's walk.
  const double short_of_x = 4.0 - robot.params().width_m / 2.0 - 0.1 - kMoverWait_m;
  CHECK(waiting_x < short_of_x + 0.006);
  CHECK(waiting_x > short_of_x - 0.006);
  run_s(robot, 1.0);
  CHECK(walker(robot).x == waiting_x);
  // The robot moves off the line: the walker goes on past where it stood.
  SimRobot leaving(w, RobotParams{}, clean(), 1);
  REQUIRE(leaving.set_pose({4.0, 4.0, corvid::test::kPi / 2.0}));
  run_s(leaving, 6.0);
  REQUIRE(leaving.set_pose({4.0, 6.0, corvid::test::kPi / 2.0}));
  run_s(leaving, 2.0);
  CHECK(walker(leaving).x > waiting_x + 0.9);
  // The robot stays: after kMoverPatience_s the walker turns back.
  run_s(robot, kMoverPatience_s);
  CHECK(walker(robot).x < waiting_x - 0.4);
  CHECK(robot.collisions() == 0);
}

TEST_CASE("a robot that drives into a waiting mover collides: the collision is the robot's") {
  const World w = walked_room();
  // On the line, facing the walker, which comes up and waits after 2 s.
  SimRobot driver(w, RobotParams{}, clean(), 1);
  REQUIRE(driver.set_pose({2.5, 4.0, corvid::test::kPi}));
  run_s(driver, 2.5);
  REQUIRE(walker(driver).x < 2.5 - driver.params().length_m / 2.0 - 0.1 - kMoverWait_m + 0.006);
  CHECK(driver.collisions() == 0);
  driver.set_track_power(1.0, 1.0);
  run_s(driver, 2.0);
  CHECK(driver.collisions() == 1);
}

TEST_CASE("movers in world files: their errors name the file and line") {
  const std::string room = "name = \"x\"\n[[walls]]\npoints = [[0,0],[4,0],[4,4],[0,4]]\n";
  CHECK_THAT(error_of(room + "[[movers]]\nradius = 0.1\nspeed_mps = 1\npath = [[1, 1]]\n"),
             Catch::Contains("bad.toml:4: movers entry needs path = [[x, y], [x, y], ...], two points or more"));
  CHECK_THAT(error_of(room + "[[movers]]\nradius = 0.1\nspeed_mps = 0\npath = [[1, 1], [2, 2]]\n"),
             Catch::Contains("bad.toml:4: movers entry needs speed_mps = v"));
  CHECK_THAT(error_of(room + "[[movers]]\nspeed_mps = 1\npath = [[1, 1], [2, 2]]\n"),
             Catch::Contains("bad.toml:4: movers entry needs radius = r"));
  CHECK_THAT(error_of(room + "[[movers]]\nradius = 0.1\nspeed_mps = 1\npath = [[1, 1], [2]]\n"),
             Catch::Contains("bad.toml:7: movers entry: a point must be [x, y]"));
  CHECK_THAT(error_of(room + "[[movers]]\nradius = 0.1\nspeed_mps = 1\npath = [[1, 1], [1, 1]]\n"),
             Catch::Contains("the path has no length"));
  CHECK_THAT(error_of(room + "[[movers]]\nradius = 0.1\nspeed_mps = 1\npath = [[1, 1], [2, 2]]\nlegs = 2\n"),
             Catch::Contains("bad.toml:8: movers entry: unknown key 'legs'"));
}
