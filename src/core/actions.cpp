#include "corvid/actions.hpp"

#include <algorithm>

namespace corvid {
namespace {

float step_towards(float current, float delta) {
  const float next = current + delta;
  // Crossing zero stops first: the tracks never reverse within one step.
  if ((current > 0.0F && next < 0.0F) || (current < 0.0F && next > 0.0F)) {
    return 0.0F;
  }
  return std::clamp(next, -1.0F, 1.0F);
}

}  // namespace

const char* to_string(Action action) {
  switch (action) {
    case Action::hold: return "hold";
    case Action::decelerate: return "decelerate";
    case Action::accelerate: return "accelerate";
    case Action::turn_left: return "turn_left";
    case Action::turn_right: return "turn_right";
  }
  return "unknown";
}

MotorState apply_action(MotorState current, Action action, const ActionParams& params) {
  const float forward_delta = params.step_s * params.forward_acceleration;
  const float turn_delta = params.step_s * params.turn_acceleration;
  MotorState next = current;
  switch (action) {
    case Action::hold: break;
    case Action::decelerate: next.forward = step_towards(current.forward, -forward_delta); break;
    case Action::accelerate: next.forward = step_towards(current.forward, forward_delta); break;
    case Action::turn_left: next.turn = step_towards(current.turn, -turn_delta); break;
    case Action::turn_right: next.turn = step_towards(current.turn, turn_delta); break;
  }
  next.forward = std::clamp(next.forward, -1.0F, 1.0F);
  next.turn = std::clamp(next.turn, -1.0F, 1.0F);
  if (next.forward != 0.0F) {
    next.turn = 0.0F;
  }
  return next;
}

}  // namespace corvid
