// The five actions of thesis 5.4.2 as the original implementation coded
// them: each adds a delta to the current motor command.
#pragma once

#include "corvid/types.hpp"

#include <array>
#include <cstdint>

namespace corvid {

enum class Action : std::uint8_t { hold = 0, decelerate = 1, accelerate = 2, turn_left = 3, turn_right = 4 };
inline constexpr int kActionCount = 5;
inline constexpr std::array<Action, kActionCount> kAllActions{Action::hold, Action::decelerate, Action::accelerate,
                                                              Action::turn_left, Action::turn_right};

const char* to_string(Action action);

// The real robot's full forward speed (original implementation); the
// simulated robot is built with the same.
inline constexpr float kFullForwardSpeed_mps = 0.4F;
// Its full turn speed on the spot.
inline constexpr float kFullTurnSpeed_rps = 1.0F;

struct ActionParams {
  // Acceleration limits as fractions of full speed per second; the real
  // robot's values (original implementation: simulation used turn 0.5).
  float forward_acceleration = 1.0F;
  float turn_acceleration = 2.0F;
  // One step's worth of acceleration (the sonar update interval).
  float step_s = 0.3F;
};

// The motor state `action` leads to from `current`: the delta, then the
// rules: a speed that would change sign becomes 0 (stop before reversing),
// the robot turns only on the spot (turn forced to 0 while moving forward
// or backward), and both speeds are clamped to [-1, 1].
MotorState apply_action(MotorState current, Action action, const ActionParams& params);

}  // namespace corvid
