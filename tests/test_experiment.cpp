// The thesis's experiment: exploration logs, learning end to end, and the
// results and seed files it writes.
#include "sim_support.hpp"

#include "corvid/sim/experiment.hpp"
#include "corvid/sim/results_json.hpp"
#include "corvid/sim/robot.hpp"
#include "corvid/sim/seed_json.hpp"
#include "corvid/sim/training_threads.hpp"
#include "corvid/sim/world.hpp"
#include "test_paths.hpp"
#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <vector>

using namespace corvid;
using namespace corvid::sim;
using namespace corvid::test;

namespace {

// The end-to-end learning run: thesis-arena, 1000 exploration steps, 300
// evaluation steps per goal, untrained (phase 0) against trained (phase 1).
struct Learning {
  double accuracy[2] = {}, hold[2] = {}, maximize[2] = {}, forward[2] = {};
};

Learning learning_of(std::uint64_t seed) {
  auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml");
  REQUIRE(world.ok());
  ExperimentConfig config = quick_experiment();
  config.phase_steps = {0, 1000};
  config.evaluation_steps = 300;
  config.generalization_pairs = {};
  const SeedResult r = run_seed(*world, config, seed);
  REQUIRE(r.phases.size() == 2);
  CHECK(r.phases[1].training_pairs > 900);
  Learning l;
  for (int p = 0; p < 2; ++p) {
    const auto& phase = r.phases[static_cast<std::size_t>(p)];
    l.accuracy[p] = phase.test_log.direction_accuracy;
    l.hold[p] = phase.goals[0].reward.mean;
    l.maximize[p] = phase.goals[1].reward.mean;
    l.forward[p] = phase.goals[2].reward.mean;
  }
  return l;
}

}  // namespace

// The thresholds below come from this run over seeds 1-10 (hidden: run it
// with corvid_tests "[.calibration]"), measured 2026-12-17 on x86_64.
// Trained minus untrained, per seed, mean +- standard deviation:
//   direction accuracy  +0.083 +- 0.031 (untrained 0.486-0.508, mean 0.497 +- 0.008)
//   keep forward        +0.51  +- 0.53
//   maximize distances  +0.04  +- 0.52
//   hold 1 m            +0.01  +- 0.12
// The test takes the mean of three seeds, whose standard deviation is the
// per-seed one over sqrt(3). Only direction accuracy gains by more than
// three of those (0.018) at this size, so only it is claimed: the gain
// must exceed 0.02 (3.5 below the 10-seed mean) and the untrained model
// must sit at chance, below 0.52 (3 above its mean). After 1000 steps the
// rewards' gains are within the seed-to-seed spread; the experiment's
// reward gains are measured over 10 seeds of the full protocol
// (bench/README.md), not here.
TEST_CASE("learning calibration: per-seed gains over seeds 1-10", "[.calibration]") {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const Learning l = learning_of(seed);
    std::printf("seed %2llu accuracy %.4f %.4f hold %.4f %.4f maximize %.4f %.4f forward %.4f %.4f\n",
                static_cast<unsigned long long>(seed), l.accuracy[0], l.accuracy[1], l.hold[0], l.hold[1],
                l.maximize[0], l.maximize[1], l.forward[0], l.forward[1]);
  }
}

TEST_CASE("end to end: 1000 steps of exploration and training predict better than the untrained model") {
  // Averaged over three seeds so that the claim is about learning, not one
  // lucky trajectory (armhf's float results differ in the last bits).
  Learning mean;
  for (std::uint64_t seed : {1U, 4U, 11U}) {
    const Learning l = learning_of(seed);
    for (int p = 0; p < 2; ++p) {
      mean.accuracy[p] += l.accuracy[p] / 3.0;
      mean.hold[p] += l.hold[p] / 3.0;
      mean.maximize[p] += l.maximize[p] / 3.0;
      mean.forward[p] += l.forward[p] / 3.0;
    }
  }
  INFO("direction accuracy " << mean.accuracy[0] << " -> " << mean.accuracy[1]);
  INFO("rewards, not claimed (see above): hold " << mean.hold[0] << " -> " << mean.hold[1] << ", keep forward "
                                                 << mean.forward[0] << " -> " << mean.forward[1] << ", maximize "
                                                 << mean.maximize[0] << " -> " << mean.maximize[1]);
  CHECK(mean.accuracy[0] < 0.52);
  CHECK(mean.accuracy[1] > mean.accuracy[0] + 0.02);
  // Every goal was evaluated in both phases.
  for (double reward :
       {mean.hold[0], mean.hold[1], mean.maximize[0], mean.maximize[1], mean.forward[0], mean.forward[1]})
    CHECK(std::isfinite(reward));
}

TEST_CASE("warm-start: once the model in use was chosen on enough pairs, each phase retrains it at its size") {
  auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml");
  REQUIRE(world.ok());
  ExperimentConfig config = quick_experiment();
  config.phase_steps = {0, 50, 200, 300};
  config.evaluation_steps = 20;
  config.test_log_pairs = 100;
  config.generalization_pairs = {};
  config.oracle = false;
  // Phase 2's pairs are fewer than 100, phase 3's more.
  config.learner = *learner_from_name("warm-start=100");
  const SeedResult r = run_seed(*world, config, 3);
  REQUIRE(r.selections.size() == 3);
  const std::size_t grid = config.selection.hidden_sizes.size();
  REQUIRE(r.selections[0].train_pairs + r.selections[0].validation_pairs < 100);
  CHECK(r.selections[0].runs.size() == grid);  // phase 2: the grid
  REQUIRE(r.selections[1].train_pairs + r.selections[1].validation_pairs >= 100);
  CHECK(r.selections[1].runs.size() == grid);  // phase 3: chosen on too few pairs before it
  REQUIRE(r.selections[2].runs.size() == 1);   // phase 4: one training, of phase 3's model
  CHECK(r.selections[2].hidden == r.selections[1].hidden);
}

namespace {

// A seed's file without its timings (seconds, the plan step's
// microseconds), which differ from run to run.
nlohmann::json untimed(nlohmann::json j) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end();) {
      const std::string& key = it.key();
      if (key.find("seconds") != std::string::npos || (key.size() > 3 && key.compare(key.size() - 3, 3, "_us") == 0)) {
        it = j.erase(it);
      } else {
        *it = untimed(*it);
        ++it;
      }
    }
  } else if (j.is_array()) {
    for (auto& e : j) e = untimed(e);
  }
  return j;
}

}  // namespace

TEST_CASE("a seed whose model selections train on two threads gives the same seed.json, timings aside") {
  auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml");
  REQUIRE(world.ok());
  ExperimentConfig config = quick_experiment();
  config.phase_steps = {0, 150};
  config.evaluation_steps = 40;
  config.test_log_pairs = 200;
  config.generalization_pairs = {100};
  config.oracle = false;
  config.selection.hidden_sizes = {2, 4, 6};
  config.selection.restarts = 2;
  const SeedResult one = run_seed(*world, config, 4);
  config.selection_threads = 2;
  const SeedResult two = run_seed(*world, config, 4);
  REQUIRE(one.selections.size() == 2);
  CHECK(one.selections[0].runs.size() == 6);
  CHECK(untimed(seed_json(two)).dump() == untimed(seed_json(one)).dump());
  // The helper thread's CPU counts with the seed's own: about the same
  // CPU for the same trainings (half of it, were it left out).
  double cpu_one = 0.0, cpu_two = 0.0;
  for (const SelectionRecord& s : one.selections) cpu_one += s.cpu_seconds;
  for (const SelectionRecord& s : two.selections) cpu_two += s.cpu_seconds;
  INFO("CPU s on one thread " << cpu_one << ", on two " << cpu_two);
  CHECK(cpu_two > 0.75 * cpu_one);
}

TEST_CASE("run_on_threads runs every index once, from the last down, and hands an exception back") {
  std::vector<int> counts(50, 0);
  std::mutex mutex;
  std::vector<int> order;
  run_on_threads(3, 50, [&](int i) {
    const std::lock_guard<std::mutex> lock(mutex);
    ++counts[static_cast<std::size_t>(i)];
    order.push_back(i);
  });
  CHECK(std::all_of(counts.begin(), counts.end(), [](int c) { return c == 1; }));
  CHECK(order.front() >= 47);  // the three threads' first picks
  CHECK(order.size() == 50);
  run_on_threads(4, 0, [](int) { FAIL("nothing to run"); });
  CHECK_THROWS_WITH(run_on_threads(2, 10,
                                   [](int i) {
                                     if (i == 4) throw std::runtime_error("training 4 failed");
                                   }),
                    "training 4 failed");
}

TEST_CASE("exploration logs: their own start poses, exactly the pairs asked for, and a noise-free twin") {
  auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml");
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

TEST_CASE("results.json: thesis 7.5 on the test log, the oracles, the achievable gain, intervals over seeds") {
  auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml");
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
  // The achievable gain share is (learned - untrained) / (limit - untrained),
  // the limit being this phase's own oracle runs, the better of the two.
  const double untrained = j["phases"][0]["goals"]["maximize_distances"]["mean"];
  const double learned = phase["goals"]["maximize_distances"]["mean"];
  const double limit = std::max(phase["oracle"]["goals"]["maximize_distances"]["mean"].get<double>(),
                                phase["oracle_clamped"]["goals"]["maximize_distances"]["mean"].get<double>());
  // The oracle beats the untrained robot here, so the share is defined.
  REQUIRE(limit - untrained > 1e-9);
  CHECK(phase["achievable_gain_share"]["maximize_distances"].get<double>() ==
        Approx((learned - untrained) / (limit - untrained)));
  CHECK(phase["achievable_gain_share_over_seeds"]["maximize_distances"]["ci95"].get<double>() > 0.0);
  // The ceiling, the accuracy by true change, both per seed and over seeds.
  for (const auto& r : seeds) {
    CHECK(r.ceiling_test_log.direction_accuracy >= r.oracle_test_log.direction_accuracy);
    CHECK(r.ceiling_test_log.direction_accuracy > r.true_change_test_log.direction_accuracy);
    CHECK(r.ceiling_test_log.direction_accuracy > r.phases[1].test_log.direction_accuracy);
  }
  CHECK(j["ceiling"]["next_from_last"]["direction_accuracy"]["all"]["n"] == 2);
  const auto& big = phase["direction_accuracy_by_change"]["above_3_cm"];
  CHECK(big["oracle"]["mean"].get<double>() > big["model"]["mean"].get<double>());
  CHECK(big["naive"]["mean"].get<double>() == Approx(0.5));
  CHECK(j["oracle_level"]["maximize_distances"]["best"].get<double>() ==
        std::max(j["oracle_level"]["maximize_distances"]["exact"].get<double>(),
                 j["oracle_level"]["maximize_distances"]["clamped"].get<double>()));
  // summary.csv has each held-action oracle's rewards per phase, and the
  // deeper trees' when asked for (none here: depth 2 is `oracle` itself).
  const std::string csv = csv_summary(j);
  CHECK_THAT(csv, Catch::Contains("\n2,200,oracle_held4_reward_hold_distance,"));
  CHECK_THAT(csv, !Catch::Contains("oracle_depth2"));
  // Every evaluation's path goes into paths.json, with the room.
  const nlohmann::json paths = paths_json(*world, seeds[0]);
  CHECK(paths["world"]["walls"].size() == 1);
  CHECK(paths["phases"][1]["goals"]["keep_forward_distance"]["poses"].size() == 60);
}

TEST_CASE("seed.json reads back to the same values, so merged shards aggregate exactly as one run") {
  auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml");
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
  // Each training's stopping iteration and reason, per selection.
  REQUIRE(read[0].selections.size() == 2);
  CHECK(read[0].selections[0].what == "phase 2");
  CHECK(read[0].selections[1].what == "generalization 50");
  for (std::size_t s = 0; s < 2; ++s) {
    const SelectionRecord& a = read[0].selections[s];
    const SelectionRecord& b = seeds[0].selections[s];
    REQUIRE(a.runs.size() == 2);  // the quick selection: 4 and 8 hidden, one restart
    REQUIRE(b.runs.size() == 2);
    CHECK(a.hidden == b.hidden);
    CHECK(a.train_pairs == b.train_pairs);
    for (std::size_t i = 0; i < 2; ++i) {
      CHECK(a.runs[i].iterations == b.runs[i].iterations);
      CHECK(a.runs[i].best_iteration == b.runs[i].best_iteration);
      CHECK(a.runs[i].stop == b.runs[i].stop);
      CHECK(a.runs[i].iterations <= config.selection.train.max_iterations);
    }
  }
  // A file that is not a seed's result is refused with a reason.
  CHECK_THAT(seed_from_json(nlohmann::json{{"seed", 1}}).error(), Catch::Contains("not a seed result"));
  nlohmann::json two_goals = seed_json(seeds[0]);
  two_goals["phases"][0]["goals"].erase(0);
  CHECK_THAT(seed_from_json(two_goals).error(), Catch::Contains("expected 3 goals"));
}

TEST_CASE("an evaluation counts collisions, steps in contact, forward-blocked and standing-still steps") {
  auto world = load_world(std::string(corvid::test::source_dir()) + "/worlds/thin-legs.toml");
  REQUIRE(world.ok());
  ExperimentConfig config = quick_experiment();
  config.generalization_pairs = {};
  config.oracle = false;
  // Without the governor the robot runs into the legs: the counts below
  // are compared with something other than zero.
  config.learner.safety.enabled = false;
  config.collision_log_directory = corvid::test::scratch_dir("experiment_collisions").string();
  const SeedResult r = run_seed(*world, config, 1);
  int still_steps = 0;
  std::size_t collisions = 0, contacts = 0;
  for (const auto& phase : r.phases) {
    for (const auto& g : phase.goals) {
      const double steps = static_cast<double>(g.path.size());
      REQUIRE(steps > 0.0);
      // The markers are the counts (a step can start several contacts).
      CHECK(static_cast<double>(g.collisions_at.size()) == Approx(g.collisions_per_1000_steps * steps / 1000.0));
      CHECK(static_cast<double>(g.contact_at.size()) == Approx(g.contact_steps_per_1000 * steps / 1000.0));
      CHECK(static_cast<double>(g.blocked_at.size()) == Approx(g.forward_blocked_share * steps));
      // Standing still, recounted from the true path.
      int still = 0;
      Pose before = g.start;
      for (const auto& p : g.path) {
        if (standing_still(before, p)) ++still;
        before = p;
      }
      CHECK(g.standing_still_share == Approx(still / steps));
      still_steps += still;
      collisions += g.collisions_at.size();
      contacts += g.contact_at.size();
    }
    double mean_contact = 0.0;
    for (const auto& g : phase.goals) mean_contact += g.contact_steps_per_1000 / kGoalCount;
    CHECK(phase.contact_steps_per_1000 == Approx(mean_contact));
  }
  // The untrained robot of phase 1 stands still much of the time, and
  // the ungoverned one touches legs: each recount above compared something.
  CHECK(still_steps > 0);
  CHECK(collisions > 0);
  CHECK(contacts > 0);
  // Every step is counted, not only the evaluations': the learning
  // phases' and the test log's too, and the ungoverned robot touches
  // legs while it learns.
  std::uint64_t learning_collisions = 0;
  int learnt_before = 0;
  for (const auto& phase : r.phases) {
    CHECK(phase.learning.steps == static_cast<std::uint64_t>(phase.training_steps - learnt_before));
    learnt_before = phase.training_steps;
    learning_collisions += phase.learning.collisions;
    for (const auto& g : phase.goals) {
      CHECK(g.safety.steps == g.path.size());
      CHECK(g.safety.collisions == g.collisions_at.size());
      CHECK(g.safety.contact_steps == g.contact_at.size());
      CHECK(static_cast<std::uint64_t>(g.safety.longest_standstill_steps) <= g.safety.steps);
      if (g.safety.collisions > 0) CHECK(g.safety.max_impact_mps > 0.0);
    }
  }
  CHECK(learning_collisions > 0);
  CHECK(r.test_log_safety.steps > 0);
  // The diagnosis has a line for each step that began a collision, the
  // test log's as phase 0: at least one, and no more than it counted.
  REQUIRE(r.test_log_safety.collisions > 0);
  std::ifstream diagnosis(config.collision_log_directory + "/collisions-seed-1.jsonl");
  std::uint64_t lines = 0, test_log_lines = 0;
  for (std::string line; std::getline(diagnosis, line); ++lines) {
    if (nlohmann::json::parse(line)["phase"].get<int>() == 0) ++test_log_lines;
  }
  CHECK(test_log_lines > 0);
  CHECK(test_log_lines <= r.test_log_safety.collisions);
  CHECK(lines - test_log_lines <= learning_collisions + collisions);
  CHECK(lines > test_log_lines);
  const RunDescription run{world->name, protocol_json(config, "test"), nullptr};
  const nlohmann::json j = results_json(run, {r});
  CHECK(j["phases"][3]["learning_safety"]["collisions_per_1000_steps"]["mean"].get<double>() ==
        r.phases[3].learning.collisions_per_1000_steps());
  CHECK(j["phases"][3]["safety"]["maximize_distances"]["max_impact_mps"]["mean"].get<double>() ==
        r.phases[3].goals[1].safety.max_impact_mps);
  std::uint64_t driven = r.test_log_safety.steps;
  for (const auto& phase : r.phases) {
    driven += phase.learning.steps;
    for (const auto& g : phase.goals) driven += g.safety.steps;
  }
  CHECK(j["driven_safety"]["steps"]["mean"].get<double>() == static_cast<double>(driven));
  // And kept in the seed's own file, for a merge.
  const auto read = seed_from_json(seed_json(r));
  REQUIRE(read.ok());
  CHECK(read->phases[3].learning.collisions == r.phases[3].learning.collisions);
  CHECK(read->phases[3].goals[1].safety.min_clearance_m == r.phases[3].goals[1].safety.min_clearance_m);
  CHECK(read->test_log_safety.steps == r.test_log_safety.steps);
  const auto& safety = j["phases"][3]["safety"]["maximize_distances"];
  CHECK(safety["contact_steps_per_1000"]["mean"].get<double>() == r.phases[3].goals[1].contact_steps_per_1000);
  CHECK(safety["standing_still_share"]["mean"].get<double>() == r.phases[3].goals[1].standing_still_share);
  const nlohmann::json paths = paths_json(*world, r);
  CHECK(paths["phases"][3]["goals"]["maximize_distances"]["contacts"].size() == r.phases[3].goals[1].contact_at.size());
}
