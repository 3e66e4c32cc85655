// What the two judges of the ground behind the robot (the driven trail,
// driven_trail.hpp, and the free-space grid, free_space.hpp) share: how
// much of a footprint the dead reckoning may overstate, where across the
// back face backing is judged, and how known ground becomes a speed.
#pragma once

#include "corvid/safety.hpp"

#include <algorithm>

namespace corvid::backing {

// The commanded motion that footprints are moved by leads the tracks' ramp
// by about 2 cm a step while speeding up: a footprint may lie that much
// farther back than the robot really was, so each is taken this much
// shorter at either end.
inline constexpr float kLead_m = 0.03F;
// Backing is judged from this far in from either side, so that a footprint
// a few hundredths of a radian askew from the robot's still carries its
// edges.
inline constexpr float kSideIn_m = 0.02F;

// The backward speed (fraction of full) that keeps the back face on
// `free_m` of ground over the stopping time; 1 when there is none.
inline float keeping_on(float free_m, const SafetyParams& params) {
  const float stopping_m = params.full_speed_mps * params.turn_lookahead_s;
  if (!(stopping_m > 0.0F)) return 1.0F;
  return std::clamp(free_m / stopping_m, 0.0F, 1.0F);
}

}  // namespace corvid::backing
