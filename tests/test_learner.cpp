#include "corvid/sim/compare.hpp"
#include "corvid/sim/experiment.hpp"
#include "corvid/sim/fault_experiment.hpp"
#include "corvid/sim/results_json.hpp"

#include "corvid/drivers/srf02.hpp"
#include "sim_support.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <unistd.h>
#include <filesystem>
#include <fstream>

using namespace corvid;
using namespace corvid::sim;
using nlohmann::json;

TEST_CASE("learner names: the thesis, each option, combinations, and clear errors") {
  auto thesis = learner_from_name("thesis");
  REQUIRE(thesis);
  CHECK(thesis->ensemble == 1);
  CHECK(thesis->depth == 2);
  CHECK(thesis->exploration.kind == ExplorationKind::uniform);
  CHECK(thesis->spread_penalty == 0.0F);
  CHECK_FALSE(thesis->fault_detection);
  CHECK(thesis->rprop == RpropVariant::irprop_plus);
  CHECK(learner_from_name("irprop-")->rprop == RpropVariant::irprop_minus);
  // A warm start's split stays for life unless told to shuffle; its first step.
  CHECK(learner_from_name("warm-start")->stable_split);
  CHECK_FALSE(learner_from_name("warm-start+shuffled-split")->stable_split);
  CHECK(learner_from_name("warm-start+warm-step=0.01")->warm_initial_step == 0.01F);
  CHECK_THAT(learner_from_name("shuffled-split").error(), Catch::Contains("shuffled-split needs warm-start"));
  CHECK_THAT(learner_from_name("warm-start+warm-step=2").error(), Catch::Contains("0 < S <= 1"));

  auto combo = learner_from_name("ensemble=3+risk=0.5+depth=3+weights=1:1:2+progress+faults");
  REQUIRE(combo);
  CHECK(combo->ensemble == 3);
  CHECK(combo->spread_penalty == 0.5F);
  CHECK(combo->depth == 3);
  CHECK(combo->level_weights[2] == 2.0F);
  CHECK(combo->level_weights[3] == 4.0F);  // not given: the default
  CHECK(combo->exploration.kind == ExplorationKind::progress);
  CHECK(combo->fault_detection);
  CHECK(planner_params(*combo).depth == 3);
  CHECK(step_options(*combo).fault_detection.enabled);

  // The original implementation's planner as coded: the same as its two
  // options spelt out, and it combines like them.
  auto original = learner_from_name("original-planner");
  auto spelt = learner_from_name("depth=3+weights=1:1:3");
  REQUIRE(original);
  REQUIRE(spelt);
  CHECK(original->depth == 3);
  CHECK(original->level_weights == spelt->level_weights);
  CHECK(original->level_weights[1] == 1.0F);
  CHECK(original->level_weights[2] == 3.0F);
  CHECK(planner_params(*learner_from_name("original-planner+ensemble")).depth == 3);
  CHECK_THAT(learner_options_help(), Catch::Contains("original-planner"));

  // A spread needs members: risk and disagreement bring an ensemble.
  CHECK(learner_from_name("risk")->ensemble == 5);
  CHECK(learner_from_name("disagreement")->ensemble == 5);
  // The losses (issue 23): Huber's threshold in metres.
  const auto huber = learner_from_name("huber=0.03+skip-no-echo");
  REQUIRE(huber);
  CHECK(huber->loss.kind == LossKind::huber);
  CHECK(huber->loss.huber_delta_m == Approx(0.03F));
  CHECK(huber->loss.skip_no_echo);
  CHECK(learner_from_name("l1")->loss.kind == LossKind::absolute);
  CHECK(learner_from_name("thesis")->loss.kind == LossKind::squared);
  CHECK(learner_from_name("warm-start+l1")->warm_start_pairs == 400);
  CHECK(learner_from_name("warm-start=1000")->warm_start_pairs == 1000);
  CHECK(learner_from_name("thesis")->warm_start_pairs == 0);
  CHECK(learner_json(*learner_from_name("warm-start=50"))["warm_start_pairs"] == 50);
  CHECK_FALSE(learner_json(*learner_from_name("thesis")).contains("warm_start_pairs"));
  CHECK_THAT(learner_from_name("warm-start+permute").error(), Catch::Contains("does not combine with permute"));

  for (const char* bad :
       {"depth=5", "depth=two", "ensemble=9", "ensemble=2.5", "risk=-1", "weights=1:x", "weights=1:1:1:1:1", "curious",
        "thesis=1", "original-planner=2", "irprop-=1", "huber=0", "huber=-0.02", "huber=x", "l1=1", "skip-no-echo=1",
        "warm-start=0", "warm-start=2.5", "warm-start=x"}) {
    auto r = learner_from_name(bad);
    REQUIRE_FALSE(r);
    CHECK_THAT(r.error(), Catch::Contains(bad));
  }
}

TEST_CASE("switched sensors: pairs in the learner's wiring, the network read back in the robot's order") {
  auto l = learner_from_name("permute");
  REQUIRE(l);
  const auto w = l->sensor_wiring;
  for (int i = 0; i < kSensorCount; ++i) CHECK(w[static_cast<std::size_t>(i)] != i);
  CHECK(learner_from_name("permute=1:0:2:3:4:5:6:7")->sensor_wiring[0] == 1);
  CHECK_FALSE(learner_from_name("permute=1:1:2:3:4:5:6:7"));
  CHECK_FALSE(learner_from_name("permute=0:1:2"));

  Dataset d;
  Rng values(21);
  d.inputs = test::random_matrix(kInputSize, 3, values);
  d.targets = test::random_matrix(kOutputSize, 3, values);
  d.changes_m = d.targets * 0.1F;
  const Dataset p = wired(d, w);
  // Slot 0 of the learner holds sonar w[0]: in both history frames and the target.
  CHECK(p.inputs(2, 1) == d.inputs(2 + w[0], 1));
  CHECK(p.inputs(kFrameInputs + 2, 1) == d.inputs(kFrameInputs + 2 + w[0], 1));
  CHECK(p.inputs(0, 1) == d.inputs(0, 1));  // the motors are not sonars
  CHECK(p.targets(0, 2) == d.targets(w[0], 2));

  // A network on the wired order, read back, is the same function of the
  // robot's order: unwired(m)(x) = m(wired x), in the robot's order.
  Rng rng(4);
  const ForwardModel m = ForwardModel::random(5, rng);
  const ForwardModel back = unwired(m, w);
  const Eigen::MatrixXf on_wired = m.predict_batch(p.inputs);
  const Eigen::MatrixXf on_robot = back.predict_batch(d.inputs);
  for (int i = 0; i < kSensorCount; ++i) {
    CHECK((on_wired.row(i) - on_robot.row(w[static_cast<std::size_t>(i)])).norm() < 1e-5F);
  }

  // The robot's own wiring trains on the pairs themselves, not on a copy.
  std::optional<Dataset> storage;
  CHECK(&in_wiring(d, learner_from_name("thesis")->sensor_wiring, storage) == &d);
  CHECK_FALSE(storage);
  const Dataset& rewired = in_wiring(d, w, storage);
  REQUIRE(storage);
  CHECK(&rewired == &*storage);
  CHECK(rewired.inputs == p.inputs);
}

namespace {

json figure(double mean, double ci) {
  return json{{"mean", mean}, {"ci95", ci}};
}

json results(double hold, double maximize, double keep, double direction) {
  auto phase = [&](int n, double h, double m, double k) {
    return json{{"phase", n},
                {"goals",
                 {{"hold_distance", figure(h, 0.01)},
                  {"maximize_distances", figure(m, 0.05)},
                  {"keep_forward_distance", figure(k, 0.02)}}},
                {"test_log",
                 {{"direction_accuracy", {{"all", figure(direction, 0.005)}}},
                  {"rmse_cm", {{"model", figure(3.0, 0.1)}, {"naive", figure(4.0, 0.1)}}}}},
                {"collisions_per_1000_steps", figure(0.0, 0.0)},
                {"forward_blocked_share", figure(0.01, 0.001)}};
  };
  return json{{"world", "w"},
              {"seeds", {1, 2}},
              {"protocol", {{"learner", {{"name", "x"}}}}},
              {"phases", {phase(1, -0.8, 7.5, -1.0), phase(4, hold, maximize, keep)}},
              {"training_seconds_per_seed", figure(10.0, 1.0)},
              {"generalization",
               {{{"training_pairs", 100},
                 {"test_log", {{"rmse_cm", {{"model", figure(4.5, 0.1)}, {"naive", figure(4.0, 0.1)}}}}}},
                {{"training_pairs", 200},
                 {"test_log", {{"rmse_cm", {{"model", figure(3.9, 0.1)}, {"naive", figure(4.0, 0.1)}}}}}}}}};
}

}  // namespace

TEST_CASE("the comparison: gain shares against the first run's oracle; marks only from per-seed pairs") {
  json base = results(-0.6, 8.0, -0.6, 0.63);
  base["oracle_level"] = {{"hold_distance", {{"best", -0.4}}},
                          {"maximize_distances", {{"best", 8.5}}},
                          {"keep_forward_distance", {{"best", -0.2}}}};
  const json better = results(-0.5, 8.02, -0.3, 0.66);
  const json c = compare_json({{"thesis", base}, {"ensemble", better}});
  const json& b = c["learners"][0];
  const json& e = c["learners"][1];
  // (learned - untrained) / (oracle - untrained)
  CHECK(b["achievable_gain_share"]["hold_distance"].get<double>() == Approx((-0.6 + 0.8) / (-0.4 + 0.8)));
  CHECK(e["achievable_gain_share"]["keep_forward_distance"].get<double>() == Approx((-0.3 + 1.0) / (-0.2 + 1.0)));
  // These figures have no per-seed values: no pairs, so nothing is marked
  // (separate intervals no longer decide; test_yardstick has the pairs).
  CHECK(e["vs_baseline"]["hold_distance"] == 0);
  CHECK(e["vs_baseline"]["direction_accuracy"] == 0);
  CHECK(e["paired"][1]["goals"]["hold_distance"]["n"] == 0);
  CHECK(e["paired"][1]["goals"]["hold_distance"]["verdict"] == "no pairs");
  CHECK_FALSE(e["paired"][1]["goals"]["hold_distance"].contains("mean"));
  CHECK(e["beats_naive_from_pairs"] == 200);
  const std::string table = compare_markdown(c);
  // Said, not shown as a measured +0.000 [+0.000, +0.000].
  CHECK_THAT(table, Catch::Contains("| ensemble | 4 | no pairs | no pairs |"));
  CHECK_THAT(table, !Catch::Contains("+0.000 [+0.000, +0.000]"));
  CHECK_THAT(table, Catch::Contains("| ensemble | -0.500 ± 0.010 | 8.020 ± 0.050 |"));
  CHECK_THAT(table, Catch::Contains("66.0 ± 0.5 |"));
  CHECK_THAT(table, Catch::Contains("| oracle"));
}

TEST_CASE("the comparison marks the learner whose settings are the default's, whatever its name") {
  json thesis = results(-0.6, 8.0, -0.6, 0.63);
  thesis["protocol"]["learner"] = learner_json(*learner_from_name("thesis"));
  json ensemble = results(-0.5, 8.02, -0.3, 0.66);
  ensemble["protocol"]["learner"] = learner_json(*learner_from_name("ensemble=3+risk"));
  const json unnamed = results(-0.5, 8.02, -0.3, 0.66);  // no settings recorded
  const json c = compare_json({{"thesis", thesis}, {"risk", ensemble}, {"old", unnamed}});
  CHECK(c["learners"][0]["default"] == true);
  CHECK(c["learners"][1]["default"] == false);
  CHECK(c["learners"][2]["default"] == false);
  const std::string table = compare_markdown(c);
  CHECK_THAT(table, Catch::Contains("| thesis (default) | "));
  CHECK_THAT(table, Catch::Contains("| risk | "));
}

TEST_CASE("corvid-sim compare: earlier runs named by their learner, refused unless world, seeds and protocol agree") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("corvid-compare-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  auto put = [&](const std::string& name, const json& r) {
    fs::create_directories(dir / name);
    std::ofstream(dir / name / "results.json") << r.dump();
    return (dir / name).string();
  };
  json base = results(-0.6, 8.0, -0.6, 0.63);
  base["protocol"]["learner"]["name"] = "thesis";
  json other = results(-0.5, 8.02, -0.3, 0.66);
  other["protocol"]["learner"]["name"] = "ensemble=3+risk";
  const std::string a = put("a", base), b = put("b", other);
  auto runs = read_runs({a, b});
  REQUIRE(runs);
  REQUIRE(runs->size() == 2);
  CHECK((*runs)[0].first == "thesis");
  CHECK((*runs)[1].first == "ensemble=3+risk");
  const auto table = write_comparison(dir.string(), *runs);
  REQUIRE(table);
  CHECK_THAT(*table, Catch::Contains("| ensemble=3+risk | -0.500 ± 0.010 |"));
  CHECK(fs::exists(dir / "compare.json"));
  CHECK(fs::exists(dir / "compare.md"));

  json elsewhere = other;
  elsewhere["world"] = "corridor";
  auto refused = read_runs({a, put("c", elsewhere)});
  REQUIRE_FALSE(refused);
  CHECK_THAT(refused.error(), Catch::Contains("world corridor, not w"));
  json luckier = other;
  luckier["seeds"] = {3, 4};
  refused = read_runs({a, put("d", luckier)});
  REQUIRE_FALSE(refused);
  CHECK_THAT(refused.error(), Catch::Contains("other seeds"));
  // Runs of different protocols, by the setting: a sonar, a protocol key
  // one has and the other not. The oracles may differ (--compare runs them
  // with the first learner only).
  json glassy = other;
  glassy["protocol"]["sonar_specular_deg"] = 25.0;
  base["protocol"]["sonar_specular_deg"] = 45.0;
  const std::string a45 = put("a45", base);
  refused = read_runs({a45, put("e", glassy)});
  REQUIRE_FALSE(refused);
  CHECK_THAT(refused.error(), Catch::Contains("e/results.json: protocol.sonar_specular_deg: 25.0, not 45.0 as in") &&
                                  Catch::Contains("runs of different protocols do not pair"));
  json shorter = other;
  shorter["protocol"]["sonar_specular_deg"] = 45.0;
  shorter["protocol"]["exploration_run_steps"] = 10;
  refused = read_runs({a45, put("f", shorter)});
  REQUIRE_FALSE(refused);
  CHECK_THAT(refused.error(), Catch::Contains("protocol.exploration_run_steps: 10, where the other run has none"));
  json oracle_less = other;
  oracle_less["protocol"]["sonar_specular_deg"] = 45.0;
  oracle_less["protocol"]["oracle"] = false;
  CHECK(read_runs({a45, put("g", oracle_less)}));
  refused = read_runs({a, (dir / "missing").string()});
  REQUIRE_FALSE(refused);
  CHECK_THAT(refused.error(), Catch::Contains("missing/results.json"));
  std::ofstream(dir / "a" / "results.json") << "{\"phases\": []}";
  refused = read_runs({a});
  REQUIRE_FALSE(refused);
  CHECK_THAT(refused.error(), Catch::Contains("not an experiment's results"));
  fs::remove_all(dir);
}

TEST_CASE("simulated sonar faults reach the real driver: +40 cm offset, swapped wires") {
  World world = test::room(4.0);
  SimConfig config;
  config.sonar.noise_sd_m = 0.0;
  config.sonar.dropout_probability = 0.0;
  SimulatedCorvid sim(world, config, 1);
  Srf02ArrayConfig sonars;
  sonars.addresses = config.addresses;
  Srf02Array array(sim.i2c(), sonars);
  auto read = [&] {
    Frame f;
    for (std::size_t g = 0; g < array.group_count(); ++g) {
      array.fire_group(g);
      sim.clock().sleep_until_ns(sim.clock().now_ns() + static_cast<std::int64_t>(array.ranging_ms()) * 1'000'000);
      array.collect_group(g);
    }
    array.end_cycle();
    array.fill_frame(f);
    return f;
  };
  REQUIRE(sim.robot().set_pose({0.8, 2.0, 0.0}));  // nearer the wall behind than the one ahead
  const Frame healthy = read();
  sim.i2c().chip(config.addresses[2])->offset_cm = 40.0;
  const Frame offset = read();
  CHECK(offset.distances_m(2) == Approx(healthy.distances_m(2) + 0.40F).margin(0.011));
  CHECK(offset.distances_m(1) == Approx(healthy.distances_m(1)).margin(0.011));
  sim.i2c().chip(config.addresses[2])->offset_cm = 0.0;
  sim.swap_wires(0, 4);
  const Frame swapped = read();
  CHECK(swapped.distances_m(0) == Approx(healthy.distances_m(4)).margin(0.011));
  CHECK(swapped.distances_m(4) == Approx(healthy.distances_m(0)).margin(0.011));
  CHECK(healthy.distances_m(0) > healthy.distances_m(4) + 0.5F);
}

TEST_CASE("a quick comparison run: one member is the thesis exactly; other learners run the same protocol") {
  World world = test::room(3.0);
  ExperimentConfig c = quick_experiment();
  c.phase_steps = {0, 300};
  c.evaluation_steps = 60;
  c.test_log_pairs = 200;
  c.generalization_pairs.clear();
  c.oracle = false;
  const SeedResult thesis = run_seed(world, c, 7);
  c.learner = *learner_from_name("ensemble=1");
  const SeedResult one = run_seed(world, c, 7);
  REQUIRE(one.phases.size() == thesis.phases.size());
  CHECK(one.phases.back().goals[0].reward.mean == thesis.phases.back().goals[0].reward.mean);
  CHECK(one.phases.back().test_log.direction_accuracy == thesis.phases.back().test_log.direction_accuracy);
  c.learner = *learner_from_name("risk+depth=3+disagreement");
  const SeedResult other = run_seed(world, c, 7);
  CHECK(other.phases.back().ensemble == 5);
  CHECK(other.phases.back().goals[0].path.size() == 60);
  // The test log is recorded the thesis's way for every learner.
  CHECK(other.phases.front().test_log.pairs == thesis.phases.front().test_log.pairs);
}
