// The simulated world: ray casting, the sonar cone and Figure 11's echo
// rule, the tracked kinematics, collisions, world files.
#include "sim_support.hpp"

#include "corvid/drivers/sabertooth.hpp"
#include "corvid/sim/robot.hpp"
#include "corvid/sim/world.hpp"
#include "test_paths.hpp"

#include <cmath>

using namespace corvid;
using namespace corvid::sim;
using namespace corvid::test;

TEST_CASE("ray casting against literal geometry") {
  const World w = room(5.0);
  RayHit hit = cast_ray(w.segments, {1.0, 1.0}, {1.0, 0.0}, 10.0);
  REQUIRE(hit.hit);
  CHECK(hit.distance == Approx(4.0));
  CHECK(hit.cos_incidence == Approx(1.0));
  hit = cast_ray(w.segments, {1.0, 1.0}, {std::cos(kPi / 4), std::sin(kPi / 4)}, 10.0);
  CHECK(hit.distance == Approx(4.0 * std::sqrt(2.0)));
  CHECK(hit.cos_incidence == Approx(std::cos(kPi / 4)));
  CHECK_FALSE(cast_ray(w.segments, {1.0, 1.0}, {1.0, 0.0}, 3.0).hit);
}

TEST_CASE("a robot in the middle of a square room hears the walls at the expected distances") {
  const World w = room(5.0);
  SimRobot robot(w, RobotParams{}, clean(), 1);
  REQUIRE(robot.set_pose({2.5, 2.5, 0.0}));
  // Side and back sonars sit 0.15 m from the centre, square to a wall.
  CHECK(*robot.true_range_m(1) == Approx(2.35));
  CHECK(*robot.true_range_m(6) == Approx(2.35));
  CHECK(*robot.true_range_m(3) == Approx(2.35));
  CHECK(*robot.true_range_m(0) == Approx(2.35));  // toed out 15 degrees; the cone's direction at 0 degrees is head on
  REQUIRE(robot.set_pose({1.0, 2.5, kPi}));       // facing the west wall, 1 m away
  CHECK(*robot.true_range_m(0) == Approx(0.85));
  CHECK(*robot.true_range_m(7) == Approx(0.85));
}

TEST_CASE("no echo at grazing incidence") {
  const World w = room(5.0);
  const SonarParams one_ray = clean();  // the whole 40 degree cone
  SimRobot robot(w, RobotParams{}, one_ray, 1);
  // Sonar 1 looks right (-90 degrees); turning the robot turns its beam
  // away from the south wall's normal by the heading. At 30 degrees the
  // wall's nearest point in the cone lies on its edge, 0.91 / sin(80) away.
  REQUIRE(robot.set_pose({2.5, 1.0, 30.0 * kPi / 180.0}));
  const auto near = robot.true_range_m(1);
  REQUIRE(near);
  CHECK(*near > 0.9);
  REQUIRE(robot.set_pose({2.5, 1.0, 70.0 * kPi / 180.0}));
  const auto grazing = robot.true_range_m(1);
  // 70 degrees from the south wall's normal: reflected away. Only the far
  // east wall could echo, which sits at 20 degrees and so does.
  REQUIRE(grazing);
  CHECK(*grazing > 2.0);
  REQUIRE(robot.set_pose({2.5, 2.5, 0.0}));
  SonarParams narrow = one_ray;
  narrow.max_range_m = 1.0;
  SimRobot short_range(w, RobotParams{}, narrow, 1);
  REQUIRE(short_range.set_pose({2.5, 2.5, 0.0}));
  CHECK_FALSE(short_range.true_range_m(1));  // beyond range: nothing
}

TEST_CASE("acceleration limits: 1.0/s forward, 2.0/s turning") {
  const World w = room(5.0);
  SimRobot robot(w, RobotParams{}, clean(), 1);
  REQUIRE(robot.set_pose({2.5, 2.5, 0.0}));
  robot.set_track_power(1.0, 1.0);
  for (int i = 0; i < 30; ++i) robot.advance(0.01);
  CHECK(robot.forward() == Approx(0.3).margin(1e-9));
  // Distance: the integral of 0.4 m/s x t over 0.3 s = 0.018 m.
  CHECK(robot.pose().x == Approx(2.5 + 0.4 * 0.3 * 0.3 / 2.0).margin(1e-3));
  REQUIRE(robot.set_pose({2.5, 2.5, 0.0}));
  robot.set_track_power(1.0, -1.0);  // spin right
  for (int i = 0; i < 10; ++i) robot.advance(0.01);
  CHECK(robot.turn() == Approx(0.2).margin(1e-9));
  CHECK(robot.pose().heading < 0.0);  // clockwise
}

TEST_CASE("collisions stop the robot, are counted once, and never tunnel") {
  const World w = room(2.0);
  SimRobot robot(w, RobotParams{}, clean(), 1);
  REQUIRE(robot.set_pose({1.0, 1.0, 0.0}));
  robot.set_track_power(1.0, 1.0);
  for (int i = 0; i < 1000; ++i) robot.advance(0.01);  // 10 s at up to 0.4 m/s
  CHECK(robot.collisions() == 1);
  CHECK(robot.in_contact());
  CHECK(robot.pose().x < 2.0 - 0.15 + 1e-9);
  CHECK(robot.pose().x > 1.8);
  CHECK(robot.forward() == 0.0);
  robot.set_track_power(-1.0, -1.0);
  for (int i = 0; i < 100; ++i) robot.advance(0.01);
  CHECK_FALSE(robot.in_contact());
  CHECK(robot.pose().x < 1.8);
}

TEST_CASE("a thin leg wholly inside the footprint is a collision, and no start pose has one beside the body") {
  // Issue 22's probe found robots that started with a 2.4 cm chair leg
  // inside their footprint: no edge crossed it, so the pose passed as free,
  // and every later move rocked against it unseen.
  auto w = parse_world(
      "name = \"x\"\n[[walls]]\npoints = [[0,0],[3,0],[3,3],[0,3]]\n[[obstacles]]\nname = \"leg\"\n"
      "centre = [1.6, 1.45]\nradius = 0.012\n",
      "w.toml");
  REQUIRE(w.ok());
  SimRobot robot(*w, RobotParams{}, clean(), 1);
  // Centre 0.1 m ahead and 0.05 m to the right: inside the 0.3 m square.
  CHECK_FALSE(robot.footprint_free({1.5, 1.5, 0.0}));
  CHECK_FALSE(robot.set_pose({1.5, 1.5, 0.0}));
  // Turned 90 degrees the leg is 0.1 m to the right of the centre: inside.
  CHECK_FALSE(robot.footprint_free({1.5, 1.5, kPi / 2.0}));
  // 0.2 m ahead of the centre, beyond the front face: free, but not with
  // half a body of clearance.
  CHECK(robot.footprint_free({1.4, 1.45, 0.0}));
  CHECK_FALSE(robot.footprint_free({1.4, 1.45, 0.0}, 0.15));
  // Random start poses keep half a body (0.15 m) from it all round.
  Rng rng(3);
  for (int i = 0; i < 300; ++i) {
    const Pose p = robot.random_free_pose(rng);
    INFO("start " << p.x << ", " << p.y << ", " << p.heading);
    CHECK(robot.footprint_free(p, 0.15));
  }
}

TEST_CASE("the simulation is deterministic for a seed") {
  const World w = room(4.0);
  auto ranges = [&](std::uint64_t seed) {
    SimRobot robot(w, RobotParams{}, SonarParams{}, seed);
    Rng rng(seed);
    robot.set_pose(robot.random_free_pose(rng));
    std::vector<double> out;
    for (int i = 0; i < 50; ++i) {
      robot.set_track_power(0.5, 0.3);
      robot.advance(0.05);
      for (int s = 0; s < kSensorCount; ++s) out.push_back(robot.sonar_range_m(s).value_or(-1.0));
    }
    return out;
  };
  CHECK(ranges(3) == ranges(3));
  CHECK(ranges(3) != ranges(4));
}

TEST_CASE("malformed world files are refused with file, line and what is wrong") {
  CHECK_THAT(error_of("name = \"x\"\n[[walls]\n"), Catch::StartsWith("bad.toml:2:"));
  CHECK_THAT(error_of("name = \"x\"\ncolour = 3\n[[walls]]\npoints=[[0,0],[1,0],[1,1]]\n"),
             Catch::Contains("bad.toml:2: unknown key 'colour'"));
  CHECK_THAT(error_of("name = \"x\"\n[[walls]]\npoints = [[0,0],[1,0],[1]]\n"),
             Catch::Contains("bad.toml:3:") && Catch::Contains("a point must be [x, y]"));
  CHECK_THAT(error_of("name = \"x\"\n[[walls]]\npoints = [[0,0],[1,0]]\n"),
             Catch::Contains("needs at least 3 points, has 2"));
  CHECK_THAT(error_of("name = \"x\"\n"), Catch::Contains("at least one [[walls]]"));
  CHECK_THAT(error_of("name = \"x\"\n[[walls]]\npoints = [[0,0],[2,0],[2,2],[0,2]]\n[[obstacles]]\n"
                      "points = [[0.5,0.5],[1.5,0.5],[1.5,1.5],[0.5,1.5]]\n[starts]\nbad = { x = 1, y = 1 }\n"),
             Catch::Contains("bad.toml:7: start 'bad' is not inside the walls"));
  CHECK_THAT(load_world("/nonexistent/world.toml").error(), Catch::Contains("cannot open"));
}

TEST_CASE("the shipped worlds load and have free start poses") {
  for (const char* name :
       {"thesis-arena", "empty-room", "corridor", "cluttered", "thin-legs", "oblique", "doorway", "chairs", "person"}) {
    INFO(name);
    auto w = load_world(std::string(corvid::test::source_dir()) + "/worlds/" + name + ".toml");
    REQUIRE(w.ok());
    CHECK(w->name == name);
    CHECK_FALSE(w->starts.empty());
    SimRobot robot(*w, RobotParams{}, SonarParams{}, 1);
    Rng rng(1);
    const Pose p = robot.random_free_pose(rng);
    CHECK(robot.set_pose(p));
    for (const auto& [start, pose] : w->starts) {
      INFO(start);
      CHECK(robot.set_pose(pose));
    }
  }
}

TEST_CASE("round obstacles: circles in world files, and their errors") {
  auto w = parse_world(
      "name = \"x\"\n[[walls]]\npoints = [[0,0],[4,0],[4,4],[0,4]]\n[[obstacles]]\nname = \"leg\"\n"
      "centre = [2.0, 1.0]\nradius = 0.5\n",
      "w.toml");
  REQUIRE(w.ok());
  REQUIRE(w->obstacles.size() == 1);
  CHECK(w->obstacles[0].round);
  CHECK(w->obstacles[0].points.size() == kCircleSides);
  CHECK(w->obstacles[0].points[0].x == Approx(2.5));
  CHECK_FALSE(w->free({2.0, 1.0}));
  CHECK(w->free({2.0, 1.6}));
  // A ray towards the centre hits the circle's outline (16 sides: within 2 %).
  const RayHit hit = cast_ray(w->segments, {0.5, 1.0}, {1.0, 0.0}, 10.0);
  REQUIRE(hit.hit);
  CHECK(hit.round);
  CHECK(hit.distance == Approx(1.0).epsilon(0.02));
  CHECK(hit.normal.x < -0.98);  // faces back along the ray (a side of the 16-gon: within 11.25 degrees)
  CHECK_FALSE(cast_ray(w->segments, {0.5, 3.0}, {1.0, 0.0}, 10.0).round);  // the east wall is flat

  const std::string walls = "name = \"x\"\n[[walls]]\npoints = [[0,0],[4,0],[4,4],[0,4]]\n[[obstacles]]\n";
  CHECK_THAT(error_of(walls + "centre = [1, 1]\n"), Catch::Contains("needs radius = r"));
  CHECK_THAT(error_of(walls + "centre = [1, 1]\nradius = -1\n"), Catch::Contains("needs radius = r"));
  CHECK_THAT(error_of(walls + "centre = [1]\nradius = 1\n"), Catch::Contains("centre must be [x, y]"));
  CHECK_THAT(error_of(walls + "centre = [1, 1]\nradius = 1\npoints = [[0,0],[1,0],[1,1]]\n"),
             Catch::Contains("both points and a centre"));
  CHECK_THAT(error_of(walls + "points = [[0,0],[1,0],[1,1]]\ncolour = 1\n"),
             Catch::Contains("bad.toml:6:") && Catch::Contains("unknown key 'colour'"));
}

TEST_CASE("echo per Figure 11: a flat surface echoes only within specular_deg of the sonar's axis") {
  const World w = room(5.0);
  SimRobot robot(w, RobotParams{}, clean(), 1);  // a 40 degree cone
  // Sonar 1 looks right. Heading 50 degrees: its axis is 50 degrees off the
  // south wall's normal. The cone's edge is only 30 degrees off, which a
  // per-ray incidence rule would hear; the axis decides, and the east wall
  // (40 degrees off its own normal) answers instead, much farther away.
  REQUIRE(robot.set_pose({2.5, 1.0, 50.0 * kPi / 180.0}));
  const auto d = robot.true_range_m(1);
  REQUIRE(d);
  CHECK(*d > 2.0);
  SonarParams wide = clean();
  wide.specular_deg = 60.0;
  SimRobot lenient(w, RobotParams{}, wide, 1);
  REQUIRE(lenient.set_pose({2.5, 1.0, 50.0 * kPi / 180.0}));
  CHECK(*lenient.true_range_m(1) < 1.5);  // the south wall, heard at 60 degrees allowed
  // 40 degrees off: within 45, the south wall echoes.
  REQUIRE(robot.set_pose({2.5, 1.0, 40.0 * kPi / 180.0}));
  CHECK(*robot.true_range_m(1) < 1.5);

  // A round post answers from any angle: one sits in the beam's edge.
  auto with_post = parse_world(
      "name = \"p\"\n[[walls]]\npoints = [[0,0],[5,0],[5,5],[0,5]]\n[[obstacles]]\ncentre = [3.2, 0.5]\nradius = "
      "0.05\n",
      "p.toml");
  REQUIRE(with_post.ok());
  SimRobot near_post(*with_post, RobotParams{}, clean(), 1);
  REQUIRE(near_post.set_pose({2.5, 1.0, 50.0 * kPi / 180.0}));
  const auto post = near_post.true_range_m(1);
  REQUIRE(post);
  CHECK(*post < 1.0);
}

TEST_CASE("ray casting over a world's bounding circles finds exactly what casting over every segment finds") {
  auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml");
  REQUIRE(world.ok());
  Rng rng(4);
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec2 origin{3.2 * static_cast<double>(rng.uniform()), 3.2 * static_cast<double>(rng.uniform())};
    const double a = 2.0 * kPi * static_cast<double>(rng.uniform());
    const Vec2 dir{std::cos(a), std::sin(a)};
    const RayHit all = cast_ray(world->segments, origin, dir, 6.0);
    const RayHit culled = cast_ray(*world, origin, dir, 6.0);
    CHECK(all.hit == culled.hit);
    CHECK(all.distance == culled.distance);
    CHECK(all.round == culled.round);
    hits += all.round ? 1 : 0;
  }
  CHECK(hits > 10);  // the legs and pillars were in the way of some rays
}

TEST_CASE("the tracks can part from their commands: a dead zone, a weaker track, a different turn rate") {
  const World w = room(6.0);
  // Three seconds of one command from the room's centre, facing +x.
  auto drive = [&](const RobotParams& params, double left, double right) {
    SimRobot robot(w, params, clean(), 1);
    REQUIRE(robot.set_pose({3.0, 3.0, 0.0}));
    robot.set_track_power(left, right);
    for (int tick = 0; tick < 300; ++tick) robot.advance(0.01);
    return robot.pose();
  };
  const RobotParams nominal;
  // Nominal: straight ahead, 1 s to full speed then 2 s at it.
  const Pose straight = drive(nominal, 0.5, 0.5);
  CHECK(straight.y == Approx(3.0));
  CHECK(straight.heading == Approx(0.0).margin(1e-12));
  CHECK(straight.x - 3.0 == Approx(0.5 * nominal.max_speed_mps * (0.5 / 2.0 + 2.5)).margin(0.005));
  // Inside the dead zone the tracks do not move at all.
  RobotParams dead = nominal;
  dead.dead_zone = 0.2;
  const Pose stuck = drive(dead, 0.15, 0.15);
  CHECK(stuck.x == 3.0);
  CHECK(stuck.heading == 0.0);
  CHECK(drive(dead, 0.5, 0.5).x == Approx(straight.x));
  // A weaker left track veers a straight command to the left (counter-
  // clockwise: the heading grows).
  RobotParams weak = nominal;
  weak.left_track_gain = 0.8;
  CHECK(drive(weak, 0.5, 0.5).heading > 0.01);
  // Half the turn rate: half the heading change of a turn on the spot
  // (both ramp at the same rate, capped by the same acceleration).
  RobotParams slow = nominal;
  slow.turn_rate_scale = 0.5;
  const double turned = drive(nominal, 0.2, -0.2).heading, turned_slow = drive(slow, 0.2, -0.2).heading;
  CHECK(turned < 0.0);
  CHECK(turned_slow == Approx(turned / 2.0).epsilon(0.02));
}
