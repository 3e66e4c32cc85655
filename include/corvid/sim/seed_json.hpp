// One seed's complete result as JSON (seed-N/seed.json): every value that
// results.json aggregates, so that runs over disjoint seed ranges can be
// merged into exactly the result of one run over all of them. Doubles are
// written so that they read back to the same bits.
#pragma once

#include "corvid/result.hpp"
#include "corvid/sim/experiment.hpp"

#include <nlohmann/json.hpp>

namespace corvid::sim {

// The evaluation paths are left out (they are in paths.json).
nlohmann::json seed_json(const SeedResult& result);
Result<SeedResult> seed_from_json(const nlohmann::json& j);
// What the envelope drew for a seed (draw_from_envelope), by name.
nlohmann::json envelope_json(const SimConfig& drawn);
// And back; a record from before the sonar's later settings has them nominal.
SimConfig envelope_from(const nlohmann::json& j);

}  // namespace corvid::sim
