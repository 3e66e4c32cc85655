// Teaching the programmed goals' part of seed.json, results.json and the
// printed table (corvid/sim/teaching.hpp). Private to the experiment runner.
#pragma once

#include "corvid/sim/experiment.hpp"

#include <nlohmann/json.hpp>
#include <ostream>

namespace corvid::sim {

// The share of the programmed goal's gain over the random walk that the
// taught goal should keep (issue 41's target).
inline constexpr double kTaughtGainTarget = 0.8;

nlohmann::json teaching_seed_json(const SeedTeaching& teaching);
SeedTeaching teaching_from(const nlohmann::json& j);
// Over the seeds that taught (null when none did): per phase and goal the
// three scores, both gains over the random walk, the share of the
// programmed gain the taught goal kept (of the means), and paired by seed
// the taught goal's gain minus kTaughtGainTarget times the programmed one
// (above 0 beyond its interval: the target met).
nlohmann::json teaching_results_json(const std::vector<SeedResult>& results);
void print_teaching(std::ostream& out, const nlohmann::json& results);

}  // namespace corvid::sim
