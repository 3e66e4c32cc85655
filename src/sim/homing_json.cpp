#include "homing_json.hpp"

#include "corvid/metrics.hpp"
#include "corvid/sim/survey.hpp"
#include "results_yardstick.hpp"

#include <iomanip>

namespace corvid::sim {

using nlohmann::json;

namespace {

json pose_json(const Pose& p) {
  return json::array({p.x, p.y, p.heading});
}

Pose pose_from(const json& j) {
  return {j.at(0), j.at(1), j.at(2)};
}

json outcome_json(const HomingOutcome& o) {
  json runs = json::array();
  for (const auto& r : o.runs) {
    runs.push_back({{"start", pose_json(r.start)},
                    {"final_m", r.final_m},
                    {"nearest_m", r.nearest_m},
                    {"arrived_step", r.arrived_step},
                    {"collisions", r.collisions}});
  }
  return runs;
}

HomingOutcome outcome_from(const json& j) {
  HomingOutcome o;
  for (const auto& r : j) {
    o.runs.push_back(
        {pose_from(r.at("start")), r.at("final_m"), r.at("nearest_m"), r.at("arrived_step"), r.at("collisions")});
  }
  return o;
}

// One learner's (or baseline's) outcomes, a seed each.
json summary_json(const std::vector<const HomingOutcome*>& seeds, const HomingConfig& config) {
  std::vector<double> shares, finals, arrivals;
  std::uint64_t collisions = 0;
  for (const HomingOutcome* o : seeds) {
    shares.push_back(o->ended_home_share(config.arrive_m));
    for (const auto& r : o->runs) {
      finals.push_back(r.final_m);
      if (r.arrived_step >= 0) arrivals.push_back(r.arrived_step);
      collisions += r.collisions;
    }
  }
  const Distribution final_m = distribution(finals), steps = distribution(arrivals);
  return {{"ended_home_share", aggregate(shares)},
          {"final_m", {{"p10", final_m.p10}, {"median", final_m.p50}, {"p90", final_m.p90}}},
          {"arrived_share", finals.empty() ? 0.0 : static_cast<double>(arrivals.size()) / finals.size()},
          {"steps_to_arrive", {{"median", steps.p50}, {"p90", steps.p90}}},
          {"runs", finals.size()},
          {"collisions", collisions}};
}

}  // namespace

json homing_seed_json(const SeedHoming& h) {
  json phases = json::array();
  for (const auto& p : h.phases) phases.push_back(outcome_json(p));
  return {{"home", pose_json(h.home)},
          {"examples", h.examples},
          {"phases", phases},
          {"random_walk", outcome_json(h.random_walk)},
          {"oracle", outcome_json(h.oracle)}};
}

SeedHoming homing_from(const json& j) {
  SeedHoming h;
  h.home = pose_from(j.at("home"));
  h.examples = j.at("examples");
  for (const auto& p : j.at("phases")) h.phases.push_back(outcome_from(p));
  h.random_walk = outcome_from(j.at("random_walk"));
  h.oracle = outcome_from(j.at("oracle"));
  return h;
}

json homing_results_json(const std::vector<SeedResult>& results, const HomingConfig& config) {
  std::vector<const SeedHoming*> seeds;
  for (const auto& r : results) {
    if (r.homing) seeds.push_back(&*r.homing);
  }
  if (seeds.empty()) return nullptr;
  auto of = [&](auto&& pick) {
    std::vector<const HomingOutcome*> out;
    for (const SeedHoming* h : seeds) out.push_back(&pick(*h));
    return out;
  };
  auto shares = [&](const std::vector<const HomingOutcome*>& outcomes) {
    std::vector<double> v;
    for (const HomingOutcome* o : outcomes) v.push_back(o->ended_home_share(config.arrive_m));
    return v;
  };
  const auto walk = of([](const SeedHoming& h) -> const HomingOutcome& { return h.random_walk; });
  json phases = json::array();
  for (std::size_t p = 0; p < seeds.front()->phases.size(); ++p) {
    const auto learned = of([&](const SeedHoming& h) -> const HomingOutcome& { return h.phases.at(p); });
    json row = summary_json(learned, config);
    row["phase"] = p + 1;
    row["minus_random_walk"] = difference_json(shares(learned), shares(walk));
    phases.push_back(row);
  }
  std::vector<double> examples;
  for (const SeedHoming* h : seeds) examples.push_back(h->examples);
  json out{{"runs_per_seed", config.runs},    {"steps", config.steps}, {"arrive_m", config.arrive_m},
           {"examples", aggregate(examples)}, {"phases", phases},      {"random_walk", summary_json(walk, config)}};
  if (!seeds.front()->oracle.runs.empty()) {
    out["oracle"] = summary_json(of([](const SeedHoming& h) -> const HomingOutcome& { return h.oracle; }), config);
  }
  return out;
}

void print_homing(std::ostream& out, const json& r) {
  if (!r.contains("homing") || r["homing"].is_null()) return;
  const json& h = r["homing"];
  out << std::fixed << std::setprecision(2);
  out << "homing to a taught place (" << h["runs_per_seed"].get<int>() << " starts a seed, " << h["steps"].get<int>()
      << " steps, home within " << h["arrive_m"].get<double>() << " m):\n";
  out << "              ended home        final m (p10/median/p90)  steps to arrive (median)  collisions\n";
  auto line = [&](const std::string& what, const json& s) {
    const json& share = s["ended_home_share"];
    out << std::left << std::setw(14) << what << std::right << std::setw(5) << 100.0 * share["mean"].get<double>()
        << " % +- " << std::setw(5) << 100.0 * share["ci95"].get<double>() << "  " << std::setw(6)
        << s["final_m"]["p10"].get<double>() << " /" << std::setw(5) << s["final_m"]["median"].get<double>() << " /"
        << std::setw(5) << s["final_m"]["p90"].get<double>() << std::setw(22)
        << s["steps_to_arrive"]["median"].get<double>() << std::setw(16) << s["collisions"].get<std::uint64_t>()
        << "\n";
  };
  for (const auto& p : h["phases"]) line("phase " + std::to_string(p["phase"].get<int>()), p);
  line("random walk", h["random_walk"]);
  if (h.contains("oracle")) line("oracle", h["oracle"]);
  out.unsetf(std::ios::floatfield);
}

}  // namespace corvid::sim
