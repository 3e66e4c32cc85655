// Teaching what was programmed (issue 41): the examples a goal is taught
// from, the trial's runs and what it leaves alone, its records in
// seed.json and results.json.
#include "corvid/sim/results_json.hpp"
#include "corvid/sim/seed_json.hpp"
#include "corvid/sim/teaching.hpp"
#include "corvid/taught_goal.hpp"
#include "sim_support.hpp"
#include "test_paths.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace corvid;
using namespace corvid::sim;

namespace {

ExperimentConfig teaching_protocol(int examples) {
  ExperimentConfig c = corvid::test::two_phase_protocol(300);
  c.teach_programmed = examples;
  return c;
}

ExperienceRecord forward_reading(float front_m) {
  ExperienceRecord r;
  r.frame.distances_m = Distances::Constant(2.0F);
  r.frame.distances_m(0) = front_m;
  r.frame.distances_m(7) = front_m;
  r.frame.status.fill(SensorStatus::ok);
  return r;
}

}  // namespace

TEST_CASE("a taught goal's examples: the highest programmed rewards, best first, 3 s apart", "[teaching]") {
  // keep_forward_distance is best at 0.8 m on sonars 0 and 7.
  std::vector<ExperienceRecord> log;
  for (int i = 0; i < 40; ++i) log.push_back(forward_reading(2.0F));
  log[5] = forward_reading(0.80F);   // the best
  log[9] = forward_reading(0.81F);   // second best, but 4 frames from the best
  log[20] = forward_reading(0.85F);  // third
  log[31] = forward_reading(0.90F);  // fourth
  const RewardParams rewards;
  const auto picked = best_frames(log, Goal::keep_forward_distance, rewards, 3);
  REQUIRE(picked.size() == 3);
  CHECK(picked[0] == 5);
  CHECK(picked[1] == 20);
  CHECK(picked[2] == 31);
  // Asked for more: none of the other frames lies 10 from all three.
  CHECK(best_frames(log, Goal::keep_forward_distance, rewards, 100).size() == 3);
  log.resize(60, forward_reading(2.0F));
  CHECK(best_frames(log, Goal::keep_forward_distance, rewards, 100).size() == 5);
  CHECK(best_frames({}, Goal::hold_distance, rewards, 5).empty());
}

TEST_CASE("the teaching trial: taught from the test log, paired starts, nothing else of the seed changed",
          "[teaching]") {
  auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml");
  REQUIRE(world.ok());
  const ExperimentConfig with = teaching_protocol(kMaxTaughtExamples);
  const SeedResult r = run_seed(*world, with, 3);
  REQUIRE(r.teaching);
  const SeedTeaching& t = *r.teaching;
  REQUIRE(t.phases.size() == with.phase_steps.size());
  for (std::size_t g = 0; g < kGoalCount; ++g) {
    CHECK(t.examples[g] == kMaxTaughtExamples);
    CHECK(std::isfinite(t.random_walk[g]));
    for (const auto& row : t.phases) {
      CHECK(std::isfinite(row[g].programmed));
      CHECK(std::isfinite(row[g].taught));
    }
  }
  // maximize_distances is a sum of square roots of eight readings: a run
  // scores between the sum at the minimum range and at the 6 m maximum.
  CHECK(t.random_walk[1] > 8 * std::sqrt(0.15));
  CHECK(t.random_walk[1] < 8 * std::sqrt(6.0));

  // Its own robot and streams: the protocol's figures are those of a run
  // without it, to the bit.
  const SeedResult plain = run_seed(*world, teaching_protocol(0), 3);
  CHECK_FALSE(plain.teaching);
  REQUIRE(plain.phases.size() == r.phases.size());
  for (std::size_t p = 0; p < r.phases.size(); ++p) {
    for (std::size_t g = 0; g < kGoalCount; ++g) {
      CHECK(plain.phases[p].goals[g].reward.mean == r.phases[p].goals[g].reward.mean);
    }
  }

  // seed.json keeps every score, and results.json pairs them.
  const auto back = seed_from_json(seed_json(r));
  REQUIRE(back);
  REQUIRE(back->teaching);
  CHECK(back->teaching->phases[1][2].taught == t.phases[1][2].taught);
  CHECK(back->teaching->starts[1].heading == t.starts[1].heading);
  CHECK(back->teaching->examples == t.examples);
  const auto results = results_json({"thesis-arena", protocol_json(with, "quick"), nullptr}, {r, *back});
  REQUIRE(results.contains("teaching"));
  CHECK(protocol_json(with, "quick")["teach_programmed"] == kMaxTaughtExamples);
  const auto& hold = results["teaching"]["phases"][1]["goals"][0];
  CHECK(hold["goal"] == "hold_distance");
  const double walk = t.random_walk[0];
  const double programmed_gain = t.phases[1][0].programmed - walk, taught_gain = t.phases[1][0].taught - walk;
  CHECK(hold["taught_gain"]["mean"].get<double>() == Approx(taught_gain));
  if (programmed_gain > 0.0) CHECK(hold["gain_share"].get<double>() == Approx(taught_gain / programmed_gain));
  // Two copies of one seed: every difference is exactly the one seed's.
  CHECK(hold["taught_gain_minus_target"]["mean"].get<double>() == Approx(taught_gain - 0.8 * programmed_gain));
  CHECK(hold["taught_gain_minus_target"]["n"] == 2);
  CHECK_FALSE(results_json({"thesis-arena", protocol_json(teaching_protocol(0), "quick"), nullptr}, {plain})
                  .contains("teaching"));
}

TEST_CASE("a goal taught from the frames its programmed reward likes best likes them too", "[teaching]") {
  // The test log of a seed, as the trial sees it: the taught goal's reward
  // ranks the frames as the programmed reward does, far better than chance.
  auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml");
  REQUIRE(world.ok());
  const ExplorationLog log = record_exploration(*world, teaching_protocol(16), 5, 600);
  const RewardParams rewards;
  for (Goal goal : kAllGoals) {
    TaughtGoal taught("shown");
    for (std::size_t i : best_frames(log.frames, goal, rewards, kMaxTaughtExamples)) {
      static_cast<void>(taught.teach(&log.frames[i].frame, 1));
    }
    REQUIRE(taught.examples() > 8);
    // The top and bottom quarter of the log by programmed reward.
    std::vector<std::pair<float, float>> scored;
    for (const auto& f : log.frames) {
      scored.push_back({reward(goal, f.frame.distances_m, rewards), taught.reward(f.frame.distances_m)});
    }
    std::sort(scored.begin(), scored.end());
    const std::size_t quarter = scored.size() / 4;
    double low = 0.0, high = 0.0;
    for (std::size_t i = 0; i < quarter; ++i) {
      low += static_cast<double>(scored[i].second);
      high += static_cast<double>(scored[scored.size() - 1 - i].second);
    }
    INFO(to_string(goal));
    CHECK(high / quarter > low / quarter + 0.05);
  }
}
