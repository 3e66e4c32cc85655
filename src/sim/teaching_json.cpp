#include "teaching_json.hpp"

#include "corvid/metrics.hpp"
#include "results_yardstick.hpp"

#include <iomanip>

namespace corvid::sim {

using nlohmann::json;

json teaching_seed_json(const SeedTeaching& t) {
  json phases = json::array();
  for (const auto& row : t.phases) {
    json goals = json::array();
    for (const auto& g : row) goals.push_back({{"programmed", g.programmed}, {"taught", g.taught}});
    phases.push_back(goals);
  }
  json starts = json::array();
  for (const Pose& p : t.starts) starts.push_back({p.x, p.y, p.heading});
  return {{"examples", t.examples}, {"starts", starts}, {"random_walk", t.random_walk}, {"phases", phases}};
}

SeedTeaching teaching_from(const json& j) {
  SeedTeaching t;
  for (std::size_t g = 0; g < kGoalCount; ++g) {
    t.examples[g] = j.at("examples").at(g);
    const json& s = j.at("starts").at(g);
    t.starts[g] = {s.at(0), s.at(1), s.at(2)};
    t.random_walk[g] = j.at("random_walk").at(g);
  }
  for (const auto& goals : j.at("phases")) {
    std::array<TaughtAgainstProgrammed, kGoalCount> row{};
    for (std::size_t g = 0; g < kGoalCount; ++g) row[g] = {goals.at(g).at("programmed"), goals.at(g).at("taught")};
    t.phases.push_back(row);
  }
  return t;
}

json teaching_results_json(const std::vector<SeedResult>& results) {
  std::vector<const SeedTeaching*> seeds;
  for (const auto& r : results) {
    if (r.teaching) seeds.push_back(&*r.teaching);
  }
  if (seeds.empty()) return nullptr;
  json phases = json::array();
  for (std::size_t p = 0; p < seeds.front()->phases.size(); ++p) {
    json goals = json::array();
    double share_sum = 0.0;
    int shares = 0;
    for (std::size_t g = 0; g < kGoalCount; ++g) {
      std::vector<double> walk, programmed, taught, programmed_gain, taught_gain, target_gain;
      for (const SeedTeaching* t : seeds) {
        const TaughtAgainstProgrammed& run = t->phases.at(p)[g];
        walk.push_back(t->random_walk[g]);
        programmed.push_back(run.programmed);
        taught.push_back(run.taught);
        programmed_gain.push_back(run.programmed - t->random_walk[g]);
        taught_gain.push_back(run.taught - t->random_walk[g]);
        target_gain.push_back(kTaughtGainTarget * programmed_gain.back());
      }
      json row{{"goal", to_string(kAllGoals[g])},
               {"random_walk", aggregate(walk)},
               {"programmed", aggregate(programmed)},
               {"taught", aggregate(taught)},
               {"programmed_gain", aggregate(programmed_gain)},
               {"taught_gain", aggregate(taught_gain)},
               {"taught_minus_programmed", difference_json(taught, programmed)},
               {"taught_gain_minus_target", difference_json(taught_gain, target_gain)}};
      // A share of nothing is no share: the programmed goal must gain.
      const double gained = summarize_seeds(programmed_gain).mean;
      row["gain_share"] = nullptr;
      if (gained > 0.0) {
        const double share = summarize_seeds(taught_gain).mean / gained;
        row["gain_share"] = share;
        share_sum += share;
        ++shares;
      }
      goals.push_back(row);
    }
    phases.push_back({{"phase", p + 1},
                      {"goals", goals},
                      {"mean_gain_share", shares == kGoalCount ? json(share_sum / kGoalCount) : json(nullptr)}});
  }
  std::vector<double> examples;
  for (const SeedTeaching* t : seeds) {
    for (int n : t->examples) examples.push_back(n);
  }
  return {{"seeds", seeds.size()},
          {"examples", aggregate(examples)},
          {"target_share", kTaughtGainTarget},
          {"phases", phases}};
}

void print_teaching(std::ostream& out, const json& r) {
  if (!r.contains("teaching") || r["teaching"].is_null()) return;
  const json& t = r["teaching"];
  out << std::fixed << std::setprecision(3);
  out << "the programmed goals taught by examples (" << t["examples"]["mean"].get<double>()
      << " a goal), scored on the programmed reward; gain over a random walk from the same start:\n";
  out << "phase  goal                   random walk  programmed   taught  gain share  taught gain - "
      << kTaughtGainTarget << " x programmed\n";
  for (const auto& p : t["phases"]) {
    for (const auto& g : p["goals"]) {
      const json& d = g["taught_gain_minus_target"];
      out << std::setw(5) << p["phase"].get<int>() << "  " << std::left << std::setw(22) << g["goal"].get<std::string>()
          << std::right << std::setw(12) << g["random_walk"]["mean"].get<double>() << std::setw(12)
          << g["programmed"]["mean"].get<double>() << std::setw(9) << g["taught"]["mean"].get<double>();
      if (g["gain_share"].is_null()) {
        out << std::setw(12) << "-";
      } else {
        out << std::setw(12) << g["gain_share"].get<double>();
      }
      if (d.contains("error")) {
        out << "  " << d["error"].get<std::string>() << "\n";
      } else {
        out << std::setw(10) << d["mean"].get<double>() << " +- " << d["ci95"].get<double>() << "\n";
      }
    }
  }
  out.unsetf(std::ios::floatfield);
}

}  // namespace corvid::sim
