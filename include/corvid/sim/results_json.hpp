// What corvid-sim writes: results.json (every figure per seed and over
// seeds), summary.csv, the table it prints, each seed's paths.json, and the
// survey.
#pragma once

#include "corvid/sim/experiment.hpp"
#include "corvid/sim/survey.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace corvid::sim {

// What a run was: everything two shards must agree on to be merged.
struct RunDescription {
  std::string world;        // its name
  nlohmann::json protocol;  // protocol_json()
  nlohmann::json survey;    // survey_json() of the world, or null
};
nlohmann::json protocol_json(const ExperimentConfig& config, const std::string& name);
// What a learner is, by its settings (its "name" is how it was asked for).
nlohmann::json learner_json(const LearnerConfig& learner);
// The version of corvid that wrote a result.
const char* corvid_version();

// Aggregates over the seeds, which must be in seed order.
nlohmann::json results_json(const RunDescription& run, const std::vector<SeedResult>& results);
std::string csv_summary(const nlohmann::json& results);
void print_table(std::ostream& out, const nlohmann::json& results);

// One seed's evaluation paths with the room, for scripts/plot-experiment.
nlohmann::json paths_json(const World& world, const SeedResult& result);

nlohmann::json survey_json(const std::string& world, const SurveyResult& survey);
void print_survey(std::ostream& out, const std::string& world, const SurveyResult& survey);

}  // namespace corvid::sim
