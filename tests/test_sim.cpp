#include "corvid/drivers/sabertooth.hpp"
#include "corvid/sim/experiment.hpp"
#include "corvid/sim/oracle.hpp"
#include "corvid/sim/results_json.hpp"
#include "corvid/sim/robot.hpp"
#include "corvid/sim/seed_json.hpp"
#include "corvid/sim/survey.hpp"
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
  double untrained_forward = 0.0, trained_forward = 0.0, untrained_maximize = 0.0, trained_maximize = 0.0;
  for (std::uint64_t seed : {1U, 4U, 11U}) {
    const SeedResult r = run_seed(*world, config, seed);
    REQUIRE(r.phases.size() == 2);
    CHECK(r.phases[1].training_pairs > 900);
    untrained_accuracy += r.phases[0].test_log.direction_accuracy / 3.0;
    trained_accuracy += r.phases[1].test_log.direction_accuracy / 3.0;
    untrained_hold += r.phases[0].goals[0].reward.mean / 3.0;
    trained_hold += r.phases[1].goals[0].reward.mean / 3.0;
    untrained_forward += r.phases[0].goals[2].reward.mean / 3.0;
    trained_forward += r.phases[1].goals[2].reward.mean / 3.0;
    untrained_maximize += r.phases[0].goals[1].reward.mean / 3.0;
    trained_maximize += r.phases[1].goals[1].reward.mean / 3.0;
  }
  INFO("direction accuracy " << untrained_accuracy << " -> " << trained_accuracy);
  INFO("hold distance " << untrained_hold << " -> " << trained_hold);
  INFO("keep forward distance " << untrained_forward << " -> " << trained_forward);
  INFO("maximize distances " << untrained_maximize << " -> " << trained_maximize);
  CHECK(untrained_accuracy < 0.53);
  CHECK(trained_accuracy > 0.56);
  // In the calibrated arena the chair's legs stand in the middle, so
  // holding 1 m is rarely possible (a survey's p90 is -0.47) and 1000 steps
  // of experience barely move it; the other two goals gain clearly.
  CHECK(trained_forward > untrained_forward + 0.3);
  CHECK(trained_maximize > untrained_maximize + 0.1);
  CHECK(trained_hold > untrained_hold - 0.1);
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
  SimRobot robot(w, RobotParams{}, clean(), 1);  // a 40 degree cone of 9 rays
  // Sonar 1 looks right. Heading 50 degrees: its axis is 50 degrees off the
  // south wall's normal. The cone's edge ray is only 30 degrees off, which
  // the old per-ray rule heard; the axis decides now, and the east wall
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

TEST_CASE("the oracle predicts what the simulated robot then reads") {
  const World w = room(5.0);
  SimConfig config;
  config.sonar = clean();
  SimulatedCorvid sim(w, config, 1);
  REQUIRE(sim.robot().set_pose({1.2, 2.5, kPi}));  // facing the west wall, about 1 m away
  const Srf02ArrayConfig sonars;
  const OracleEngine oracle(sim.robot(), sonars, 0.3);
  Frame last;
  last.distances_m = reported_readings(sim.robot(), sim.robot().pose(), sonars);
  CHECK(last.distances_m(0) == Approx(1.05F).margin(0.011F));
  OracleEngine::State next;
  const ModelOutput out = oracle.outcome(oracle.context(last, last, oracle.root()), {0.3F, 0.0F}, next);
  // Full speed 0.4 m/s, acceleration 1.0/s: the speed ramps to 0.3 within
  // the step, in the simulator's 10 ms ticks: 0.4 x 0.01 x 0.01 x (1 + ...
  // + 30) = 1.86 cm towards the wall.
  CHECK(next.pose.x == Approx(1.2 - 0.0186).margin(1e-6));
  CHECK(next.forward == Approx(0.3).margin(1e-9));
  CHECK(out(0) == Approx(-0.2F).margin(0.11F));  // 1.8 cm nearer (in 10 cm units, centimetre steps)
  CHECK(out(3) == Approx(0.2F).margin(0.11F));   // and farther from the east wall
  // The same command on the real simulator: the prediction comes true.
  sim.serial().open();
  Sabertooth tracks(sim.serial(), SabertoothConfig{});
  REQUIRE(tracks.start().ok());
  REQUIRE(tracks.drive({0.3F, 0.0F}).ok());
  const std::int64_t start = sim.clock().now_ns();
  sim.clock().sleep_until_ns(start + 300'000'000);
  CHECK(sim.robot().pose().x == Approx(next.pose.x).margin(1e-4));
  // A change beyond 10 cm is predicted as it is (in the model's units),
  // or clamped like a model's output when asked to.
  Frame far = last;
  far.distances_m(0) = 3.0F;
  const ModelOutput exact = oracle.outcome(oracle.context(far, far, oracle.root()), {0.0F, 0.0F}, next);
  CHECK(exact(0) == Approx((reported_readings(sim.robot(), next.pose, sonars)(0) - 3.0F) / 0.1F));
  CHECK(exact(0) < -19.0F);
  const OracleEngine clamped_oracle(sim.robot(), sonars, 0.3, true);
  const ModelOutput clamped =
      clamped_oracle.outcome(clamped_oracle.context(far, far, clamped_oracle.root()), {0.0F, 0.0F}, next);
  CHECK(clamped(0) == -1.0F);
}

TEST_CASE("exploration logs: their own start poses, exactly the pairs asked for, and a noise-free twin") {
  auto world = load_world(std::string(CORVID_SOURCE_DIR) + "/worlds/thesis-arena.toml");
  REQUIRE(world.ok());
  ExperimentConfig config = quick_experiment();
  config.exploration_run_steps = 100;
  const ExplorationLog log = record_exploration(*world, config, 5, 300);
  CHECK(log.data.size() == 300);
  CHECK(log.frames.size() == log.truth.size());
  CHECK(log.frames.size() >= 300 + 2 * 3);  // at least three runs of 100 frames
  // Every frame is exploration, never an evaluation.
  for (const auto& f : log.frames) CHECK(f.mode == ControlMode::explore);
  // A noise-free robot's readings are its truth: a perfect reader of the
  // next frame then predicts every clamped change exactly.
  config.sim.sonar.noise_sd_m = 0.0;
  config.sim.sonar.dropout_probability = 0.0;
  const ExplorationLog clean_log = record_exploration(*world, config, 5, 300);
  const PredictionMetrics perfect = evaluate_predictions(noise_free_outputs(clean_log), clean_log.data);
  CHECK(perfect.clamped_cm.all.model == Approx(0.0).margin(1e-4));
  // With noise the same reader is imperfect: the ceiling noise leaves.
  const PredictionMetrics noisy = evaluate_predictions(noise_free_outputs(log), log.data);
  CHECK(noisy.clamped_cm.all.model > 0.3);
  CHECK(noisy.clamped_cm.all.model < noisy.clamped_cm.all.naive);
}

TEST_CASE("survey: each goal's reward over standing poses, the no-echo share, the untrained robot") {
  const Distribution d = distribution({5.0, 1.0, 4.0, 2.0, 3.0, 6.0, 7.0, 8.0, 9.0, 10.0});
  CHECK(d.mean == Approx(5.5));
  CHECK(d.p10 == 1.0);
  CHECK(d.p50 == 5.0);
  CHECK(d.p90 == 9.0);
  CHECK(d.max == 10.0);
  SurveyConfig config;
  config.poses = 500;
  config.untrained_models = 1;
  config.untrained_steps = 200;
  const World w = room(5.0);
  const SurveyResult s = survey_world(w, config);
  CHECK(s.poses == 500);
  // A bare 5 m room: the hold reward of -|min d - 1| ranges up to the
  // centre (min d about 2.35: -1.35) and is best near a wall.
  const Distribution& hold = s.reward[0];
  CHECK(hold.p10 <= hold.p50);
  CHECK(hold.p50 <= hold.p90);
  CHECK(hold.max <= 0.0);
  CHECK(hold.max > -0.05);
  CHECK(hold.mean > -1.4);
  CHECK(s.no_echo_share > 0.0);
  CHECK(s.no_echo_share < 0.2);
  for (double u : s.untrained_reward) CHECK(std::isfinite(u));
  // Deterministic for a seed.
  CHECK(survey_world(w, config).reward[1].mean == s.reward[1].mean);
}

TEST_CASE("ray casting over a world's bounding circles finds exactly what casting over every segment finds") {
  auto world = load_world(std::string(CORVID_SOURCE_DIR) + "/worlds/thesis-arena.toml");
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

TEST_CASE("results.json: thesis 7.5 on the test log, the oracles, the achievable gain, intervals over seeds") {
  auto world = load_world(std::string(CORVID_SOURCE_DIR) + "/worlds/thesis-arena.toml");
  REQUIRE(world.ok());
  ExperimentConfig config = quick_experiment();
  config.phase_steps = {0, 200};
  config.evaluation_steps = 60;
  config.test_log_pairs = 300;
  config.exploration_run_steps = 100;
  config.generalization_pairs = {50, 100};
  std::vector<SeedResult> seeds{run_seed(*world, config, 1), run_seed(*world, config, 2)};
  for (const auto& r : seeds) {
    REQUIRE(r.phases.size() == 2);
    CHECK(r.phases[0].test_log.pairs == 300);  // the same fixed test set for every phase
    CHECK(r.phases[1].test_log.pairs == 300);
    REQUIRE(r.generalization.size() == 2);
    CHECK(r.generalization[1].test_log.pairs == 300);
    CHECK(r.phases[1].oracle[0].path.size() == 60);
    CHECK(r.phases[1].oracle_clamped[2].path.size() == 60);
    // Learned model and oracles start each goal from the same pose.
    CHECK(r.phases[1].oracle[1].start.x == r.phases[1].goals[1].start.x);
    CHECK(r.oracle_test_log.direction_accuracy > r.phases[0].test_log.direction_accuracy);
  }
  CHECK(seeds[0].phases[1].test_log.direction_accuracy != seeds[1].phases[1].test_log.direction_accuracy);

  const RunDescription run{world->name, protocol_json(config, "test"), nullptr};
  const nlohmann::json j = results_json(run, seeds);
  const auto& phase = j["phases"][1];
  for (const char* key : {"all", "front_back", "side"}) CHECK(phase["test_log"]["direction_accuracy"].contains(key));
  for (const char* key : {"model", "naive", "model_front_back", "naive_side"}) {
    CHECK(phase["test_log"]["rmse_cm"].contains(key));
    CHECK(phase["test_log"]["rmse_cm_raw"].contains(key));
  }
  CHECK(phase.contains("forward_blocked_share"));
  CHECK(phase["oracle"]["goals"].contains("hold_distance"));
  CHECK(j["generalization"].size() == 2);
  CHECK(j["generalization"][1]["test_pairs"]["mean"] == 300.0);
  // Over seeds: Student's t with one degree of freedom for two seeds.
  const auto& acc = phase["test_log"]["direction_accuracy"]["all"];
  const double a = acc["per_seed"][0], b = acc["per_seed"][1];
  CHECK(acc["mean"].get<double>() == Approx((a + b) / 2.0));
  CHECK(acc["ci95"].get<double>() == Approx(12.706 * std::fabs(a - b) / std::sqrt(2.0) / std::sqrt(2.0)));
  // The achievable gain share is (learned - untrained) / (limit - untrained).
  const double untrained = j["phases"][0]["goals"]["maximize_distances"]["mean"];
  const double learned = phase["goals"]["maximize_distances"]["mean"];
  const double limit = j["oracle_level"]["maximize_distances"]["best"];
  if (limit - untrained > 1e-9) {
    CHECK(phase["achievable_gain_share"]["maximize_distances"].get<double>() ==
          Approx((learned - untrained) / (limit - untrained)));
  }
  CHECK(j["oracle_level"]["maximize_distances"]["best"].get<double>() ==
        std::max(j["oracle_level"]["maximize_distances"]["exact"].get<double>(),
                 j["oracle_level"]["maximize_distances"]["clamped"].get<double>()));
  // Every evaluation's path goes into paths.json, with the room.
  const nlohmann::json paths = paths_json(*world, seeds[0]);
  CHECK(paths["world"]["walls"].size() == 1);
  CHECK(paths["phases"][1]["goals"]["keep_forward_distance"]["poses"].size() == 60);
}

TEST_CASE("seed.json reads back to the same values, so merged shards aggregate exactly as one run") {
  auto world = load_world(std::string(CORVID_SOURCE_DIR) + "/worlds/thesis-arena.toml");
  REQUIRE(world.ok());
  ExperimentConfig config = quick_experiment();
  config.phase_steps = {0, 150};
  config.evaluation_steps = 60;
  config.test_log_pairs = 200;
  config.exploration_run_steps = 100;
  config.generalization_pairs = {50};
  const std::vector<SeedResult> seeds{run_seed(*world, config, 7), run_seed(*world, config, 8)};
  std::vector<SeedResult> read;
  for (const auto& r : seeds) {
    // Through text, as a shard's file is.
    auto back = seed_from_json(nlohmann::json::parse(seed_json(r).dump()));
    REQUIRE(back.ok());
    read.push_back(*back);
  }
  const RunDescription run{world->name, protocol_json(config, "test"), nullptr};
  CHECK(results_json(run, read).dump() == results_json(run, seeds).dump());
  CHECK(read[1].phases[1].test_log.raw_cm.side.naive == seeds[1].phases[1].test_log.raw_cm.side.naive);
  CHECK(read[0].phases[1].oracle[2].start.heading == seeds[0].phases[1].oracle[2].start.heading);
  // A file that is not a seed's result is refused with a reason.
  CHECK_THAT(seed_from_json(nlohmann::json{{"seed", 1}}).error(), Catch::Contains("not a seed result"));
  nlohmann::json two_goals = seed_json(seeds[0]);
  two_goals["phases"][0]["goals"].erase(0);
  CHECK_THAT(seed_from_json(two_goals).error(), Catch::Contains("expected 3 goals"));
}
