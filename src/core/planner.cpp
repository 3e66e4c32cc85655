#include "corvid/planner.hpp"

#include "corvid/encoding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace corvid {

Planner::Planner(const PlannerParams& params) : params_(params) {
  if (params_.depth < 1 || params_.depth > kMaxPlanDepth) {
    throw std::invalid_argument("planner: depth " + std::to_string(params_.depth) + " is outside 1.." +
                                std::to_string(kMaxPlanDepth));
  }
}

Plan Planner::plan(const ForwardModel& model, const Frame& previous, const Frame& last, Goal goal, float epsilon,
                   Rng& rng) const {
  return plan(model, previous, last, clearance(last.distances_m, last.status, params_.safety), goal, epsilon, rng);
}

Plan Planner::plan(const ForwardModel& model, const Frame& previous, const Frame& last, const Clearance& room,
                   Goal goal, float epsilon, Rng& rng) const {
  return plan_engine(detail::ModelEngine{model}, previous, last, room, goal, epsilon, rng);
}

}  // namespace corvid
