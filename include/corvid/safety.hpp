// The safety governor ("damage prevention" in the original implementation,
// "slow down below 0.4 m" in thesis 6.2). It is applied to every candidate
// motor state before the planner scores it and before anything is sent to
// the tracks, so the planner never counts on a motion the robot won't make.
#pragma once

#include "corvid/types.hpp"

namespace corvid {

struct SafetyParams {
  bool enabled = true;
  // Forward speed may not exceed (nearest obstacle ahead - stop margin),
  // metres read as a speed fraction, as the original code did: at 0.30 m the
  // robot may not advance, at 1.30 m it may go full speed.
  float stop_margin_m = 0.30F;
  // Side sensors see things beside the path, not in it: they count as this
  // much farther away.
  float side_offset_m = 0.10F;
  // Thesis 6.2: below this distance the robot creeps at most `slow_speed`.
  float slow_down_m = 0.40F;
  float slow_speed = 0.10F;
  // A sensor that is not ok is treated as an obstacle at this range (the
  // SRF02's minimum), so a silent sonar stops motion towards it.
  float invalid_distance_m = 0.15F;
};

// Nearest obstacle ahead and behind, sides included with their offset and
// invalid sensors counted at `invalid_distance_m`.
struct Clearance {
  float ahead_m;
  float behind_m;
};
Clearance clearance(const Distances& distances_m, const std::array<SensorStatus, kSensorCount>& status,
                    const SafetyParams& params);

MotorState govern(MotorState candidate, const Clearance& clearance, const SafetyParams& params);

inline MotorState govern(MotorState candidate, const Frame& frame, const SafetyParams& params) {
  return govern(candidate, clearance(frame.distances_m, frame.status, params), params);
}

}  // namespace corvid
