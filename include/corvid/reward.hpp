// The goals of thesis 5.4.3: rewards computed directly from a sensorimotor
// state, so no reward predictor has to be learned.
#pragma once

#include "corvid/types.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace corvid {

// The three programmed goals, and `taught`: a goal shown by examples
// (taught_goal.hpp), which RewardParams::taught names. kGoalCount and
// kAllGoals are the programmed ones, the thesis's protocol.
enum class Goal : std::uint8_t {
  hold_distance = 0,
  maximize_distances = 1,
  keep_forward_distance = 2,
  taught = 3,
};
inline constexpr int kGoalCount = 3;
inline constexpr std::array<Goal, kGoalCount> kAllGoals{Goal::hold_distance, Goal::maximize_distances,
                                                        Goal::keep_forward_distance};

const char* to_string(Goal goal);
std::optional<Goal> goal_from_string(std::string_view name);

class TaughtGoal;

struct RewardParams {
  float hold_distance_m = 1.0F;     // "hold a distance of 1 metre"
  float forward_distance_m = 0.8F;  // "keep a forward distance of 80 cm"
  // The goal Goal::taught scores against; its owner keeps it alive while
  // these params plan. Without one, every reading scores the same.
  const TaughtGoal* taught = nullptr;
};

// hold distance:          -|min d - 1.0|
// maximize distances:     sum sqrt(d_i)
// keep forward distance:  -|d0 - 0.8| - |d7 - 0.8|
// taught:                 -weighted distance to the nearest example
float reward(Goal goal, const Distances& distances_m, const RewardParams& params);

}  // namespace corvid
