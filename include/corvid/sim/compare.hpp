// Several learners on the same seeds, world and start poses, in one table
// (`corvid-sim experiment --compare A,B,...`): each goal's reward per
// phase, the share of the achievable gain, the test log's direction
// accuracy and RMSE, collisions, the forward-blocked share, the plan step.
#pragma once

#include "corvid/result.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <utility>
#include <vector>

namespace corvid::sim {

// `runs`: each learner's name and its results.json. The oracle (the same
// for every learner: it does not learn) is taken from the first run that
// has one. Each learner is compared with the first (the baseline) seed by
// seed, as all ran on the same seeds and start poses: `paired` has, per
// phase and goal (and the test log's direction accuracy), the mean of the
// per-seed differences with its Student's t interval and "better",
// "worse" (the interval wholly above / below 0) or "n.s."; `vs_baseline`
// marks phase 4's as +1 / -1 / 0.
nlohmann::json compare_json(const std::vector<std::pair<std::string, nlohmann::json>>& runs);
std::string compare_markdown(const nlohmann::json& comparison);

// Writes OUT/compare.json and OUT/compare.md; gives the table.
Result<std::string> write_comparison(const std::string& out_dir,
                                     const std::vector<std::pair<std::string, nlohmann::json>>& runs);
// Earlier experiments (`corvid-sim compare`), each DIR's results.json named
// by the learner it ran. They must share the world and the seeds, or the
// table would compare different rooms or luck.
Result<std::vector<std::pair<std::string, nlohmann::json>>> read_runs(const std::vector<std::string>& dirs);

}  // namespace corvid::sim
