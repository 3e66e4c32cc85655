// Issue 23's yardstick: the direction ceiling, accuracy by the size of the
// true change, paired comparisons and the gain share's interval, each on
// data small enough to work out by hand.
#include "../src/sim/results_yardstick.hpp"
#include "corvid/dataset.hpp"
#include "corvid/metrics.hpp"
#include "corvid/sim/compare.hpp"
#include "corvid/sim/experiment.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace corvid;
using namespace corvid::sim;
using nlohmann::json;

TEST_CASE("paired differences: Student's t on the per-seed differences decides better, worse or n.s.") {
  // Four seeds whose option beats the baseline by 0.1 or 0.2 on each: the
  // two separate intervals overlap almost wholly, the differences do not.
  const std::vector<double> option{1.1, 2.1, 3.2, 4.2}, baseline{1.0, 2.0, 3.0, 4.0};
  const PairedDifference d = *paired_difference(option, baseline);
  // Differences 0.1, 0.1, 0.2, 0.2: mean 0.15, sd sqrt(4 x 0.05^2 / 3),
  // half-width t(0.975, 3) = 3.182 times sd / sqrt(4).
  CHECK(d.difference.n == 4);
  CHECK(d.difference.mean == Approx(0.15));
  CHECK(d.difference.sd == Approx(std::sqrt(0.01 / 3.0)));
  CHECK(d.difference.ci95 == Approx(3.182 * std::sqrt(0.01 / 3.0) / 2.0));
  CHECK(d.verdict == PairedVerdict::better);
  CHECK(std::string(to_string(d.verdict)) == "better");
  CHECK(paired_difference(baseline, option)->verdict == PairedVerdict::worse);
  CHECK(std::string(to_string(PairedVerdict::worse)) == "worse");
  // Differences 0.5, 1.0, 0.5: mean 2/3, sd sqrt(1/12), half-width
  // 4.303 x sd / sqrt(3) = 0.717 > 2/3: not significant.
  const PairedDifference wide = *paired_difference({1.0, 2.0, 3.0}, {0.5, 1.0, 2.5});
  CHECK(wide.difference.ci95 == Approx(4.303 * std::sqrt(1.0 / 12.0) / std::sqrt(3.0)));
  CHECK(wide.verdict == PairedVerdict::not_significant);
  CHECK(std::string(to_string(wide.verdict)) == "n.s.");
  // Its p, t = (2/3) / (sd / sqrt(3)) = 4 on 2 degrees of freedom, where
  // the two-sided p is 1 - t / sqrt(2 + t^2): just above 0.05, as the
  // interval just holds 0.
  CHECK(wide.p == Approx(1.0 - 4.0 / std::sqrt(18.0)));
  CHECK(paired_difference({1.0, 2.0}, {0.0, 1.0})->p == 0.0);
  CHECK(paired_difference({1.0, 2.0}, {1.0, 2.0})->p == 1.0);
  // One seed has no interval; unequal lengths, or none, are no pairs: an
  // error, not a difference of 0.
  CHECK(paired_difference({2.0}, {1.0})->verdict == PairedVerdict::not_significant);
  CHECK(paired_difference({2.0}, {1.0})->p == 1.0);
  CHECK(paired_difference({2.0, 3.0}, {1.0}).error() == "no pairs: 2 seeds' values against 1");
  CHECK(paired_difference({}, {}).error() == "no pairs: no seeds' values");
}

TEST_CASE("change bins: below 1 cm, 1 to 3 cm, above 3 cm, whole centimetres in float metres on their side") {
  CHECK(change_bin(0.0F) == 0);
  CHECK(change_bin(0.005F) == 0);
  CHECK(change_bin(1.01F - 1.00F) == 1);
  CHECK(change_bin(2.00F - 2.03F) == 1);
  CHECK(change_bin(0.03F) == 1);
  CHECK(change_bin(2.04F - 2.00F) == 2);
  CHECK(change_bin(-0.031F) == 2);
}

TEST_CASE("direction accuracy by true change, a zero prediction counting half or nothing") {
  Eigen::MatrixXf predicted(2, 3), target(2, 3), change_m(2, 3);
  predicted << -0.1F, 0.3F, 0.2F,  //
      0.0F, 0.1F, 0.3F;
  target << 0.1F, 0.2F, 0.5F,  //
      -0.1F, 0.0F, -0.4F;
  change_m << 0.0F, 0.02F, 0.05F,  //
      0.01F, 0.0F, -0.04F;
  // Below 1 cm: wrong, target 0 (half) -> 0.25. 1-3 cm: right, zero
  // prediction (half or nothing) -> 0.75 or 0.5. Above 3 cm: right, wrong.
  const DirectionByChange half = direction_accuracy_by_change(predicted, target, change_m, ZeroPrediction::counts_half);
  CHECK(half.accuracy[0] == Approx(0.25));
  CHECK(half.accuracy[1] == Approx(0.75));
  CHECK(half.accuracy[2] == Approx(0.5));
  CHECK(half.outputs == std::array<Eigen::Index, kChangeBins>{2, 2, 2});
  const DirectionByChange thesis =
      direction_accuracy_by_change(predicted, target, change_m, ZeroPrediction::scores_nothing);
  CHECK(thesis.accuracy[1] == Approx(0.5));
  // An empty bin has no accuracy, not 0.
  const DirectionByChange still =
      direction_accuracy_by_change(predicted, target, Eigen::MatrixXf::Zero(2, 3), ZeroPrediction::counts_half);
  CHECK(still.outputs[0] == 6);
  CHECK(std::isnan(still.accuracy[1]));
  CHECK(std::isnan(still.accuracy[2]));
}

namespace {

// Twelve frames, every sonar alike: the noisy readings (cm) and the
// noise-free ones behind them.
ExplorationLog hand_log() {
  const int noisy_cm[] = {100, 101, 99, 101, 104, 105, 102, 107, 108, 109, 108, 111};
  const int truth_cm[] = {100, 100, 100, 101, 103, 103, 103, 107, 107, 107, 108, 110};
  ExplorationLog log;
  DatasetBuilder builder;
  for (int t = 0; t < 12; ++t) {
    ExperienceRecord r;
    r.frame.timestamp_ms = 1000 + 300 * t;
    r.frame.distances_m = Distances::Constant(static_cast<float>(noisy_cm[t]) / 100.0F);
    log.frames.push_back(r);
    log.truth.push_back(Distances::Constant(static_cast<float>(truth_cm[t]) / 100.0F));
    builder.add(r);
  }
  log.data = builder.finish();
  return log;
}

}  // namespace

TEST_CASE("the ceiling: the noise-free next reading from the noisy last, a zero counting half") {
  const ExplorationLog log = hand_log();
  REQUIRE(log.data.size() == 10);
  SeedResult r;
  measure_yardstick(log, r);
  // Pairs from last reading t = 1..10 (cm): target n[t+1] - n[t], ceiling
  // r[t+1] - n[t], true change r[t+1] - r[t]:
  //   t   1  2  3  4  5  6  7  8  9 10
  //   tgt -2 +2 +3 +1 -3 +5 +1 +1 -1 +3
  //   ceil -1 +2 +2 -1 -2 +5  0 -1 -1 +2   right: 1 1 1 0 1 1 .5 0 1 1 = 7.5
  //   true  0 +1 +2  0  0 +4  0  0 +1 +2   right: .5 1 1 .5 .5 1 .5 .5 0 1 = 6.5
  CHECK(r.ceiling_test_log.direction_accuracy == Approx(0.75));
  CHECK(r.true_change_test_log.direction_accuracy == Approx(0.65));
  // The old figure scores the zero at t = 7 as wrong.
  CHECK(r.oracle_test_log.direction_accuracy == Approx(0.70));
  // The ceiling's error is the next reading's noise alone (cm): 1 0 1 2 1
  // 0 1 2 0 1, clamped change units of 10 cm.
  CHECK(r.ceiling_test_log.clamped_cm.all.model == Approx(std::sqrt(13.0 / 10.0)).epsilon(1e-4));
  // By true change: below 1 cm t = 1, 4, 5, 7, 8 (1 0 1 .5 0); 1-3 cm t =
  // 2, 3, 9, 10 (all right); above 3 cm t = 6. "No change" is chance.
  CHECK(r.ceiling_by_change.accuracy[0] == Approx(0.5));
  CHECK(r.ceiling_by_change.accuracy[1] == Approx(1.0));
  CHECK(r.ceiling_by_change.accuracy[2] == Approx(1.0));
  CHECK(r.ceiling_by_change.outputs == std::array<Eigen::Index, kChangeBins>{40, 32, 8});
  for (double a : r.naive_by_change.accuracy) CHECK(a == Approx(0.5));
}

namespace {

SeedResult seed_with(double untrained, double learned, double exact, double clamped) {
  SeedResult r;
  r.phases.resize(2);
  for (auto& p : r.phases) {
    for (std::size_t g = 0; g < kGoalCount; ++g) {
      p.goals[g].reward.mean = untrained;
      p.oracle[g].reward.mean = -5.0;  // phase 1's oracle must not count for phase 2
      p.oracle_clamped[g].reward.mean = -5.0;
    }
  }
  for (std::size_t g = 0; g < kGoalCount; ++g) {
    r.phases[1].goals[g].reward.mean = learned;
    r.phases[1].oracle[g].reward.mean = exact;
    r.phases[1].oracle_clamped[g].reward.mean = clamped;
  }
  return r;
}

}  // namespace

TEST_CASE("the gain share: against the same phase's oracle, with a ratio-of-means interval over seeds") {
  const std::vector<SeedResult> seeds{seed_with(-0.8, -0.6, -0.4, -0.3), seed_with(-0.7, -0.6, -0.45, -0.35),
                                      seed_with(-0.9, -0.5, -0.35, -0.2)};
  const json share = gain_share_json(seeds, 1)["hold_distance"];
  // Clamped has the better mean (-0.283 against -0.4). Gains 0.2, 0.1, 0.4
  // (mean 0.7/3), room 0.5, 0.35, 0.7 (mean 1.55/3): share 0.7/1.55.
  CHECK(share["limit"] == "clamped");
  CHECK(share["limit_level"].get<double>() == Approx(-0.85 / 3.0));
  const double ratio = 0.7 / 1.55;
  CHECK(share["mean"].get<double>() == Approx(ratio));
  // z = gain - ratio x room per seed; ci = 4.303 sd(z) / sqrt(3) / mean room.
  const double z[] = {0.2 - ratio * 0.5, 0.1 - ratio * 0.35, 0.4 - ratio * 0.7};
  const double zm = (z[0] + z[1] + z[2]) / 3.0;
  const double sd =
      std::sqrt(((z[0] - zm) * (z[0] - zm) + (z[1] - zm) * (z[1] - zm) + (z[2] - zm) * (z[2] - zm)) / 2.0);
  CHECK(share["ci95"].get<double>() == Approx(4.303 * sd / std::sqrt(3.0) / (1.55 / 3.0)));
  CHECK(share["ci95"].get<double>() == Approx(0.3578).epsilon(1e-3));
  CHECK(share["per_seed"][1].get<double>() == Approx(0.1 / 0.35));
  // Phase 1's own oracle lies below the untrained model: no gain to share.
  CHECK(gain_share_json(seeds, 0)["hold_distance"]["mean"].is_null());
}

namespace {

json run_with(const std::vector<double>& hold_phase4) {
  auto figure = [](const std::vector<double>& per_seed) {
    const SeedSummary s = summarize_seeds(per_seed);
    return json{{"mean", s.mean}, {"ci95", s.ci95}, {"per_seed", per_seed}};
  };
  auto phase = [&](int n, const std::vector<double>& hold) {
    return json{{"phase", n},
                {"goals",
                 {{"hold_distance", figure(hold)},
                  {"maximize_distances", figure({8.0, 8.0, 8.0, 8.0})},
                  {"keep_forward_distance", figure({-0.5, -0.6, -0.7, -0.8})}}},
                {"test_log",
                 {{"direction_accuracy", {{"all", figure({0.6, 0.61, 0.62, 0.63})}}},
                  {"rmse_cm", {{"model", figure({3.0, 3.0, 3.0, 3.0})}, {"naive", figure({4.0, 4.0, 4.0, 4.0})}}}}},
                {"collisions_per_1000_steps", figure({0.0, 0.0, 0.0, 0.0})},
                {"forward_blocked_share", figure({0.01, 0.01, 0.01, 0.01})}};
  };
  return json{{"world", "w"},
              {"seeds", {1, 2, 3, 4}},
              {"protocol", {{"learner", {{"name", "x"}}}}},
              {"phases", {phase(1, {-0.8, -0.7, -0.9, -0.6}), phase(4, hold_phase4)}},
              {"training_seconds_per_seed", figure({10.0, 10.0, 10.0, 10.0})}};
}

}  // namespace

TEST_CASE("compare.json pairs every learner with the baseline seed by seed, per phase and goal") {
  const json base = run_with({-0.6, -0.5, -0.7, -0.4});
  // 0.1, 0.1, 0.2, 0.2 better on every seed: the separate intervals
  // overlap, the paired one lies above 0.
  const json option = run_with({-0.5, -0.4, -0.5, -0.2});
  const json c = compare_json({{"thesis", base}, {"ensemble", option}});
  const json& e = c["learners"][1];
  CHECK(c["learners"][0]["paired"].is_null());
  const json& hold = e["paired"][1]["goals"]["hold_distance"];
  CHECK(e["paired"][1]["phase"] == 4);
  CHECK(hold["mean"].get<double>() == Approx(0.15));
  CHECK(hold["ci95"].get<double>() == Approx(3.182 * std::sqrt(0.01 / 3.0) / 2.0));
  CHECK(hold["n"] == 4);
  CHECK(hold["verdict"] == "better");
  CHECK(e["paired"][1]["goals"]["maximize_distances"]["verdict"] == "n.s.");  // no difference at all
  CHECK(e["paired"][0]["goals"]["hold_distance"]["verdict"] == "n.s.");       // phase 1: the same runs
  CHECK(e["vs_baseline"]["hold_distance"] == 1);
  CHECK(e["vs_baseline"]["maximize_distances"] == 0);
  const std::string table = compare_markdown(c);
  CHECK_THAT(table, Catch::Contains("| ensemble | 4 | +0.150 [+0.058, +0.242] better | +0.000 [+0.000, +0.000] n.s."));
  CHECK_THAT(table, Catch::Contains("-0.400 ± "));
  CHECK_THAT(table, Catch::Contains(" ▲ |"));
}

TEST_CASE("compare carries the first learner's oracle rows and ceilings, which --compare measures only once") {
  const json base = run_with({-0.6, -0.5, -0.7, -0.4});
  json with_oracle = base;
  auto level = [](double hold, double maximize, double keep) {
    return json{{"hold_distance", hold}, {"maximize_distances", maximize}, {"keep_forward_distance", keep}};
  };
  with_oracle["oracle_level_by_planner"] = {{"depth", {{"2", level(-0.3, 9.0, -0.2)}, {"3", level(-0.25, 9.5, -0.15)}}},
                                            {"held_action", {{"4", level(-0.35, 9.25, -0.125)}}}};
  auto accuracy = [](double all) { return json{{"direction_accuracy", {{"all", {{"mean", all}}}}}}; };
  with_oracle["ceiling"] = {{"next_from_last", accuracy(0.713)}, {"true_change", accuracy(0.938)}};
  // The baseline without them (an older run), the option with them: the
  // yardstick is the world's, not the learner's.
  const json c = compare_json({{"thesis", base}, {"ensemble", with_oracle}});
  CHECK(c["oracle_level_by_planner"]["depth"]["3"]["maximize_distances"].get<double>() == 9.5);
  CHECK(c["ceiling"]["true_change"]["direction_accuracy"]["all"]["mean"].get<double>() == 0.938);
  const std::string table = compare_markdown(c);
  CHECK_THAT(table, Catch::Contains("| oracle, exact, depth 2 | -0.300 | 9.000 | -0.200 |"));
  CHECK_THAT(table, Catch::Contains("| oracle, exact, depth 3 | -0.250 | 9.500 | -0.150 |"));
  CHECK_THAT(table, Catch::Contains("| oracle, exact, each action held 4 steps | -0.350 | 9.250 | -0.125 |"));
  CHECK_THAT(table, Catch::Contains("71.3 % knowing the noise-free next reading"));
  CHECK_THAT(table, Catch::Contains("93.8 % knowing both noise-free readings"));
  CHECK_THAT(table, Catch::Contains(" seeds, phase 4; "));
  // A lifetime's last phase is the one the table shows, and names.
  json lifetime = base;
  lifetime["phases"][1]["phase"] = 6;
  CHECK_THAT(compare_markdown(compare_json({{"thesis", lifetime}})), Catch::Contains(" seeds, phase 6; "));
  // Without any, no rows.
  const std::string plain = compare_markdown(compare_json({{"thesis", base}}));
  CHECK_THAT(plain, !Catch::Contains("oracle, exact"));
  CHECK_THAT(plain, !Catch::Contains("ceilings"));
}

namespace {

// Five seeds' rewards for each goal, and the oracles' in the last phase.
json endpoint_results(const std::vector<std::vector<double>>& learned) {
  auto seeds = [](const std::vector<double>& v) {
    double mean = 0.0;
    for (double x : v) mean += x / static_cast<double>(v.size());
    return json{{"mean", mean}, {"ci95", 0.0}, {"per_seed", v}};
  };
  auto same = [&](double x) { return seeds(std::vector<double>(5, x)); };
  auto goals = [](const json& h, const json& m, const json& k) {
    return json{{"hold_distance", h}, {"maximize_distances", m}, {"keep_forward_distance", k}};
  };
  const json accuracy{{"direction_accuracy", {{"all", same(0.6)}}},
                      {"rmse_cm", {{"model", same(3.0)}, {"naive", same(4.0)}}}};
  const json first{{"phase", 1}, {"goals", goals(same(-0.8), same(7.5), same(-1.0))}, {"test_log", accuracy}};
  const json last{{"phase", 4},
                  {"goals", goals(seeds(learned[0]), seeds(learned[1]), seeds(learned[2]))},
                  {"test_log", accuracy},
                  {"collisions_per_1000_steps", same(0.0)},
                  {"forward_blocked_share", same(0.0)},
                  {"oracle", {{"goals", goals(same(-0.4), same(8.5), same(-0.2))}}},
                  {"oracle_clamped", {{"goals", goals(same(-0.5), same(8.4), same(-0.3))}}}};
  return json{{"world", "w"},
              {"seeds", {1, 2, 3, 4, 5}},
              {"protocol", {{"learner", {{"name", "x"}}}}},
              {"phases", json::array({first, last})},
              {"training_seconds_per_seed", same(1.0)}};
}

}  // namespace

TEST_CASE("deciding: Holm over a phase's three goals, the primary endpoint bootstrapped and non-inferior") {
  // The baseline reaches half the achievable gain on every goal and seed:
  // hold (-0.6 + 0.8) / (-0.4 + 0.8), maximize 0.5 / 1, keep forward 0.4 / 0.8.
  const json base =
      endpoint_results({std::vector<double>(5, -0.6), std::vector<double>(5, 8.0), std::vector<double>(5, -0.6)});
  // Hold better by 0.055 on average (p 7.5e-6), maximize by 0.08 with one
  // seed a little worse (p 0.027), keep forward the same.
  const json option = endpoint_results(
      {{-0.55, -0.54, -0.545, -0.548, -0.542}, {8.10, 8.12, 8.08, 8.11, 7.99}, std::vector<double>(5, -0.6)});
  const json c = compare_json({{"base", base}, {"option", option}});
  const json& goals = c["learners"][1]["paired"][1]["goals"];
  CHECK(goals["hold_distance"]["p"].get<double>() == Approx(7.523e-6).epsilon(1e-3));
  CHECK(goals["maximize_distances"]["p"].get<double>() == Approx(0.026997).epsilon(1e-3));
  // Sorted: hold x 3, maximize x 2 = 0.054, keep forward (p 1) x 1.
  CHECK(goals["hold_distance"]["p_holm"].get<double>() == Approx(3 * 7.523e-6).epsilon(1e-3));
  CHECK(goals["maximize_distances"]["p_holm"].get<double>() == Approx(2 * 0.026997).epsilon(1e-3));
  CHECK(goals["keep_forward_distance"]["p_holm"].get<double>() == Approx(1.0));
  // The interval alone says better; the family does not hold the claim.
  CHECK(goals["maximize_distances"]["verdict"] == "better");
  CHECK(goals["maximize_distances"]["holm_verdict"] == "n.s.");
  CHECK(goals["hold_distance"]["holm_verdict"] == "better");
  // The table's marks are the corrected claims.
  CHECK(c["learners"][1]["vs_baseline"]["maximize_distances"] == 0);
  CHECK(c["learners"][1]["vs_baseline"]["hold_distance"] == 1);
  CHECK_THAT(compare_markdown(c), Catch::Contains("n.s."));

  // The endpoint: the three shares' mean, against the exact oracle (its
  // mean is the better).
  const json& b = c["learners"][0]["primary"];
  CHECK(b["mean"].get<double>() == Approx(0.5));
  CHECK(b["low"].get<double>() == Approx(0.5));  // the same every seed: no spread to resample
  CHECK(b["high"].get<double>() == Approx(0.5));
  const double expected = ((0.2 + 0.055) / 0.4 + (0.5 + 0.08) / 1.0 + 0.5) / 3.0;
  CHECK(c["learners"][1]["primary"]["mean"].get<double>() == Approx(expected));
  const json& d = c["learners"][1]["primary_vs_baseline"];
  CHECK(d["mean"].get<double>() == Approx(expected - 0.5));
  CHECK(d["low"].get<double>() > 0.0);  // every resample of these seeds gains
  CHECK(d["high"].get<double>() < 0.2);
  CHECK(d["verdict"] == "better");
  CHECK(d["non_inferior"] == true);
  CHECK(c["learners"][0]["primary_vs_baseline"].is_null());
  // Swapped: worse beyond the margin is not non-inferior.
  const json swapped = compare_json({{"option", option}, {"base", base}});
  CHECK(swapped["learners"][1]["primary_vs_baseline"]["verdict"] == "worse");
  CHECK(swapped["learners"][1]["primary_vs_baseline"]["non_inferior"] == false);
  // Without an oracle there is no achievable gain: no endpoint, said as null.
  json blind = base;
  blind["phases"][1].erase("oracle");
  CHECK(compare_json({{"base", blind}, {"option", option}})["learners"][1]["primary"].is_null());
}
