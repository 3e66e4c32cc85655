// Homing's part of seed.json, results.json and the printed table.
// Private to the experiment runner.
#pragma once

#include "corvid/sim/experiment.hpp"

#include <nlohmann/json.hpp>
#include <ostream>

namespace corvid::sim {

nlohmann::json homing_seed_json(const SeedHoming& homing);
SeedHoming homing_from(const nlohmann::json& j);
// Over seeds: each phase's share of runs that ended home (Student's t over
// the seeds' shares), the final distances and the steps to arrive pooled
// over every run, for the learned model, the random walk and the oracle;
// and learned minus random walk, paired by seed.
nlohmann::json homing_results_json(const std::vector<SeedResult>& results, const HomingConfig& config);
void print_homing(std::ostream& out, const nlohmann::json& results);

}  // namespace corvid::sim
