// A comparison's pre-declared primary endpoint (issue 38): the mean over
// the three goals of the share of the achievable gain a learner reaches in
// the last phase, (learned - untrained) / (limit - untrained) as a ratio
// of means over seeds per goal, untrained being phase 1 and the limit the
// oracle of the run that has it (the baseline's: --compare evaluates the
// oracles with the first learner only), exact or clamped by the better
// mean. Its interval, and a learner's paired difference from the
// baseline, are bootstrapped over seeds, the same resampled seeds for
// both. Private to the comparison.
#pragma once

#include <nlohmann/json.hpp>

namespace corvid::sim {

// "Not worse" is non-inferiority: the paired difference's lower bound above
// minus this many of the achievable gain (5 points of the share).
inline constexpr double kNonInferiorityMargin = 0.05;

// {"mean", "low", "high", "n"}: the run's endpoint and its bootstrap 95 %
// interval; null when a run lacks per-seed rewards or `limit_run` an oracle.
nlohmann::json primary_json(const nlohmann::json& run, const nlohmann::json& limit_run);
// The option's endpoint minus the baseline's, paired by seed, both against
// the baseline's oracle: its mean, bootstrap interval, verdict (better /
// worse / n.s.) and whether it is non-inferior by kNonInferiorityMargin;
// null as above.
nlohmann::json primary_paired_json(const nlohmann::json& option, const nlohmann::json& baseline);

}  // namespace corvid::sim
