#include "corvid/sim/experiment.hpp"
#include "corvid/sim/robot.hpp"
#include "corvid/sim/world.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace corvid;
using namespace corvid::sim;

namespace {
constexpr double kPi = 3.14159265358979323846;

World room(double size) {
  auto w = parse_world("name = \"room\"\n[[walls]]\npoints = [[0,0],[" + std::to_string(size) + ",0],[" +
                           std::to_string(size) + "," + std::to_string(size) + "],[0," + std::to_string(size) + "]]\n",
                       "room.toml");
  REQUIRE(w.ok());
  return *w;
}

SonarParams clean() {
  SonarParams s;
  s.noise_sd_m = 0.0;
  s.dropout_probability = 0.0;
  return s;
}

std::string error_of(const std::string& text) {
  auto w = parse_world(text, "bad.toml");
  REQUIRE_FALSE(w.ok());
  return w.error();
}
}  // namespace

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
  CHECK(*robot.true_range_m(0) == Approx(2.35));  // toed out 15 degrees; the cone's ray at 0 degrees is head on
  REQUIRE(robot.set_pose({1.0, 2.5, kPi}));       // facing the west wall, 1 m away
  CHECK(*robot.true_range_m(0) == Approx(0.85));
  CHECK(*robot.true_range_m(7) == Approx(0.85));
}

TEST_CASE("no echo at grazing incidence") {
  const World w = room(5.0);
  SonarParams one_ray = clean();
  one_ray.rays = 1;
  SimRobot robot(w, RobotParams{}, one_ray, 1);
  // Sonar 1 looks right (-90 degrees); turning the robot turns its beam
  // away from the south wall's normal by the heading.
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
  for (const char* name : {"thesis-arena", "empty-room", "corridor", "cluttered"}) {
    INFO(name);
    auto w = load_world(std::string(CORVID_SOURCE_DIR) + "/worlds/" + name + ".toml");
    REQUIRE(w.ok());
    CHECK(w->name == name);
    CHECK_FALSE(w->starts.empty());
    SimRobot robot(*w, RobotParams{}, SonarParams{}, 1);
    Rng rng(1);
    const Pose p = robot.random_free_pose(rng);
    CHECK(robot.set_pose(p));
  }
}

TEST_CASE("end to end: exploration and training beat the untrained model") {
  auto world = load_world(std::string(CORVID_SOURCE_DIR) + "/worlds/thesis-arena.toml");
  REQUIRE(world.ok());
  ExperimentConfig config = quick_experiment();
  config.phase_steps = {0, 1000};
  config.evaluation_steps = 300;
  config.generalization_pairs = {};
  // Averaged over three seeds so that the claim is about learning, not one
  // lucky trajectory (armhf's float results differ in the last bits).
  double untrained_accuracy = 0.0, trained_accuracy = 0.0, untrained_hold = 0.0, trained_hold = 0.0;
  for (std::uint64_t seed : {1U, 4U, 11U}) {
    const SeedResult r = run_seed(*world, config, seed);
    REQUIRE(r.phases.size() == 2);
    CHECK(r.phases[1].training_pairs > 900);
    untrained_accuracy += r.phases[0].prediction.direction_accuracy / 3.0;
    trained_accuracy += r.phases[1].prediction.direction_accuracy / 3.0;
    untrained_hold += r.phases[0].goals[0].reward.mean / 3.0;
    trained_hold += r.phases[1].goals[0].reward.mean / 3.0;
  }
  INFO("direction accuracy " << untrained_accuracy << " -> " << trained_accuracy);
  INFO("hold distance " << untrained_hold << " -> " << trained_hold);
  CHECK(untrained_accuracy < 0.53);
  CHECK(trained_accuracy > 0.56);
  CHECK(trained_hold > untrained_hold + 0.05);
}
