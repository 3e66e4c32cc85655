// The Tri-Track's body as the safety governor and the simulator both need
// it: the footprint and where the eight sonars sit and look. One place for
// each fact, so the governor's obstacle memory and the simulated robot
// cannot disagree about where an echo came from.
#pragma once

#include "corvid/types.hpp"

#include <array>

namespace corvid {

// The footprint is unverified for the real chassis (hardware reference:
// "~0.30 x 0.30 m is a reasonable default"); the simulated robot is built
// with the same.
// Doubles, as the simulator computes; the governor takes floats of them.
inline constexpr double kBodyLength_m = 0.30;
inline constexpr double kBodyWidth_m = 0.30;
// The SRF02's beam is a cone of roughly 40-55 degrees (datasheet); the
// narrow end, as the simulator models it.
inline constexpr double kSonarCone_deg = 40.0;

// A sonar on the body edge, in the robot frame: x forward, y left, metres;
// its axis in degrees from the forward axis, counter-clockwise.
struct SonarPlacement {
  double x_m;
  double y_m;
  double axis_deg;
};

// The front pair's toe-out, so the two see past each other. Their cones'
// inner edges then cross the centre line 0.86 m ahead of the front face:
// nearer, a thing dead ahead is heard by neither (thesis 7.4, figure 15).
inline constexpr double kFrontToeOut_deg = 15.0;

// Clockwise from front-right (types.hpp's order). Scaled with the body.
constexpr std::array<SonarPlacement, kSensorCount> sonar_placements(double length_m, double width_m) {
  const double fx = length_m / 2.0, sy = width_m / 2.0;
  return {{{fx, -sy / 2.0, -kFrontToeOut_deg},
           {fx / 2.0, -sy, -90.0},
           {-fx / 2.0, -sy, -90.0},
           {-fx, -sy / 2.0, -165.0},
           {-fx, sy / 2.0, 165.0},
           {-fx / 2.0, sy, 90.0},
           {fx / 2.0, sy, 90.0},
           {fx, sy / 2.0, kFrontToeOut_deg}}};
}

inline constexpr std::array<SonarPlacement, kSensorCount> kSonarPlacements =
    sonar_placements(kBodyLength_m, kBodyWidth_m);

}  // namespace corvid
