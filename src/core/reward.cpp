#include "corvid/reward.hpp"

#include "corvid/taught_goal.hpp"

#include <cmath>

namespace corvid {

const char* to_string(Goal goal) {
  switch (goal) {
    case Goal::hold_distance: return "hold_distance";
    case Goal::maximize_distances: return "maximize_distances";
    case Goal::keep_forward_distance: return "keep_forward_distance";
    case Goal::taught: return "taught";
  }
  return "unknown";
}

std::optional<Goal> goal_from_string(std::string_view name) {
  for (Goal goal : kAllGoals) {
    if (name == to_string(goal)) {
      return goal;
    }
  }
  return std::nullopt;
}

float reward(Goal goal, const Distances& d, const RewardParams& params) {
  switch (goal) {
    case Goal::hold_distance: return -std::fabs(d.minCoeff() - params.hold_distance_m);
    case Goal::maximize_distances: return d.cwiseMax(0.0F).cwiseSqrt().sum();
    case Goal::keep_forward_distance:
      return -std::fabs(d(kFrontRight) - params.forward_distance_m) -
             std::fabs(d(kFrontLeft) - params.forward_distance_m);
    case Goal::taught: return params.taught != nullptr ? params.taught->reward(d) : 0.0F;
  }
  return 0.0F;
}

}  // namespace corvid
