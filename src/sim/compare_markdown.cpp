// compare.json as the Markdown table `corvid-sim compare` prints: each
// learner's phase-4 figures, the primary endpoint, and each against the
// baseline seed by seed.
#include "corvid/sim/compare.hpp"

#include "corvid/reward.hpp"

#include <iomanip>
#include <sstream>

namespace corvid::sim {

using nlohmann::json;

namespace {

// The pre-declared primary endpoint, each learner's and against the baseline.
std::string primary_markdown(const json& c) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(3);
  bool header = false;
  for (const auto& l : c["learners"]) {
    const json& p = l.value("primary", json());
    if (p.is_null()) continue;
    if (!header) {
      o << "\nPrimary endpoint (pre-declared): the mean over the three goals of the last phase's share of the "
        << "achievable gain, [bootstrap 95 % interval over seeds]; against " << c["baseline"].get<std::string>()
        << " paired by seed, non-inferior when the difference's lower bound is above -"
        << c["primary_endpoint"]["non_inferiority_margin"].get<double>() << ".\n\n";
      o << "| learner | primary endpoint | minus baseline | verdict | non-inferior |\n|---|---|---|---|---|\n";
      header = true;
    }
    o << "| " << l["learner"].get<std::string>() << " | " << p["mean"].get<double>() << " [" << p["low"].get<double>()
      << ", " << p["high"].get<double>() << "] | ";
    const json& d = l.value("primary_vs_baseline", json());
    if (d.is_null()) {
      o << "- | - | - |\n";
    } else {
      o << std::showpos << d["mean"].get<double>() << " [" << d["low"].get<double>() << ", " << d["high"].get<double>()
        << "]" << std::noshowpos << " | " << d["verdict"].get<std::string>() << " | "
        << (d["non_inferior"].get<bool>() ? "yes" : "no") << " |\n";
    }
  }
  return o.str();
}

// Each learner against the baseline, seed by seed, every phase.
std::string paired_markdown(const json& c) {
  std::ostringstream o;
  auto cell = [&](const json& d, double scale, int digits) {
    if (!d.contains("mean")) return std::string("no pairs");
    std::ostringstream s;
    s << std::showpos << std::fixed << std::setprecision(digits) << scale * d["mean"].get<double>() << " ["
      << scale * d["low"].get<double>() << ", " << scale * d["high"].get<double>() << "] "
      << d.value("holm_verdict", d["verdict"]).get<std::string>();
    return s.str();
  };
  bool header = false;
  for (const auto& l : c["learners"]) {
    if (!l.contains("paired") || !l["paired"].is_array()) continue;
    if (!header) {
      const json& first = l["paired"].empty() ? json() : l["paired"][0]["goals"]["hold_distance"];
      o << "\nPaired against " << c["baseline"].get<std::string>() << ", seed by seed: the mean difference "
        << "(learner - baseline) [its 95 % Student's t interval over the "
        << (first.is_null() ? 0 : first["n"].get<int>()) << " seeds' differences]; better / worse: the interval "
        << "lies wholly above / below 0 and the claim survives Holm's correction over a phase's three goals "
        << "(p_holm < 0.05 in compare.json), n.s. otherwise.\n\n";
      o << "| learner | phase | hold distance | maximize distances | keep forward distance | direction % points |\n";
      o << "|---|---|---|---|---|---|\n";
      header = true;
    }
    for (const auto& p : l["paired"]) {
      o << "| " << l["learner"].get<std::string>() << " | " << std::noshowpos << p["phase"].get<int>();
      for (Goal g : kAllGoals) o << " | " << cell(p["goals"][to_string(g)], 1.0, 3);
      o << " | " << cell(p["direction_accuracy"], 100.0, 1) << " |\n";
    }
  }
  return o.str();
}

}  // namespace

std::string compare_markdown(const json& c) {
  std::ostringstream o;
  o << std::fixed;
  auto pm = [&](const json& f, int digits) {
    std::ostringstream s;
    s << std::fixed << std::setprecision(digits) << f["mean"].get<double>() << " ± " << f["ci95"].get<double>();
    return s.str();
  };
  auto mark = [](int v) { return v > 0 ? " ▲" : (v < 0 ? " ▼" : ""); };
  // The last phase: the thesis's 4, or 6 with --lifetime.
  const json& learners = c["learners"];
  const json last_phase =
      learners.empty() || learners[0]["phases"].empty() ? json(4) : learners[0]["phases"].back()["phase"];
  o << "World " << c["world"].get<std::string>() << ", " << c["seeds"].size() << " seeds, phase " << last_phase.dump()
    << "; ± is the 95 % "
    << "interval over seeds; ▲/▼: the seed-by-seed difference from " << c["baseline"].get<std::string>()
    << " has its 95 % Student's t interval wholly above / below 0 (the paired table below).\n\n";
  o << "| learner | hold distance | maximize distances | keep forward distance | gain share h/m/k | direction % "
       "| RMSE cm (naive) | beats naive from | collisions /1000 | fwd blocked | plan µs | training s |\n";
  o << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& l : c["learners"]) {
    const json& goals = l["phases"].back()["goals"];
    o << "| " << l["learner"].get<std::string>() << (l.value("default", false) ? " (default)" : "");
    for (Goal g : kAllGoals) {
      o << " | " << pm(goals[to_string(g)], 3) << mark(l["vs_baseline"][to_string(g)].get<int>());
    }
    o << " | ";
    bool first = true;
    for (Goal g : kAllGoals) {
      const json& s = l["achievable_gain_share"][to_string(g)];
      const json ci = l.value("achievable_gain_share_ci95", json::object()).value(to_string(g), json());
      o << (first ? "" : "/") << std::setprecision(2);
      if (s.is_null()) {
        o << "-";
      } else {
        o << s.get<double>();
        if (ci.is_number()) o << " ± " << ci.get<double>();
      }
      first = false;
    }
    json da = l["direction_accuracy"];
    da["mean"] = 100.0 * da["mean"].get<double>();
    da["ci95"] = 100.0 * da["ci95"].get<double>();
    o << " | " << pm(da, 1) << mark(l["vs_baseline"]["direction_accuracy"].get<int>());
    o << " | " << pm(l["rmse_cm"], 2) << " (" << std::setprecision(2) << l["rmse_cm_naive"]["mean"].get<double>()
      << ")";
    o << " | " << (l["beats_naive_from_pairs"].is_null() ? std::string("-") : l["beats_naive_from_pairs"].dump());
    o << " | " << pm(l["collisions_per_1000_steps"], 2) << " | " << pm(l["forward_blocked_share"], 3) << " | "
      << pm(l["plan_step_us"], 2) << " | " << pm(l["training_seconds_per_seed"], 0) << " |\n";
  }
  if (!c["oracle_level"].is_null()) {
    o << "| oracle (best of exact, clamped)";
    for (Goal g : kAllGoals)
      o << " | " << std::setprecision(3) << c["oracle_level"][to_string(g)]["best"].get<double>();
    o << " | 1/1/1 | | | | | | | |\n";
  }
  // The planner's own limit: the exact oracle with deeper trees and with
  // held actions (the gain share stays against depth 2, the thesis's).
  const json planner = c.value("oracle_level_by_planner", json());
  auto planner_row = [&](const std::string& what, const json& level) {
    o << "| " << what;
    for (Goal g : kAllGoals) o << " | " << std::setprecision(3) << level[to_string(g)].get<double>();
    o << " | | | | | | | | |\n";
  };
  if (planner.is_object()) {
    for (const auto& [depth, level] : planner["depth"].items()) planner_row("oracle, exact, depth " + depth, level);
    for (const auto& [steps, level] : planner["held_action"].items())
      planner_row("oracle, exact, each action held " + steps + " steps", level);
  }
  const json ceiling = c.value("ceiling", json());
  if (ceiling.is_object()) {
    auto pct = [](const json& figure) {
      std::ostringstream s;
      s << std::fixed << std::setprecision(1) << 100.0 * figure["direction_accuracy"]["all"]["mean"].get<double>();
      return s.str();
    };
    o << "\nDirection ceilings on the test log: " << pct(ceiling["next_from_last"])
      << " % knowing the noise-free next reading (from the noisy last), " << pct(ceiling["true_change"])
      << " % knowing both noise-free readings.\n";
  }
  o << primary_markdown(c);
  o << paired_markdown(c);
  return o.str();
}

}  // namespace corvid::sim
