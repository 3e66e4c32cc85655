// results.json read back for people: the CSV summary and the printed table.
#include "corvid/sim/results_json.hpp"

#include "homing_json.hpp"
#include "results_yardstick.hpp"
#include "teaching_json.hpp"

#include <iomanip>
#include <sstream>

namespace corvid::sim {

using nlohmann::json;

namespace {

void print_oracle_planner_levels(std::ostream& out, const json& r) {
  if (!r.contains("oracle_level_by_planner")) return;
  auto line = [&](const std::string& what, const json& level) {
    out << std::left << std::setw(36) << what << std::right << std::setw(6) << level["hold_distance"].get<double>()
        << std::setw(20) << level["maximize_distances"].get<double>() << std::setw(14)
        << level["keep_forward_distance"].get<double>() << "\n";
  };
  const json& levels = r["oracle_level_by_planner"];
  for (const auto& [depth, level] : levels["depth"].items()) line("oracle, exact, depth " + depth + ":", level);
  for (const auto& [steps, level] : levels["held_action"].items())
    line("oracle, exact, held " + steps + " steps:", level);
}

}  // namespace

std::string csv_summary(const json& results) {
  std::ostringstream csv;
  csv << "phase,training_steps,metric,mean,ci95\n";
  for (const auto& phase : results["phases"]) {
    auto row = [&](const std::string& metric, const json& m) {
      csv << phase["phase"] << ',' << phase["training_steps"] << ',' << metric << ',' << m["mean"].get<double>() << ','
          << m["ci95"].get<double>() << '\n';
    };
    for (const auto& [goal, m] : phase["goals"].items()) row("reward_" + goal, m);
    if (phase.contains("oracle")) {
      for (const auto& [goal, m] : phase["oracle"]["goals"].items()) row("oracle_reward_" + goal, m);
      for (const auto& [goal, m] : phase["oracle_clamped"]["goals"].items()) row("oracle_clamped_reward_" + goal, m);
      for (const auto& [key, prefix] : {std::pair<const char*, const char*>{"oracle_by_depth", "oracle_depth"},
                                        std::pair<const char*, const char*>{"oracle_held_action", "oracle_held"}}) {
        if (!phase.contains(key)) continue;
        for (const auto& [row_key, o] : phase[key].items()) {
          if (std::string(key) == "oracle_by_depth" && row_key == "2") continue;  // `oracle` itself
          for (const auto& [goal, m] : o["goals"].items()) row(prefix + row_key + "_reward_" + goal, m);
        }
      }
    }
    row("collisions_per_1000_steps", phase["collisions_per_1000_steps"]);
    row("forward_blocked_share", phase["forward_blocked_share"]);
    row("contact_steps_per_1000", phase["contact_steps_per_1000"]);
    row("standing_still_share", phase["standing_still_share"]);
    for (const auto& [goal, m] : phase["safety"].items()) {
      for (const auto& [measure, figure] : m.items()) row(measure + "_" + goal, figure);
    }
    for (const auto& [measure, figure] : phase["learning_safety"].items()) row("learning_" + measure, figure);
    row("evaluation_direction_accuracy", phase["direction_accuracy"]["all"]);
    row("evaluation_rmse_cm_model", phase["rmse_cm"]["model"]);
    row("evaluation_rmse_cm_naive", phase["rmse_cm"]["naive"]);
    row("test_log_direction_accuracy", phase["test_log"]["direction_accuracy"]["all"]);
    row("test_log_direction_accuracy_front_back", phase["test_log"]["direction_accuracy"]["front_back"]);
    row("test_log_direction_accuracy_side", phase["test_log"]["direction_accuracy"]["side"]);
    row("test_log_rmse_cm_model", phase["test_log"]["rmse_cm"]["model"]);
    row("test_log_rmse_cm_naive", phase["test_log"]["rmse_cm"]["naive"]);
    row("test_log_rmse_cm_raw_model", phase["test_log"]["rmse_cm_raw"]["model"]);
    row("test_log_rmse_cm_raw_naive", phase["test_log"]["rmse_cm_raw"]["naive"]);
  }
  return csv.str();
}

void print_table(std::ostream& out, const json& r) {
  auto m = [](const json& j) { return j["mean"].get<double>(); };
  out << std::fixed << std::setprecision(3);
  out << "phase steps  hold_distance  maximize_distances  keep_forward  test-log direction  rmse_cm(model/naive)  "
         "coll/1000  contact/1000  fwd-blocked  still\n";
  for (const auto& p : r["phases"]) {
    out << std::setw(5) << p["phase"].get<int>() << std::setw(6) << p["training_steps"].get<int>() << std::setw(15)
        << m(p["goals"]["hold_distance"]) << std::setw(20) << m(p["goals"]["maximize_distances"]) << std::setw(14)
        << m(p["goals"]["keep_forward_distance"]) << std::setw(18)
        << 100.0 * m(p["test_log"]["direction_accuracy"]["all"]) << "%" << std::setw(11)
        << m(p["test_log"]["rmse_cm"]["model"]) << " / " << std::setw(6) << m(p["test_log"]["rmse_cm"]["naive"])
        << std::setw(11) << m(p["collisions_per_1000_steps"]) << std::setw(14) << m(p["contact_steps_per_1000"])
        << std::setw(13) << m(p["forward_blocked_share"]) << std::setw(7) << m(p["standing_still_share"]) << "\n";
  }
  // The steps no evaluation sees: most of those a seed drives.
  auto driven = [&](const std::string& what, const json& t) {
    if (m(t["steps"]) == 0.0) return;
    out << "  " << what << ": " << std::setprecision(0) << m(t["steps"]) << " steps, " << std::setprecision(3)
        << m(t["collisions_per_1000_steps"]) << " coll/1000, " << m(t["contact_steps_per_1000"])
        << " contact/1000, max impact " << m(t["max_impact_mps"]) << " m/s, min clearance " << m(t["min_clearance_m"])
        << " m, longest standstill " << std::setprecision(1) << m(t["longest_standstill_s"]) << " s";
    if (t.contains("stalls")) out << ", stalls " << m(t["stalls"]) << " (" << m(t["stalls_touching"]) << " touching)";
    out << "\n" << std::setprecision(3);
  };
  out << "every step driven (means over seeds):\n";
  if (r.contains("driven_safety")) driven("in all", r["driven_safety"]);
  if (r.contains("test_log_safety")) driven("test log", r["test_log_safety"]);
  for (const auto& p : r["phases"]) {
    if (p.contains("learning_safety")) {
      driven("phase " + std::to_string(p["phase"].get<int>()) + " learning", p["learning_safety"]);
    }
  }
  if (r.contains("oracle_level")) {
    const json& o = r["oracle_level"];
    auto best = [&](const char* goal) { return o[goal]["best"].get<double>(); };
    out << "oracle (limit of the architecture):" << std::setw(7) << best("hold_distance") << std::setw(20)
        << best("maximize_distances") << std::setw(14) << best("keep_forward_distance") << std::setw(18)
        << 100.0 * m(r["ceiling"]["next_from_last"]["direction_accuracy"]["all"]) << "% (ceiling)\n";
    print_oracle_planner_levels(out, r);
  }
  print_yardstick(out, r);
  print_homing(out, r);
  print_teaching(out, r);
  out << "thesis (real robot, phase 4): hold -0.25, maximize 8.1 -> 8.65, keep forward -0.5, direction ~64 %\n";
  out.unsetf(std::ios::floatfield);
}

json survey_json(const std::string& world, const SurveyResult& s) {
  json goals;
  for (std::size_t g = 0; g < kGoalCount; ++g) {
    const Distribution& d = s.reward[g];
    goals[to_string(kAllGoals[g])] = {{"mean", d.mean}, {"p10", d.p10}, {"p50", d.p50},
                                      {"p90", d.p90},   {"max", d.max}, {"untrained_mean", s.untrained_reward[g]}};
  }
  return json{{"world", world}, {"poses", s.poses}, {"no_echo_share", s.no_echo_share}, {"goals", goals}};
}

void print_survey(std::ostream& out, const std::string& world, const SurveyResult& s) {
  out << std::fixed << std::setprecision(3);
  out << "survey of " << world << ": " << s.poses << " random free standing poses, no echo on "
      << 100.0 * s.no_echo_share << " % of readings\n";
  out << "goal                     mean      p10      p50      p90      max   untrained robot\n";
  for (std::size_t g = 0; g < kGoalCount; ++g) {
    const Distribution& d = s.reward[g];
    out << std::left << std::setw(22) << to_string(kAllGoals[g]) << std::right << std::setw(8) << d.mean << std::setw(9)
        << d.p10 << std::setw(9) << d.p50 << std::setw(9) << d.p90 << std::setw(9) << d.max << std::setw(12)
        << s.untrained_reward[g] << "\n";
  }
  out.unsetf(std::ios::floatfield);
}

}  // namespace corvid::sim
