#include "corvid/sim/compare.hpp"

#include "corvid/file_io.hpp"
#include "corvid/metrics.hpp"
#include "corvid/reward.hpp"
#include "corvid/sim/results_json.hpp"
#include "corvid/statistics.hpp"
#include "primary_endpoint.hpp"

#include <algorithm>
#include <cmath>

namespace corvid::sim {

using nlohmann::json;

namespace {

json figure(const json& aggregate) {
  return json{{"mean", aggregate.value("mean", 0.0)}, {"ci95", aggregate.value("ci95", 0.0)}};
}

// One figure's paired difference, option - baseline, over their per-seed
// values (the same seeds, in the same order: read_runs and --compare see
// to it). Without them (results from before per-seed values) there are no
// pairs, which the table says rather than show a zero.
json paired_figure(const json& option, const json& baseline) {
  std::vector<double> a, b;
  if (option.contains("per_seed") && baseline.contains("per_seed")) {
    a = option["per_seed"].get<std::vector<double>>();
    b = baseline["per_seed"].get<std::vector<double>>();
  }
  const auto paired = paired_difference(a, b);
  if (!paired) return json{{"n", 0}, {"verdict", "no pairs"}, {"error", paired.error()}};
  const PairedDifference& d = *paired;
  return json{{"mean", d.difference.mean},
              {"p", d.p},
              {"ci95", d.difference.ci95},
              {"low", d.difference.mean - d.difference.ci95},
              {"high", d.difference.mean + d.difference.ci95},
              {"n", d.difference.n},
              {"verdict", to_string(d.verdict)}};
}

// Per phase: each goal's reward and the test log's direction accuracy.
json paired_json(const json& option, const json& baseline) {
  json out = json::array();
  const json& a = option["phases"];
  const json& b = baseline["phases"];
  for (std::size_t p = 0; p < std::min(a.size(), b.size()); ++p) {
    json goals;
    for (Goal g : kAllGoals)
      goals[to_string(g)] = paired_figure(a[p]["goals"][to_string(g)], b[p]["goals"][to_string(g)]);
    // Three goals, three claims: each held only as Holm's correction over
    // the three allows (family-wise 5 %).
    std::vector<double> ps;
    for (Goal g : kAllGoals) ps.push_back(goals[to_string(g)].value("p", 1.0));
    const auto holm = holm_adjust(ps);
    for (std::size_t k = 0; k < kGoalCount; ++k) {
      json& figure = goals[to_string(kAllGoals[k])];
      if (!figure.contains("p")) continue;
      figure["p_holm"] = holm[k];
      figure["holm_verdict"] = holm[k] >= 0.05 ? "n.s." : figure["verdict"];
    }
    out.push_back({{"phase", a[p]["phase"]},
                   {"goals", goals},
                   {"direction_accuracy", paired_figure(a[p]["test_log"]["direction_accuracy"]["all"],
                                                        b[p]["test_log"]["direction_accuracy"]["all"])}});
  }
  return out;
}

// A goal's mark is its claim after Holm's correction; direction accuracy,
// one claim alone, keeps its interval's.
int mark_of(const json& paired) {
  const std::string v = paired.value("holm_verdict", paired["verdict"].get<std::string>());
  return v == "better" ? 1 : (v == "worse" ? -1 : 0);
}

// A yardstick that does not depend on the learner (the oracles plan from
// the phases' start poses, the ceilings score the test log; both the same
// for every learner on the same seeds), from the first run that has it:
// `--compare` runs the oracles with the first learner only.
json yardstick_of(const std::vector<std::pair<std::string, json>>& runs, const char* key) {
  for (const auto& [name, r] : runs) {
    if (r.contains(key)) return r[key];
  }
  return json();
}

// Whether a run's learner is corvid's default one, whatever it was called:
// the settings decide, so "thesis" is marked while the default is the
// thesis's learner and stops being marked the day the default changes.
bool is_default_learner(json protocol_learner) {
  static const json settings = [] {
    json s = learner_json(*learner_from_name("default"));
    s.erase("name");
    return s;
  }();
  if (!protocol_learner.is_object()) return false;
  protocol_learner.erase("name");
  // Runs from before the RPROP rule was recorded all used iRPROP+.
  if (!protocol_learner.contains("rprop")) protocol_learner["rprop"] = "irprop+";
  return protocol_learner == settings;
}

// The first protocol setting in which `a` and `b` differ, "key: A, not B",
// empty when they agree. What may differ between runs that pair: the
// learner (what is compared) and the oracles (--compare evaluates them
// with the first learner only; they do not depend on the learner).
std::string same_protocol(const json& a, const json& b) {
  const auto compared = [](const std::string& key) { return key != "learner" && key.rfind("oracle", 0) != 0; };
  for (const auto& [key, value] : a.items()) {
    if (!compared(key)) continue;
    if (!b.contains(key)) return key + ": " + value.dump() + ", where the other run has none";
    if (b[key] != value) return key + ": " + value.dump() + ", not " + b[key].dump();
  }
  for (const auto& [key, value] : b.items()) {
    if (compared(key) && !a.contains(key)) return key + ": none, not " + value.dump();
  }
  return {};
}

}  // namespace

json compare_json(const std::vector<std::pair<std::string, json>>& runs) {
  const json oracle = yardstick_of(runs, "oracle_level");
  json learners = json::array();
  for (const auto& [name, r] : runs) {
    const json& phases = r["phases"];
    const json& last = phases.back();
    const json protocol_learner = r["protocol"].value("learner", json());
    json l{
        {"learner", name}, {"protocol_learner", protocol_learner}, {"default", is_default_learner(protocol_learner)}};
    json per_phase = json::array();
    for (const auto& p : phases) {
      json goals;
      for (Goal g : kAllGoals) goals[to_string(g)] = figure(p["goals"][to_string(g)]);
      per_phase.push_back({{"phase", p["phase"]}, {"goals", goals}});
    }
    l["phases"] = per_phase;
    // The learner's own share with its interval over seeds (results.json
    // has it since issue 23); older results get the share of means
    // against the oracle's level over all phases.
    json share, share_ci;
    for (Goal g : kAllGoals) {
      const std::string goal = to_string(g);
      if (last.contains("achievable_gain_share_over_seeds")) {
        share[goal] = last["achievable_gain_share_over_seeds"][goal]["mean"];
        share_ci[goal] = last["achievable_gain_share_over_seeds"][goal]["ci95"];
        continue;
      }
      const double untrained = phases.front()["goals"][goal]["mean"];
      const double learned = last["goals"][goal]["mean"];
      const double best = oracle.is_null() ? std::nan("") : oracle[goal]["best"].get<double>();
      share[goal] = !std::isfinite(best) || best - untrained <= 1e-9 ? json(nullptr)
                                                                     : json((learned - untrained) / (best - untrained));
      share_ci[goal] = nullptr;
    }
    l["achievable_gain_share"] = share;
    l["achievable_gain_share_ci95"] = share_ci;
    l["direction_accuracy"] = figure(last["test_log"]["direction_accuracy"]["all"]);
    l["rmse_cm"] = figure(last["test_log"]["rmse_cm"]["model"]);
    l["rmse_cm_naive"] = figure(last["test_log"]["rmse_cm"]["naive"]);
    l["collisions_per_1000_steps"] = figure(last["collisions_per_1000_steps"]);
    l["forward_blocked_share"] = figure(last["forward_blocked_share"]);
    l["plan_step_us"] = figure(r.value("plan_step_us", json{{"mean", 0.0}, {"ci95", 0.0}}));
    l["training_seconds_per_seed"] = figure(r["training_seconds_per_seed"]);
    // The smallest generalisation size at which the model beats "no change".
    json beats = nullptr;
    for (const auto& g : r.value("generalization", json::array())) {
      if (g["test_log"]["rmse_cm"]["model"]["mean"].get<double>() <
          g["test_log"]["rmse_cm"]["naive"]["mean"].get<double>()) {
        beats = g["training_pairs"];
        break;
      }
    }
    l["beats_naive_from_pairs"] = beats;
    learners.push_back(l);
  }
  // Against the baseline (the first learner), seed by seed: every learner
  // ran on the same seeds and start poses. vs_baseline marks phase 4.
  for (std::size_t i = 0; i < learners.size(); ++i) {
    auto& l = learners[i];
    const json paired = paired_json(runs[i].second, runs[0].second);
    json vs;
    for (Goal g : kAllGoals) vs[to_string(g)] = paired.empty() ? 0 : mark_of(paired.back()["goals"][to_string(g)]);
    vs["direction_accuracy"] = paired.empty() ? 0 : mark_of(paired.back()["direction_accuracy"]);
    l["vs_baseline"] = vs;
    l["paired"] = i == 0 ? json(nullptr) : paired;
    l["primary"] = primary_json(runs[i].second, runs[0].second);
    l["primary_vs_baseline"] = i == 0 ? json(nullptr) : primary_paired_json(runs[i].second, runs[0].second);
  }
  json out{{"world", runs.empty() ? json() : runs[0].second.value("world", json())},
           {"seeds", runs.empty() ? json() : runs[0].second.value("seeds", json())},
           {"baseline", runs.empty() ? json() : json(runs[0].first)},
           {"oracle_level", oracle},
           {"oracle_level_by_planner", yardstick_of(runs, "oracle_level_by_planner")},
           {"ceiling", yardstick_of(runs, "ceiling")},
           {"primary_endpoint",
            {{"definition",
              "the last phase's share of the achievable gain, (learned - untrained) / (oracle - untrained), a ratio "
              "of means over seeds per goal, averaged over the three goals; intervals: bootstrap over seeds (2000 "
              "resamples, percentile 95 %), a learner's difference from the baseline on the same resampled seeds"},
             {"non_inferiority_margin", kNonInferiorityMargin}}},
           {"learners", learners}};
  return out;
}

Result<std::string> write_comparison(const std::string& out_dir,
                                     const std::vector<std::pair<std::string, json>>& runs) {
  const json table = compare_json(runs);
  std::string markdown = compare_markdown(table);
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"compare.json", table.dump(2) + "\n"},
                                   std::pair<std::string, std::string>{"compare.md", markdown}}) {
    if (auto w = atomic_write_file(out_dir + "/" + name, std::vector<std::uint8_t>(text.begin(), text.end())); !w) {
      return Error{w.error()};
    }
  }
  return markdown;
}

Result<std::vector<std::pair<std::string, json>>> read_runs(const std::vector<std::string>& dirs) {
  constexpr std::size_t kMaxResultsBytes = 64U << 20U;
  std::vector<std::pair<std::string, json>> runs;
  for (const std::string& dir : dirs) {
    const std::string path = dir + "/results.json";
    auto bytes = read_whole_file(path, kMaxResultsBytes);
    if (!bytes) return Error{bytes.error()};
    json r = json::parse(bytes->begin(), bytes->end(), nullptr, false);
    if (r.is_discarded() || !r.is_object()) return Error{path + ": not JSON"};
    const json* phases = r.contains("phases") ? &r["phases"] : nullptr;
    if (phases == nullptr || !phases->is_array() || phases->empty() || !r.contains("seeds")) {
      return Error{path + ": not an experiment's results (no \"phases\" or \"seeds\")"};
    }
    const json learner = r.value("protocol", json::object()).value("learner", json::object());
    const std::string name = learner.is_object() ? learner.value("name", dir) : dir;
    if (!runs.empty()) {
      const json& first = runs.front().second;
      if (r.value("world", "") != first.value("world", "")) {
        return Error{path + ": world " + r.value("world", "?") + ", not " + first.value("world", "?") + " as in " +
                     dirs.front()};
      }
      if (r["seeds"] != first["seeds"]) return Error{path + ": other seeds than " + dirs.front() + "'s"};
      if (auto same = same_protocol(r.value("protocol", json::object()), first.value("protocol", json::object()));
          !same.empty()) {
        return Error{path + ": protocol." + same + " as in " + dirs.front() +
                     ": runs of different protocols do not pair"};
      }
    }
    runs.emplace_back(name, std::move(r));
  }
  return runs;
}

}  // namespace corvid::sim
