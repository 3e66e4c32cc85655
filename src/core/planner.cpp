#include "corvid/planner.hpp"

#include "corvid/encoding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace corvid {

const char* planner_params_error(const PlannerParams& params) {
  static_assert(kMaxPlanDepth == 4, "the message below names the bound");
  if (params.depth < 1 || params.depth > kMaxPlanDepth) return "the depth is outside 1..4";
  for (float w : params.level_weights) {
    if (!std::isfinite(w) || w < 0.0F) return "the level weights must be finite and >= 0";
  }
  if (!std::isfinite(params.spread_penalty) || params.spread_penalty < 0.0F) {
    return "the spread penalty must be finite and >= 0";
  }
  return nullptr;
}

Planner::Planner(const PlannerParams& params) : params_(params) {
  if (const char* why = planner_params_error(params_)) {
    throw std::invalid_argument(std::string("planner: ") + why + " (depth " + std::to_string(params_.depth) + ")");
  }
}

Plan Planner::plan(const ForwardModel& model, const Frame& previous, const Frame& last, Goal goal, float epsilon,
                   Rng& rng) const {
  return plan(model, previous, last, clearance(last.distances_m, last.status, params_.safety), goal, epsilon, rng);
}

Plan Planner::plan(const ForwardModel& model, const Frame& previous, const Frame& last, const Clearance& room,
                   Goal goal, float epsilon, Rng& rng) const {
  return plan(model, History{previous, previous, last}, room, goal, epsilon, rng);
}

Plan Planner::plan(const ForwardEnsemble& ensemble, const Frame& previous, const Frame& last, const Clearance& room,
                   Goal goal, float epsilon, Rng& rng) const {
  return plan(ensemble, History{previous, previous, last}, room, goal, epsilon, rng);
}

Plan Planner::plan(const ForwardModel& model, const History& history, const Clearance& room, Goal goal, float epsilon,
                   Rng& rng) const {
  // The hidden size is dispatched here, once per step, not once per pass.
  return with_fixed(model, [&](const auto& fixed) {
    return plan_engine(detail::ModelEngine<std::decay_t<decltype(fixed)>>{fixed}, history, room, goal, epsilon, rng);
  });
}

Plan Planner::plan(const ForwardEnsemble& ensemble, const History& history, const Clearance& room, Goal goal,
                   float epsilon, Rng& rng) const {
  // One member is the thesis's model: the cheaper engine, the same plan.
  if (ensemble.size() == 1) return plan(ensemble.member(0), history, room, goal, epsilon, rng);
  return with_fixed(ensemble.member(0), [&](const auto& fixed) {
    return plan_engine(detail::EnsembleEngine<std::decay_t<decltype(fixed)>::kHidden>{ensemble}, history, room, goal,
                       epsilon, rng);
  });
}

}  // namespace corvid
