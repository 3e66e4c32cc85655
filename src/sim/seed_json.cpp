#include "corvid/sim/seed_json.hpp"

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

json goal_json(const GoalResult& g) {
  return json{{"reward", {g.reward.n, g.reward.mean, g.reward.ci95, g.reward.has_ci}},
              {"collisions_per_1000_steps", g.collisions_per_1000_steps},
              {"forward_blocked_share", g.forward_blocked_share},
              {"contact_steps_per_1000", g.contact_steps_per_1000},
              {"standing_still_share", g.standing_still_share},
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

json seed_json(const SeedResult& r) {
  json phases = json::array();
  for (const auto& p : r.phases) {
    phases.push_back({{"phase", p.phase},
                      {"training_steps", p.training_steps},
                      {"training_pairs", p.training_pairs},
                      {"hidden", p.hidden},
                      {"goals", goals_json(p.goals)},
                      {"oracle", goals_json(p.oracle)},
                      {"oracle_clamped", goals_json(p.oracle_clamped)},
                      {"collisions_per_1000_steps", p.collisions_per_1000_steps},
                      {"forward_blocked_share", p.forward_blocked_share},
                      {"contact_steps_per_1000", p.contact_steps_per_1000},
                      {"standing_still_share", p.standing_still_share},
                      {"evaluation", metrics_json(p.evaluation)},
                      {"test_log", metrics_json(p.test_log)}});
  }
  json generalization = json::array();
  for (const auto& g : r.generalization) {
    generalization.push_back(
        {{"training_pairs", g.training_pairs}, {"hidden", g.hidden}, {"test_log", metrics_json(g.test_log)}});
  }
  json selections = json::array();
  for (const auto& s : r.selections) selections.push_back(selection_json(s));
  return json{{"seed", r.seed},
              {"phases", phases},
              {"generalization", generalization},
              {"oracle_test_log", metrics_json(r.oracle_test_log)},
              {"wall_seconds", r.wall_seconds},
              {"training_seconds", r.training_seconds},
              {"selections", selections},
              {"plan_step_us", r.plan_step_us},
              {"total_steps", r.total_steps}};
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
      pr.goals = goals_from(p.at("goals"));
      pr.oracle = goals_from(p.at("oracle"));
      pr.oracle_clamped = goals_from(p.at("oracle_clamped"));
      pr.collisions_per_1000_steps = p.at("collisions_per_1000_steps");
      pr.forward_blocked_share = p.at("forward_blocked_share");
      pr.contact_steps_per_1000 = p.at("contact_steps_per_1000");
      pr.standing_still_share = p.at("standing_still_share");
      pr.evaluation = metrics_from(p.at("evaluation"));
      pr.test_log = metrics_from(p.at("test_log"));
      r.phases.push_back(std::move(pr));
    }
    for (const auto& g : j.at("generalization")) {
      r.generalization.push_back({g.at("training_pairs"), g.at("hidden"), metrics_from(g.at("test_log"))});
    }
    r.oracle_test_log = metrics_from(j.at("oracle_test_log"));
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
