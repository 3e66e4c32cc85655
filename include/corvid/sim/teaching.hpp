// Teaching what was programmed (issue 41): each of the thesis's three
// goals shown by examples instead of programmed. The examples are the
// frames of the seed's test log (uniform exploration, recorded before
// anything is learnt) where the goal's programmed reward is highest, a few
// seconds apart; after every learning phase the robot plans once on the
// programmed reward and once on the taught goal, from the same start, and
// both runs are scored on the programmed reward. Beside them a random
// walk from that start: a goal's gain is its score minus the walk's, and
// the question is what share of the programmed gain teaching keeps.
#pragma once

#include "corvid/experience_log.hpp"
#include "corvid/reward.hpp"
#include "corvid/sim/world.hpp"

#include <array>
#include <vector>

namespace corvid::sim {

// Examples at least this many frames (3 s) apart: the best frames of a log
// come in runs, and sixteen of one moment teach one place.
inline constexpr int kTaughtExampleSpacingFrames = 10;

// One goal's runs after one phase, each the programmed reward's mean over
// the run (the first two steps, with no history to plan from, left out,
// as in the protocol's evaluations).
// The indices of up to `count` frames with the highest programmed reward
// for `goal`, best first, each kTaughtExampleSpacingFrames from the others.
std::vector<std::size_t> best_frames(const std::vector<ExperienceRecord>& frames, Goal goal,
                                     const RewardParams& rewards, int count);

struct TaughtAgainstProgrammed {
  double programmed = 0.0;  // planning on the programmed reward
  double taught = 0.0;      // planning on the taught goal
};

struct SeedTeaching {
  std::array<int, kGoalCount> examples{};        // the examples each taught goal took
  std::array<Pose, kGoalCount> starts{};         // each goal's start, the same after every phase
  std::array<double, kGoalCount> random_walk{};  // the programmed reward's mean of a random walk from it
  std::vector<std::array<TaughtAgainstProgrammed, kGoalCount>> phases;
};

}  // namespace corvid::sim
