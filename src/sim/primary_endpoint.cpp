#include "primary_endpoint.hpp"

#include "corvid/reward.hpp"
#include "corvid/statistics.hpp"

#include <array>
#include <optional>
#include <vector>

namespace corvid::sim {

using nlohmann::json;

namespace {

struct EndpointSeeds {
  std::array<std::vector<double>, kGoalCount> gain, room;
};

std::vector<double> per_seed(const json& figure) {
  if (!figure.is_object() || !figure.contains("per_seed")) return {};
  return figure["per_seed"].get<std::vector<double>>();
}

std::optional<EndpointSeeds> endpoint_seeds(const json& run, const json& limit_run) {
  const json& phases = run["phases"];
  const json& limit_phase = limit_run["phases"].back();
  if (!limit_phase.contains("oracle") || !limit_phase.contains("oracle_clamped")) return std::nullopt;
  EndpointSeeds e;
  for (std::size_t g = 0; g < kGoalCount; ++g) {
    const std::string goal = to_string(kAllGoals[g]);
    const auto untrained = per_seed(phases.front()["goals"][goal]);
    const auto learned = per_seed(phases.back()["goals"][goal]);
    const json& exact = limit_phase["oracle"]["goals"][goal];
    const json& clamped = limit_phase["oracle_clamped"]["goals"][goal];
    const auto limit = per_seed(exact.value("mean", 0.0) >= clamped.value("mean", 0.0) ? exact : clamped);
    if (untrained.empty() || untrained.size() != learned.size() || limit.size() != learned.size()) {
      return std::nullopt;
    }
    for (std::size_t s = 0; s < learned.size(); ++s) {
      e.gain[g].push_back(learned[s] - untrained[s]);
      e.room[g].push_back(limit[s] - untrained[s]);
    }
  }
  return e;
}

// NaN when a goal's resampled room is nothing: no share of no gain.
double endpoint(const EndpointSeeds& e, const std::vector<std::size_t>& pick) {
  double sum = 0.0;
  for (std::size_t g = 0; g < kGoalCount; ++g) {
    double gain = 0.0, room = 0.0;
    for (std::size_t s : pick) {
      gain += e.gain[g][s];
      room += e.room[g][s];
    }
    if (room <= 1e-9) return std::nan("");
    sum += gain / room;
  }
  return sum / kGoalCount;
}

std::vector<std::size_t> all_seeds(std::size_t n) {
  std::vector<std::size_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = i;
  return v;
}

}  // namespace

json primary_json(const json& run, const json& limit_run) {
  const auto e = endpoint_seeds(run, limit_run);
  if (!e) return nullptr;
  const std::size_t n = e->gain[0].size();
  const double mean = endpoint(*e, all_seeds(n));
  if (!std::isfinite(mean)) return nullptr;
  const auto [low, high] =
      bootstrap_interval(n, [&](const std::vector<std::size_t>& pick) { return endpoint(*e, pick); });
  return {{"mean", mean}, {"low", low}, {"high", high}, {"n", n}};
}

json primary_paired_json(const json& option, const json& baseline) {
  const auto a = endpoint_seeds(option, baseline), b = endpoint_seeds(baseline, baseline);
  if (!a || !b || a->gain[0].size() != b->gain[0].size()) return nullptr;
  const std::size_t n = a->gain[0].size();
  const auto difference = [&](const std::vector<std::size_t>& pick) { return endpoint(*a, pick) - endpoint(*b, pick); };
  const double mean = difference(all_seeds(n));
  if (!std::isfinite(mean)) return nullptr;
  const auto [low, high] = bootstrap_interval(n, difference);
  const char* verdict = low > 0.0 ? "better" : (high < 0.0 ? "worse" : "n.s.");
  return {{"mean", mean},
          {"low", low},
          {"high", high},
          {"n", n},
          {"verdict", verdict},
          {"margin", kNonInferiorityMargin},
          {"non_inferior", low > -kNonInferiorityMargin}};
}

}  // namespace corvid::sim
