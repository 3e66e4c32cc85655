#include "results_yardstick.hpp"

#include "corvid/metrics.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

namespace corvid::sim {

using nlohmann::json;

const char* ceiling_definition() {
  return "next_from_last: the noise-free next reading from the noisy last one (truth[next] - noisy[last]), "
         "an output of 0 counting half; the best guess of the noisy change the model is scored on when the "
         "noise is zero-mean and independent, so no predictor does better on average. true_change: both "
         "noise-free readings (truth[next] - truth[last]), 0 counting half; below next_from_last, as it ignores "
         "the noise already in the last reading. oracle_test_log is next_from_last's outputs with a 0 scoring "
         "nothing (the thesis's rule): not a ceiling";
}

const char* change_bins_definition() {
  return "each reading's true change |truth[next] - truth[last]|: below 1 cm, 1 to 3 cm, above 3 cm (truths are "
         "whole cm: 0, 1-3, 4 and more); share of the test log's readings in the bin; model: the phase's model, "
         "naive: no change (0, counting half: chance), oracle: the ceiling's next_from_last";
}

const char* gain_share_definition() {
  return "mean: (learned - untrained) / (limit - untrained) from the means over seeds, untrained being phase 1, "
         "the limit this phase's oracle (same start poses), exact or clamped by the better mean; ci95: "
         "t(0.975, n - 1) sd(z) / sqrt(n) / (limit - untrained) with z = (learned - untrained) - mean x "
         "(limit - untrained) per seed (a ratio of means' interval); per_seed: each seed's own ratio";
}

json direction_by_change_json(const std::vector<SeedResult>& results, std::size_t phase) {
  json out{{"definition", change_bins_definition()}};
  for (std::size_t b = 0; b < kChangeBins; ++b) {
    std::vector<double> share, model, naive, oracle;
    for (const auto& r : results) {
      const DirectionByChange& m = r.phases[phase].test_log_by_change;
      Eigen::Index total = 0;
      for (Eigen::Index n : m.outputs) total += n;
      share.push_back(total == 0 ? 0.0 : static_cast<double>(m.outputs[b]) / static_cast<double>(total));
      model.push_back(m.accuracy[b]);
      naive.push_back(r.naive_by_change.accuracy[b]);
      oracle.push_back(r.ceiling_by_change.accuracy[b]);
    }
    out[kChangeBinNames[b]] = {{"share", aggregate(share)},
                               {"model", aggregate(model)},
                               {"naive", aggregate(naive)},
                               {"oracle", aggregate(oracle)}};
  }
  return out;
}

json gain_share_json(const std::vector<SeedResult>& results, std::size_t phase) {
  json out;
  const auto n = static_cast<double>(results.size());
  for (std::size_t g = 0; g < kGoalCount; ++g) {
    std::vector<double> gain, room, exact, clamped;
    for (const auto& r : results) {
      exact.push_back(r.phases[phase].oracle[g].reward.mean);
      clamped.push_back(r.phases[phase].oracle_clamped[g].reward.mean);
    }
    const double exact_mean = summarize_seeds(exact).mean, clamped_mean = summarize_seeds(clamped).mean;
    const bool use_exact = exact_mean >= clamped_mean;
    json per_seed = json::array();
    for (std::size_t s = 0; s < results.size(); ++s) {
      const double untrained = results[s].phases[0].goals[g].reward.mean;
      gain.push_back(results[s].phases[phase].goals[g].reward.mean - untrained);
      room.push_back((use_exact ? exact[s] : clamped[s]) - untrained);
      per_seed.push_back(room.back() > 1e-9 ? json(gain.back() / room.back()) : json(nullptr));
    }
    const double mean_gain = summarize_seeds(gain).mean, mean_room = summarize_seeds(room).mean;
    json share{{"limit", use_exact ? "exact" : "clamped"},
               {"limit_level", use_exact ? exact_mean : clamped_mean},
               {"n", results.size()},
               {"per_seed", per_seed}};
    if (results.empty() || mean_room <= 1e-9) {
      share["mean"] = nullptr;
      share["ci95"] = nullptr;
    } else {
      const double ratio = mean_gain / mean_room;
      // The ratio's linearisation: its spread is that of the gain left
      // after the share of each seed's room is taken off.
      std::vector<double> z;
      for (std::size_t s = 0; s < gain.size(); ++s) z.push_back(gain[s] - ratio * room[s]);
      share["mean"] = ratio;
      share["ci95"] = n < 2 ? 0.0 : summarize_seeds(z).ci95 / mean_room;
    }
    out[to_string(kAllGoals[g])] = share;
  }
  return out;
}

void print_yardstick(std::ostream& out, const json& r) {
  if (r["phases"].empty()) return;
  const json& last = r["phases"].back();
  auto pct = [](const json& figure) {
    std::ostringstream s;
    s << std::fixed << std::setprecision(1) << 100.0 * figure["mean"].get<double>();
    return s.str();
  };
  if (last.contains("achievable_gain_share_over_seeds")) {
    out << "last phase's share of the achievable gain (mean +- 95 %):";
    for (Goal g : kAllGoals) {
      const json& s = last["achievable_gain_share_over_seeds"][to_string(g)];
      out << "  " << to_string(g) << " ";
      if (s["mean"].is_null()) {
        out << "-";
      } else {
        out << std::fixed << std::setprecision(2) << s["mean"].get<double>() << " +- " << s["ci95"].get<double>();
      }
    }
    out << "\n";
  }
  if (r.contains("ceiling")) {
    out << "direction ceiling on the test log: " << pct(r["ceiling"]["next_from_last"]["direction_accuracy"]["all"])
        << " % (noise-free next reading from the noisy last, 0 half right); both noise-free readings "
        << pct(r["ceiling"]["true_change"]["direction_accuracy"]["all"]) << " %\n";
  }
  if (last.contains("direction_accuracy_by_change")) {
    const json& b = last["direction_accuracy_by_change"];
    out << "last phase's direction % by true change (share of readings: model / naive / ceiling):";
    for (const char* bin : kChangeBinNames) {
      const json& x = b[bin];
      const json& model = x["model"]["mean"];
      if (!model.is_number() || !std::isfinite(model.get<double>())) continue;  // an empty bin
      out << "  " << bin << " (" << pct(x["share"]) << " %): " << pct(x["model"]) << " / " << pct(x["naive"]) << " / "
          << pct(x["oracle"]);
    }
    out << "\n";
  }
}

}  // namespace corvid::sim
