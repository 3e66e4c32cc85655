#include "corvid/sim/seed_json.hpp"

#include "corvid/sim/sim_settings.hpp"
#include "homing_json.hpp"
#include "teaching_json.hpp"

#include <cmath>
#include <limits>

namespace corvid::sim {
namespace {

using nlohmann::json;

json metrics_json(const PredictionMetrics& m) {
  auto rmse = [](const RmseBySensors& r) {
    return json::array({r.all.model, r.all.naive, r.front_back.model, r.front_back.naive, r.side.model, r.side.naive});
  };
  return json{{"pairs", m.pairs},
              {"direction", {m.direction_accuracy, m.direction_accuracy_front_back, m.direction_accuracy_side}},
              {"clamped_cm", rmse(m.clamped_cm)},
              {"raw_cm", rmse(m.raw_cm)},
              {"mse", m.mse}};
}

PredictionMetrics metrics_from(const json& j) {
  PredictionMetrics m;
  auto rmse = [](const json& a) { return RmseBySensors{{a.at(0), a.at(1)}, {a.at(2), a.at(3)}, {a.at(4), a.at(5)}}; };
  m.pairs = j.at("pairs").get<Eigen::Index>();
  m.direction_accuracy = j.at("direction").at(0);
  m.direction_accuracy_front_back = j.at("direction").at(1);
  m.direction_accuracy_side = j.at("direction").at(2);
  m.clamped_cm = rmse(j.at("clamped_cm"));
  m.raw_cm = rmse(j.at("raw_cm"));
  m.rmse_cm = m.clamped_cm.all.model;
  m.naive_rmse_cm = m.clamped_cm.all.naive;
  m.mse = j.at("mse");
  return m;
}

// By change size: an empty bin's NaN is written as null and read back.
json by_change_json(const DirectionByChange& d) {
  json accuracy = json::array();
  for (double a : d.accuracy) accuracy.push_back(std::isfinite(a) ? json(a) : json(nullptr));
  return json{{"accuracy", accuracy}, {"outputs", d.outputs}};
}

DirectionByChange by_change_from(const json& j) {
  DirectionByChange d;
  if (j.at("accuracy").size() != kChangeBins || j.at("outputs").size() != kChangeBins)
    throw std::invalid_argument("expected " + std::to_string(kChangeBins) + " change bins");
  for (std::size_t b = 0; b < kChangeBins; ++b) {
    const json& a = j.at("accuracy").at(b);
    d.accuracy[b] = a.is_null() ? std::numeric_limits<double>::quiet_NaN() : a.get<double>();
    d.outputs[b] = j.at("outputs").at(b).get<Eigen::Index>();
  }
  return d;
}

json tally_json(const SafetyTally& t) {
  return json{{"steps", t.steps},
              {"collisions", t.collisions},
              {"contact_steps", t.contact_steps},
              {"max_impact_mps", t.max_impact_mps},
              {"min_clearance_m", t.min_clearance_m},
              {"longest_standstill_steps", t.longest_standstill_steps},
              {"stalls", t.stalls},
              {"stalls_touching", t.stalls_touching}};
}

// Seeds written before every step was counted have no tallies.
SafetyTally tally_from(const json& parent, const char* key) {
  SafetyTally t;
  if (!parent.contains(key)) return t;
  const json& j = parent.at(key);
  t.steps = j.at("steps");
  t.collisions = j.at("collisions");
  t.contact_steps = j.at("contact_steps");
  t.max_impact_mps = j.at("max_impact_mps");
  t.min_clearance_m = j.at("min_clearance_m");
  t.longest_standstill_steps = j.at("longest_standstill_steps");
  // Seeds written before stalls were found have none.
  t.stalls = j.value("stalls", std::uint64_t{0});
  t.stalls_touching = j.value("stalls_touching", std::uint64_t{0});
  return t;
}

json goal_json(const GoalResult& g) {
  return json{{"reward", {g.reward.n, g.reward.mean, g.reward.ci95, g.reward.has_ci}},
              {"collisions_per_1000_steps", g.collisions_per_1000_steps},
              {"forward_blocked_share", g.forward_blocked_share},
              {"contact_steps_per_1000", g.contact_steps_per_1000},
              {"standing_still_share", g.standing_still_share},
              {"safety", tally_json(g.safety)},
              {"start", {g.start.x, g.start.y, g.start.heading}},
              {"steps", g.path.size()}};
}

GoalResult goal_from(const json& j) {
  GoalResult g;
  const json& r = j.at("reward");
  g.reward = {r.at(0).get<std::size_t>(), r.at(1).get<double>(), r.at(2).get<double>(), r.at(3).get<bool>()};
  g.collisions_per_1000_steps = j.at("collisions_per_1000_steps");
  g.forward_blocked_share = j.at("forward_blocked_share");
  g.contact_steps_per_1000 = j.at("contact_steps_per_1000");
  g.standing_still_share = j.at("standing_still_share");
  g.safety = tally_from(j, "safety");
  g.start = {j.at("start").at(0), j.at("start").at(1), j.at("start").at(2)};
  // Only the number of steps: results.json needs to know that it ran.
  g.path.resize(j.at("steps").get<std::size_t>());
  return g;
}

json goals_json(const std::array<GoalResult, kGoalCount>& goals) {
  json out = json::array();
  for (const auto& g : goals) out.push_back(goal_json(g));
  return out;
}

std::array<GoalResult, kGoalCount> goals_from(const json& j) {
  std::array<GoalResult, kGoalCount> out;
  if (j.size() != kGoalCount) throw std::invalid_argument("expected " + std::to_string(kGoalCount) + " goals");
  for (std::size_t g = 0; g < kGoalCount; ++g) out[g] = goal_from(j.at(g));
  return out;
}

json oracle_rows_json(const std::vector<OracleRow>& rows) {
  json out = json::array();
  for (const auto& row : rows) {
    out.push_back({{"depth", row.depth}, {"held_steps", row.held_steps}, {"goals", goals_json(row.goals)}});
  }
  return out;
}

// Seeds written before the rows existed have none.
std::vector<OracleRow> oracle_rows_from(const json& phase, const char* key) {
  std::vector<OracleRow> rows;
  if (!phase.contains(key)) return rows;
  for (const auto& row : phase.at(key))
    rows.push_back({row.at("depth"), row.at("held_steps"), goals_from(row.at("goals"))});
  return rows;
}

// Each training as [hidden, restart, iterations, best_iteration, stop].
json selection_json(const SelectionRecord& s) {
  json runs = json::array();
  for (const auto& e : s.runs) {
    runs.push_back({e.hidden, e.restart, e.iterations, e.best_iteration, to_string(e.stop)});
  }
  return json{{"what", s.what},
              {"train_pairs", s.train_pairs},
              {"validation_pairs", s.validation_pairs},
              {"hidden", s.hidden},
              {"seconds", s.seconds},
              {"cpu_seconds", s.cpu_seconds},
              {"at_cap", s.at_cap()},
              {"runs", runs}};
}

StopReason stop_from(const std::string& text) {
  for (StopReason r : {StopReason::patience, StopReason::iteration_cap, StopReason::cancelled}) {
    if (text == to_string(r)) return r;
  }
  throw std::invalid_argument("unknown stop reason '" + text + "'");
}

SelectionRecord selection_from(const json& j) {
  SelectionRecord s;
  s.what = j.at("what");
  s.train_pairs = j.at("train_pairs");
  s.validation_pairs = j.at("validation_pairs");
  s.hidden = j.at("hidden");
  s.seconds = j.at("seconds");
  s.cpu_seconds = j.at("cpu_seconds");
  for (const auto& r : j.at("runs")) {
    SelectionEntry e;
    e.hidden = r.at(0);
    e.restart = r.at(1);
    e.iterations = r.at(2);
    e.best_iteration = r.at(3);
    e.stop = stop_from(r.at(4));
    s.runs.push_back(e);
  }
  return s;
}

}  // namespace

SimConfig envelope_from(const json& j) {
  SimConfig c;
  for (const SimSetting& s : sim_settings()) {
    // Seeds drawn before the sonar's later settings had them nominal.
    value_in(c, s) = s.in_first_envelope ? j.at(s.key).get<double>() : j.value(s.key, value_in(c, s));
  }
  return c;
}

json envelope_json(const SimConfig& c) {
  json j = json::object();
  for (const SimSetting& s : sim_settings()) j[s.key] = value_in(c, s);
  return j;
}

json seed_json(const SeedResult& r) {
  json phases = json::array();
  for (const auto& p : r.phases) {
    phases.push_back({{"phase", p.phase},
                      {"training_steps", p.training_steps},
                      {"training_pairs", p.training_pairs},
                      {"hidden", p.hidden},
                      {"learning_safety", tally_json(p.learning)},
                      {"goals", goals_json(p.goals)},
                      {"oracle", goals_json(p.oracle)},
                      {"oracle_clamped", goals_json(p.oracle_clamped)},
                      {"oracle_by_depth", oracle_rows_json(p.oracle_by_depth)},
                      {"oracle_held_action", oracle_rows_json(p.oracle_held_action)},
                      {"collisions_per_1000_steps", p.collisions_per_1000_steps},
                      {"forward_blocked_share", p.forward_blocked_share},
                      {"contact_steps_per_1000", p.contact_steps_per_1000},
                      {"standing_still_share", p.standing_still_share},
                      {"evaluation", metrics_json(p.evaluation)},
                      {"test_log", metrics_json(p.test_log)},
                      {"test_log_by_change", by_change_json(p.test_log_by_change)}});
  }
  json generalization = json::array();
  for (const auto& g : r.generalization) {
    generalization.push_back(
        {{"training_pairs", g.training_pairs}, {"hidden", g.hidden}, {"test_log", metrics_json(g.test_log)}});
  }
  json selections = json::array();
  for (const auto& s : r.selections) selections.push_back(selection_json(s));
  json out{{"seed", r.seed},
           {"phases", phases},
           {"generalization", generalization},
           {"oracle_test_log", metrics_json(r.oracle_test_log)},
           {"ceiling_test_log", metrics_json(r.ceiling_test_log)},
           {"true_change_test_log", metrics_json(r.true_change_test_log)},
           {"naive_by_change", by_change_json(r.naive_by_change)},
           {"ceiling_by_change", by_change_json(r.ceiling_by_change)},
           {"test_log_safety", tally_json(r.test_log_safety)},
           {"wall_seconds", r.wall_seconds},
           {"training_seconds", r.training_seconds},
           {"selections", selections},
           {"plan_step_us", r.plan_step_us},
           {"total_steps", r.total_steps}};
  if (r.envelope) out["envelope"] = envelope_json(*r.envelope);
  if (r.homing) out["homing"] = homing_seed_json(*r.homing);
  if (r.teaching) out["teaching"] = teaching_seed_json(*r.teaching);
  return out;
}

Result<SeedResult> seed_from_json(const json& j) {
  try {
    SeedResult r;
    r.seed = j.at("seed");
    for (const auto& p : j.at("phases")) {
      PhaseResult pr;
      pr.phase = p.at("phase");
      pr.training_steps = p.at("training_steps");
      pr.training_pairs = p.at("training_pairs");
      pr.hidden = p.at("hidden");
      pr.learning = tally_from(p, "learning_safety");
      pr.goals = goals_from(p.at("goals"));
      pr.oracle = goals_from(p.at("oracle"));
      pr.oracle_clamped = goals_from(p.at("oracle_clamped"));
      pr.oracle_by_depth = oracle_rows_from(p, "oracle_by_depth");
      pr.oracle_held_action = oracle_rows_from(p, "oracle_held_action");
      pr.collisions_per_1000_steps = p.at("collisions_per_1000_steps");
      pr.forward_blocked_share = p.at("forward_blocked_share");
      pr.contact_steps_per_1000 = p.at("contact_steps_per_1000");
      pr.standing_still_share = p.at("standing_still_share");
      pr.evaluation = metrics_from(p.at("evaluation"));
      pr.test_log = metrics_from(p.at("test_log"));
      pr.test_log_by_change = by_change_from(p.at("test_log_by_change"));
      r.phases.push_back(std::move(pr));
    }
    for (const auto& g : j.at("generalization")) {
      r.generalization.push_back({g.at("training_pairs"), g.at("hidden"), metrics_from(g.at("test_log"))});
    }
    r.oracle_test_log = metrics_from(j.at("oracle_test_log"));
    r.ceiling_test_log = metrics_from(j.at("ceiling_test_log"));
    r.true_change_test_log = metrics_from(j.at("true_change_test_log"));
    r.naive_by_change = by_change_from(j.at("naive_by_change"));
    r.ceiling_by_change = by_change_from(j.at("ceiling_by_change"));
    r.test_log_safety = tally_from(j, "test_log_safety");
    if (j.contains("envelope")) r.envelope = envelope_from(j.at("envelope"));
    if (j.contains("homing")) r.homing = homing_from(j.at("homing"));
    if (j.contains("teaching")) r.teaching = teaching_from(j.at("teaching"));
    r.wall_seconds = j.at("wall_seconds");
    r.training_seconds = j.at("training_seconds");
    // Seeds written before the selections were recorded have none.
    if (j.contains("selections")) {
      for (const auto& s : j.at("selections")) r.selections.push_back(selection_from(s));
    }
    r.plan_step_us = j.value("plan_step_us", 0.0);
    r.total_steps = j.at("total_steps");
    return r;
  } catch (const std::exception& e) {
    return Error{std::string("not a seed result: ") + e.what()};
  }
}

}  // namespace corvid::sim
