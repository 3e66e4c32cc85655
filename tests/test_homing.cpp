// Homing to a taught place (issue 41): the trial's runs, what it leaves
// alone, its records in seed.json and results.json, and the reward map of
// a taught place with its aliasing.
#include "corvid/sim/homing.hpp"
#include "corvid/sim/render.hpp"
#include "corvid/sim/results_json.hpp"
#include "corvid/sim/seed_json.hpp"
#include "sim_support.hpp"
#include "test_paths.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace corvid;
using namespace corvid::sim;

namespace {

ExperimentConfig homing_protocol(int runs) {
  ExperimentConfig c = corvid::test::two_phase_protocol(200);
  c.homing.runs = runs;
  c.homing.steps = 60;
  return c;
}

World homing_arena() {
  auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml");
  REQUIRE(world.ok());
  return *world;
}

double apart_m(const Pose& a, const Pose& b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

}  // namespace

TEST_CASE("a run ends home when its last step ends within arrive_m", "[homing]") {
  HomingOutcome o;
  CHECK(o.ended_home_share(0.3) == 0.0);
  for (double final_m : {0.1, 0.5, 0.3, 2.0}) {
    HomingRun r;
    r.final_m = final_m;
    o.runs.push_back(r);
  }
  CHECK(o.ended_home_share(0.3) == Approx(0.5));
  CHECK(o.ended_home_share(0.05) == 0.0);
}

TEST_CASE("teaching poses: home turned every 30 degrees, and nudged 5 cm four ways", "[homing]") {
  const Pose home{1.0, 2.0, 0.5};
  const auto poses = teaching_poses(home);
  int turned = 0, nudged = 0;
  for (const Pose& p : poses) {
    const double d = apart_m(p, home);
    if (d < 1e-12) ++turned;
    if (std::fabs(d - kTeachingNudge_m) < 1e-12 && p.heading == home.heading) ++nudged;
  }
  CHECK(turned == kTeachingTurns);
  CHECK(nudged == 4);
  CHECK(poses[4].heading == home.heading);
  CHECK(poses[7].heading == Approx(home.heading + 3.14159265358979323846 / 2.0));
}

TEST_CASE("the homing trial: paired starts, true distances, and nothing else of the seed changed", "[homing]") {
  const World world = homing_arena();
  ExperimentConfig with = homing_protocol(3);
  const SeedResult r = run_seed(world, with, 4);
  REQUIRE(r.homing);
  const SeedHoming& h = *r.homing;
  CHECK(h.examples == 4 + kTeachingTurns);  // a free home: every teaching taken
  REQUIRE(h.phases.size() == with.phase_steps.size());
  std::vector<const HomingOutcome*> all{&h.random_walk, &h.oracle};
  for (const auto& p : h.phases) all.push_back(&p);
  for (const HomingOutcome* o : all) {
    REQUIRE(o->runs.size() == 3);
    for (std::size_t k = 0; k < 3; ++k) {
      const HomingRun& run = o->runs[k];
      // The same three starts for every phase and both baselines.
      CHECK(apart_m(run.start, h.phases[0].runs[k].start) == 0.0);
      CHECK(run.nearest_m <= run.final_m);
      CHECK(run.nearest_m <= apart_m(run.start, h.home) + 1e-12);
      // A 60-step run covers at most 60 x 0.3 s at full speed.
      CHECK(std::fabs(run.final_m - apart_m(run.start, h.home)) < 60 * 0.3 * 0.5);
      if (run.arrived_step >= 0) {
        CHECK(run.arrived_step <= 60);
        CHECK(run.nearest_m <= with.homing.arrive_m);
      } else {
        CHECK(run.nearest_m > with.homing.arrive_m);
      }
    }
  }
  // The random walk did move.
  bool moved = false;
  for (const auto& run : h.random_walk.runs) moved |= std::fabs(run.final_m - apart_m(run.start, h.home)) > 0.01;
  CHECK(moved);

  // Its own robot and streams: the protocol's figures are those of a run
  // without homing, to the bit.
  ExperimentConfig without = homing_protocol(0);
  const SeedResult plain = run_seed(world, without, 4);
  CHECK_FALSE(plain.homing);
  REQUIRE(plain.phases.size() == r.phases.size());
  for (std::size_t p = 0; p < r.phases.size(); ++p) {
    for (std::size_t g = 0; g < kGoalCount; ++g) {
      CHECK(plain.phases[p].goals[g].reward.mean == r.phases[p].goals[g].reward.mean);
      CHECK(plain.phases[p].oracle[g].reward.mean == r.phases[p].oracle[g].reward.mean);
    }
    CHECK(plain.phases[p].test_log.direction_accuracy == r.phases[p].test_log.direction_accuracy);
  }

  // seed.json keeps every run, and results.json counts them.
  const auto back = seed_from_json(seed_json(r));
  REQUIRE(back);
  REQUIRE(back->homing);
  CHECK(back->homing->home.heading == h.home.heading);
  CHECK(back->homing->phases[1].runs[2].final_m == h.phases[1].runs[2].final_m);
  CHECK(back->homing->oracle.runs[0].arrived_step == h.oracle.runs[0].arrived_step);
  const auto results = results_json({"thesis-arena", protocol_json(with, "quick"), nullptr}, {r, *back});
  REQUIRE(results.contains("homing"));
  const auto& phase2 = results["homing"]["phases"][1];
  CHECK(phase2["ended_home_share"]["mean"].get<double>() == Approx(h.phases[1].ended_home_share(0.3)));
  CHECK(phase2["runs"].get<int>() == 6);
  CHECK(phase2["minus_random_walk"]["mean"].get<double>() ==
        Approx(h.phases[1].ended_home_share(0.3) - h.random_walk.ended_home_share(0.3)));
  CHECK(results["homing"].contains("oracle"));
  CHECK_FALSE(results_json({"thesis-arena", protocol_json(without, "quick"), nullptr}, {plain}).contains("homing"));
}

TEST_CASE("a taught place's reward map, and where a symmetric room aliases it", "[homing][render]") {
  const auto world = parse_world(R"(name = "box"
[[walls]]
points = [[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [0.0, 2.0]]
)",
                                 "box.toml");
  REQUIRE(world);
  const Pose home{1.0, 1.0, 0.0};
  const TaughtGoal goal = teach_noiseless(*world, home);
  CHECK(goal.examples() == 4 + kTeachingTurns);
  const RewardSurvey s = survey_rewards(*world, 0.1, 16, &goal);
  REQUIRE(s.taught.size() == s.best[0].size());
  auto at = [&](int column, int row) { return s.taught[static_cast<std::size_t>(row * s.columns + column)]; };
  // Cell (10, 10) is centred at (1.05, 1.05), 7 cm from home; (20, 10) a
  // metre on.
  CHECK(at(10, 10) > -0.05F);
  CHECK(at(20, 10) < at(10, 10) - 0.2F);
  // Turned half round about the room's centre, (2.95, 0.95) reads what
  // (1.05, 1.05) does: a second home.
  CHECK(at(29, 9) == Approx(at(10, 10)).margin(1e-4));
  const Aliasing a = taught_aliasing(s, *world, home);
  CHECK(a.cells > 0);
  CHECK(a.share > 0.0);
  CHECK(a.share < 0.2);
  // Drawn as its own panel.
  const Image image = render_world(*world, &s, 50, home);
  const Image plain = render_world(*world, nullptr, 50);
  CHECK(image.width == (2 + kGoalCount) * plain.width);
}
