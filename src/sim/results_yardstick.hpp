// results.json's yardstick (issue 23), apart from results_json.cpp: the
// direction accuracy by the size of the true change, and the share of the
// achievable gain with its interval over seeds.
#pragma once

#include "corvid/sim/experiment.hpp"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <ostream>
#include <vector>

namespace corvid::sim {

// Over seeds: mean, Student's t half-width, sd, n and the per-seed values
// (results.json's one shape for a figure over seeds).
nlohmann::json aggregate(const std::vector<double>& values);

// Option minus baseline, paired by seed: mean, Student's t half-width and
// n, or {"error"} when the seeds do not pair.
nlohmann::json difference_json(const std::vector<double>& option, const std::vector<double>& baseline);

// What the ceiling figures and the change bins are, for results.json.
const char* ceiling_definition();
const char* change_bins_definition();

// Phase `phase`'s direction accuracy by true change: per bin, its share of
// the test log's readings and the model's, "no change"'s and the ceiling's
// accuracy, each over seeds.
nlohmann::json direction_by_change_json(const std::vector<SeedResult>& results, std::size_t phase);

// Per goal, (learned - untrained) / (limit - untrained) from the means over
// seeds, the limit being the phase's own oracle evaluations (the same start
// poses as the learned model's), exact or clamped, whichever has the better
// mean there; with a 95 % interval over seeds (see the definition).
nlohmann::json gain_share_json(const std::vector<SeedResult>& results, std::size_t phase);
const char* gain_share_definition();

// The table's lines for them: the last phase's gain shares with their
// intervals, the ceilings, and the last phase's accuracy by true change.
void print_yardstick(std::ostream& out, const nlohmann::json& results);

}  // namespace corvid::sim
