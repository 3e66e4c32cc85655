#include "corvid/sim/results_json.hpp"

#include "corvid/sim/seed_json.hpp"
#include "experiment_rig.hpp"
#include "homing_json.hpp"
#include "results_yardstick.hpp"
#include "teaching_json.hpp"

namespace corvid::sim {

using nlohmann::json;

// Over seeds: Student's t with n - 1 degrees of freedom (a handful of
// independent runs); 0 for a single seed.
json aggregate(const std::vector<double>& values) {
  const SeedSummary s = summarize_seeds(values);
  return json{{"mean", s.mean}, {"ci95", s.ci95}, {"sd", s.sd}, {"n", s.n}, {"per_seed", values}};
}

json difference_json(const std::vector<double>& option, const std::vector<double>& baseline) {
  const auto d = paired_difference(option, baseline);
  if (!d) return {{"error", d.error()}};
  return {{"mean", d->difference.mean}, {"ci95", d->difference.ci95}, {"n", d->difference.n}};
}

namespace {

template <typename Get>
json across(const std::vector<SeedResult>& results, Get&& get) {
  std::vector<double> values;
  for (const auto& r : results) values.push_back(static_cast<double>(get(r)));
  return aggregate(values);
}

template <typename Get>
json goals_json(const std::vector<SeedResult>& results, Get&& goal_of) {
  json goals;
  for (std::size_t g = 0; g < kGoalCount; ++g) {
    json m = across(results, [&](const SeedResult& r) { return goal_of(r, g).reward.mean; });
    // Within each run: the thesis's 2 sd / sqrt(n) over its steps.
    std::vector<double> within;
    for (const auto& r : results) within.push_back(goal_of(r, g).reward.ci95);
    m["within_run_ci95"] = within;
    goals[to_string(kAllGoals[g])] = m;
  }
  return goals;
}

// The steps a tally counted, over seeds: how often and how hard the robot
// touched things, how near it came, how long it stood.
json tallies_json(const std::vector<SafetyTally>& tallies) {
  auto of = [&](auto field) {
    std::vector<double> values;
    for (const auto& t : tallies) values.push_back(static_cast<double>(field(t)));
    return aggregate(values);
  };
  return {{"steps", of([](const SafetyTally& t) { return t.steps; })},
          {"collisions_per_1000_steps", of([](const SafetyTally& t) { return t.collisions_per_1000_steps(); })},
          {"contact_steps_per_1000", of([](const SafetyTally& t) { return t.contact_steps_per_1000(); })},
          {"max_impact_mps", of([](const SafetyTally& t) { return t.max_impact_mps; })},
          {"min_clearance_m", of([](const SafetyTally& t) { return t.min_clearance_m; })},
          {"longest_standstill_s", of([](const SafetyTally& t) { return t.longest_standstill_steps * kPeriod_s; })},
          {"stalls", of([](const SafetyTally& t) { return t.stalls; })},
          {"stalls_touching", of([](const SafetyTally& t) { return t.stalls_touching; })}};
}

template <typename Get>
json tally_across(const std::vector<SeedResult>& results, Get&& tally_of) {
  std::vector<SafetyTally> tallies;
  for (const auto& r : results) tallies.push_back(tally_of(r));
  return tallies_json(tallies);
}

// What a user counts, per goal: touching things, and not moving at all
// (the price a governor could make the robot pay for touching nothing).
template <typename Get>
json safety_json(const std::vector<SeedResult>& results, Get&& goal_of) {
  json goals;
  for (std::size_t g = 0; g < kGoalCount; ++g) {
    auto of = [&](auto field) { return across(results, [&](const SeedResult& r) { return field(goal_of(r, g)); }); };
    json goal = tally_across(results, [&](const SeedResult& r) -> const SafetyTally& { return goal_of(r, g).safety; });
    goal.erase("steps");
    // From the goal's own figures, which seed files from before the tallies
    // have too (a merge of old and new seeds reads alike).
    goal["collisions_per_1000_steps"] = of([](const GoalResult& x) { return x.collisions_per_1000_steps; });
    goal["contact_steps_per_1000"] = of([](const GoalResult& x) { return x.contact_steps_per_1000; });
    goal["forward_blocked_share"] = of([](const GoalResult& x) { return x.forward_blocked_share; });
    goal["standing_still_share"] = of([](const GoalResult& x) { return x.standing_still_share; });
    goals[to_string(kAllGoals[g])] = goal;
  }
  return goals;
}

// Prediction measures of one PredictionMetrics member across seeds.
template <typename Get>
json prediction_json(const std::vector<SeedResult>& results, Get&& metrics_of) {
  auto of = [&](auto field) { return across(results, [&](const SeedResult& r) { return field(metrics_of(r)); }); };
  auto rmse = [&](auto kind) {
    return json{{"model", of([&](const PredictionMetrics& m) { return kind(m).all.model; })},
                {"naive", of([&](const PredictionMetrics& m) { return kind(m).all.naive; })},
                {"model_front_back", of([&](const PredictionMetrics& m) { return kind(m).front_back.model; })},
                {"naive_front_back", of([&](const PredictionMetrics& m) { return kind(m).front_back.naive; })},
                {"model_side", of([&](const PredictionMetrics& m) { return kind(m).side.model; })},
                {"naive_side", of([&](const PredictionMetrics& m) { return kind(m).side.naive; })}};
  };
  return json{{"pairs", of([](const PredictionMetrics& m) { return m.pairs; })},
              {"direction_accuracy",
               {{"all", of([](const PredictionMetrics& m) { return m.direction_accuracy; })},
                {"front_back", of([](const PredictionMetrics& m) { return m.direction_accuracy_front_back; })},
                {"side", of([](const PredictionMetrics& m) { return m.direction_accuracy_side; })}}},
              {"rmse_cm", rmse([](const PredictionMetrics& m) -> const RmseBySensors& { return m.clamped_cm; })},
              {"rmse_cm_raw", rmse([](const PredictionMetrics& m) -> const RmseBySensors& { return m.raw_cm; })}};
}

}  // namespace

namespace {

double mean_of(const json& aggregate) {
  return aggregate["mean"].get<double>();
}

// Each oracle row's level as `oracle_level` has it (the mean over the
// phases, per goal): the planner's limit by depth and with held actions.
json oracle_planner_levels(const json& phases) {
  json levels = {{"depth", json::object()}, {"held_action", json::object()}};
  for (const auto& [kind, key] : {std::pair<const char*, const char*>{"depth", "oracle_by_depth"},
                                  std::pair<const char*, const char*>{"held_action", "oracle_held_action"}}) {
    for (const auto& [row, first] : phases[0][key].items()) {
      for (const auto& [goal, m] : first["goals"].items()) {
        double level = 0.0;
        for (const auto& phase : phases)
          level += mean_of(phase[key][row]["goals"][goal]) / static_cast<double>(phases.size());
        levels[kind][row][goal] = level;
      }
    }
  }
  return levels;
}

}  // namespace

json results_json(const RunDescription& run, const std::vector<SeedResult>& results) {
  json out;
  out["world"] = run.world;
  out["corvid_version"] = corvid_version();
  out["protocol"] = run.protocol;
  out["intervals"] = {
      {"over_seeds", "ci95 = t(0.975, n - 1) sd / sqrt(n), Student's t over the n seeds"},
      {"within_run", "within_run_ci95 = 2 sd / sqrt(n) over a run's n >= 60 steps (the thesis's), 0 below 60"}};
  std::vector<std::uint64_t> seeds;
  for (const auto& r : results) seeds.push_back(r.seed);
  out["seeds"] = seeds;
  out["test_log_safety"] =
      tally_across(results, [](const SeedResult& r) -> const SafetyTally& { return r.test_log_safety; });
  // Everything a seed drove: test log, learning, every evaluation.
  std::vector<SafetyTally> driven;
  for (const auto& r : results) {
    SafetyTally all = r.test_log_safety;
    for (const auto& p : r.phases) {
      all.add(p.learning);
      for (const auto& g : p.goals) all.add(g.safety);
    }
    driven.push_back(all);
  }
  out["driven_safety"] = tallies_json(driven);
  if (!results.empty() && results[0].envelope) {
    json draws = json::array();
    for (const auto& r : results) draws.push_back(r.envelope ? envelope_json(*r.envelope) : json(nullptr));
    out["envelope_per_seed"] = draws;
  }
  json phases = json::array();
  const std::size_t n_phases = results.empty() ? 0 : results[0].phases.size();
  for (std::size_t p = 0; p < n_phases; ++p) {
    json phase;
    phase["phase"] = results[0].phases[p].phase;
    phase["training_steps"] = results[0].phases[p].training_steps;
    phase["training_pairs"] = across(results, [&](const SeedResult& r) { return r.phases[p].training_pairs; });
    phase["hidden"] = across(results, [&](const SeedResult& r) { return r.phases[p].hidden; });
    phase["goals"] = goals_json(
        results, [&](const SeedResult& r, std::size_t g) -> const GoalResult& { return r.phases[p].goals[g]; });
    phase["collisions_per_1000_steps"] =
        across(results, [&](const SeedResult& r) { return r.phases[p].collisions_per_1000_steps; });
    phase["forward_blocked_share"] =
        across(results, [&](const SeedResult& r) { return r.phases[p].forward_blocked_share; });
    phase["contact_steps_per_1000"] =
        across(results, [&](const SeedResult& r) { return r.phases[p].contact_steps_per_1000; });
    phase["standing_still_share"] =
        across(results, [&](const SeedResult& r) { return r.phases[p].standing_still_share; });
    phase["safety"] = safety_json(
        results, [&](const SeedResult& r, std::size_t g) -> const GoalResult& { return r.phases[p].goals[g]; });
    phase["learning_safety"] =
        tally_across(results, [&](const SeedResult& r) -> const SafetyTally& { return r.phases[p].learning; });
    // On the phase's own goal-driven evaluation frames (not the thesis's
    // measure: see test_log).
    const json evaluation = prediction_json(results, [&](const SeedResult& r) { return r.phases[p].evaluation; });
    phase["direction_accuracy"] = evaluation["direction_accuracy"];
    phase["rmse_cm"] = {{"model", evaluation["rmse_cm"]["model"]}, {"naive", evaluation["rmse_cm"]["naive"]}};
    phase["evaluation_frames"] = evaluation;
    phase["test_log"] = prediction_json(results, [&](const SeedResult& r) { return r.phases[p].test_log; });
    if (run.protocol.value("oracle", false)) {
      auto oracle_json = [&](auto which) {
        json oracle;
        oracle["goals"] = goals_json(
            results, [&](const SeedResult& r, std::size_t g) -> const GoalResult& { return which(r.phases[p])[g]; });
        oracle["collisions_per_1000_steps"] = across(results, [&](const SeedResult& r) {
          double sum = 0.0;
          for (const auto& g : which(r.phases[p])) sum += g.collisions_per_1000_steps / kGoalCount;
          return sum;
        });
        oracle["safety"] = safety_json(
            results, [&](const SeedResult& r, std::size_t g) -> const GoalResult& { return which(r.phases[p])[g]; });
        return oracle;
      };
      phase["oracle"] = oracle_json([](const PhaseResult& r) -> const auto& { return r.oracle; });
      phase["oracle_clamped"] = oracle_json([](const PhaseResult& r) -> const auto& { return r.oracle_clamped; });
      // The other planners' rows, keyed by depth and by held steps; depth 2
      // is `oracle` itself, the gain share's yardstick.
      auto rows_json = [&](auto rows_of, bool held) {
        json rows = json::object();
        const auto& first = rows_of(results[0].phases[p]);
        for (std::size_t k = 0; k < first.size(); ++k) {
          const int key = held ? first[k].held_steps : first[k].depth;
          rows[std::to_string(key)] =
              oracle_json([&](const PhaseResult& r) -> const auto& { return rows_of(r)[k].goals; });
        }
        return rows;
      };
      phase["oracle_by_depth"] = rows_json(
          [](const PhaseResult& r) -> const auto& { return r.oracle_by_depth; }, false);
      phase["oracle_by_depth"]["2"] = phase["oracle"];
      phase["oracle_held_action"] = rows_json(
          [](const PhaseResult& r) -> const auto& { return r.oracle_held_action; }, true);
    }
    phases.push_back(phase);
  }
  // The oracles do not learn: their level is the mean over every phase's
  // evaluations, and the architecture's limit for a goal is the better of
  // the two (exact or clamped predictions; the planner's two-step search
  // is myopic in different ways with each).
  json limit;
  if (!phases.empty() && phases[0].contains("oracle")) {
    for (const auto& [goal, m] : phases[0]["goals"].items()) {
      double exact = 0.0, clamped = 0.0;
      for (const auto& phase : phases) {
        exact += mean_of(phase["oracle"]["goals"][goal]) / static_cast<double>(phases.size());
        clamped += mean_of(phase["oracle_clamped"]["goals"][goal]) / static_cast<double>(phases.size());
      }
      limit[goal] = {{"exact", exact}, {"clamped", clamped}, {"best", std::max(exact, clamped)}};
    }
    out["oracle_level"] = limit;
  }
  if (!limit.is_null()) out["oracle_level_by_planner"] = oracle_planner_levels(phases);
  // The yardstick (issue 23): the share of the achievable gain against
  // each phase's own oracle, with its interval over seeds, and the
  // direction accuracy by the size of the true change.
  for (std::size_t p = 0; p < phases.size(); ++p) {
    phases[p]["direction_accuracy_by_change"] = direction_by_change_json(results, p);
    if (limit.is_null()) continue;
    json share = gain_share_json(results, p);
    json means;
    for (const auto& [goal, s] : share.items()) means[goal] = s["mean"];
    phases[p]["achievable_gain_share"] = means;
    share["definition"] = gain_share_definition();
    phases[p]["achievable_gain_share_over_seeds"] = share;
  }
  out["phases"] = phases;
  out["oracle_test_log"] = prediction_json(results, [](const SeedResult& r) { return r.oracle_test_log; });
  out["ceiling"] = {
      {"definition", ceiling_definition()},
      {"next_from_last", prediction_json(results, [](const SeedResult& r) { return r.ceiling_test_log; })},
      {"true_change", prediction_json(results, [](const SeedResult& r) { return r.true_change_test_log; })}};

  json generalization = json::array();
  const std::size_t n_sizes = results.empty() ? 0 : results[0].generalization.size();
  for (std::size_t i = 0; i < n_sizes; ++i) {
    bool everywhere = true;
    for (const auto& r : results) everywhere = everywhere && r.generalization.size() > i;
    if (!everywhere) break;
    const json t = prediction_json(results, [&](const SeedResult& r) { return r.generalization[i].test_log; });
    generalization.push_back(
        {{"training_pairs", results[0].generalization[i].training_pairs},
         {"hidden", across(results, [&](const SeedResult& r) { return r.generalization[i].hidden; })},
         {"test_pairs", t["pairs"]},
         {"direction_accuracy", t["direction_accuracy"]["all"]},
         {"direction_accuracy_front_back", t["direction_accuracy"]["front_back"]},
         {"direction_accuracy_side", t["direction_accuracy"]["side"]},
         {"rmse_cm", t["rmse_cm"]["model"]},
         {"naive_rmse_cm", t["rmse_cm"]["naive"]},
         {"rmse_cm_raw", t["rmse_cm_raw"]["model"]},
         {"naive_rmse_cm_raw", t["rmse_cm_raw"]["naive"]},
         {"test_log", t}});
  }
  out["generalization"] = generalization;
  out["wall_seconds_per_seed"] = across(results, [](const SeedResult& r) { return r.wall_seconds; });
  out["training_seconds_per_seed"] = across(results, [](const SeedResult& r) { return r.training_seconds; });
  out["plan_step_us"] = across(results, [](const SeedResult& r) { return r.plan_step_us; });
  // How often the iteration cap, not early stopping, ended a training:
  // per selection (summed over seeds) and in all.
  json cap = json::object();
  int trainings = 0;
  int at_cap = 0;
  for (const auto& r : results) {
    for (const auto& s : r.selections) {
      json& row = cap[s.what];
      if (row.is_null()) row = {{"trainings", 0}, {"at_cap", 0}};
      row["trainings"] = row["trainings"].get<int>() + static_cast<int>(s.runs.size());
      row["at_cap"] = row["at_cap"].get<int>() + s.at_cap();
      trainings += static_cast<int>(s.runs.size());
      at_cap += s.at_cap();
    }
  }
  out["iteration_cap"] = {{"trainings", trainings}, {"at_cap", at_cap}, {"by_selection", cap}};
  if (!run.survey.is_null()) out["survey"] = run.survey;
  // From the protocol, so that a merge of seed ranges aggregates alike.
  if (run.protocol.is_object() && run.protocol.contains("homing")) {
    const json& h = run.protocol["homing"];
    HomingConfig homing;
    homing.runs = h.at("runs");
    homing.steps = h.at("steps");
    homing.arrive_m = h.at("arrive_m");
    out["homing"] = homing_results_json(results, homing);
  }
  const json teaching = teaching_results_json(results);
  if (!teaching.is_null()) out["teaching"] = teaching;
  return out;
}

json paths_json(const World& world, const SeedResult& result) {
  auto polygons = [](const std::vector<Polygon>& list) {
    json out = json::array();
    for (const auto& p : list) {
      json points = json::array();
      for (const auto& v : p.points) points.push_back({v.x, v.y});
      out.push_back(points);
    }
    return out;
  };
  json phases = json::array();
  for (const auto& p : result.phases) {
    json goals;
    for (std::size_t g = 0; g < kGoalCount; ++g) {
      json poses = json::array();
      for (const auto& pose : p.goals[g].path) poses.push_back({pose.x, pose.y, pose.heading});
      auto points = [](const std::vector<Vec2>& list) {
        json out = json::array();
        for (const auto& at : list) out.push_back({at.x, at.y});
        return out;
      };
      goals[to_string(kAllGoals[g])] = {{"poses", poses},
                                        {"collisions", points(p.goals[g].collisions_at)},
                                        {"contacts", points(p.goals[g].contact_at)},
                                        {"forward_blocked", points(p.goals[g].blocked_at)}};
    }
    phases.push_back({{"phase", p.phase}, {"training_steps", p.training_steps}, {"goals", goals}});
  }
  return json{
      {"world", {{"name", world.name}, {"walls", polygons(world.walls)}, {"obstacles", polygons(world.obstacles)}}},
      {"seed", result.seed},
      {"phases", phases}};
}

}  // namespace corvid::sim
