// A stall seen from the readings: the tracks were commanded straight one
// way, far enough that the sonars looking along the motion must have seen
// the room move, and no sonar did. A robot backed into a wall that no back
// cone hears (an oblique face, a corner in the blind wedge behind) pushes
// on against it, and the governor's dead reckoning, which moves the
// remembered points and the driven trail by the command, believes it is
// getting somewhere (oblique, nominal seed 7: 988 steps pressed).
//
// The sonars looking along the motion are the front and back pairs: at 15
// degrees off the axis they hear a flat face only within the specular
// acceptance of its normal, so a face they hear lies across the motion,
// and its range changes by at least half the travel (a corner's, by more).
// A parallel wall, which a moving robot hears at a constant range, is
// heard by the side sonars only. So a stall is called when some sonar of
// the front or back pair heard a valid range at both ends of the travel
// and no valid range anywhere moved by a quarter of it. Fixed size, no
// heap, no throw.
#pragma once

#include "corvid/safety.hpp"
#include "corvid/types.hpp"

#include <array>
#include <cstdint>

namespace corvid {

class StallDetector {
 public:
  // The commanded travel a stall is judged over: the difference of two
  // readings has a 1.4 cm spread (the SRF02's 1 cm each), far below a
  // quarter of it.
  static constexpr float kTravel_m = 0.15F;
  // Frames kept: 0.15 m at a third of full speed (4 cm a step); slower
  // creeping is not judged.
  static constexpr int kFrames = 8;
  // After a stall the robot pulls this far away from the face (clear of
  // it by more than the footprint's margin), and the stalled direction
  // stays refused until it has moved so far the other way.
  static constexpr float kPullAway_m = 0.10F;

  void reset() { count_ = 0; }

  struct Stall {
    int direction = 0;      // +1 stalled driving forward, -1 backing, 0 none
    float travel_m = 0.0F;  // the commanded travel judged (signed): motion that did not happen
    float over_s = 0.0F;    // the time it took
  };
  // Takes a frame and the motor state in force since the previous one (over
  // `dt_s`).
  Stall update(const Frame& frame, MotorState commanded, float dt_s, const SafetyParams& params);

 private:
  struct Kept {
    Distances distances_m;
    std::array<bool, kSensorCount> valid;
    float advance_m;  // commanded, from the frame before to this one
    float dt_s;
  };
  // Oldest first.
  std::array<Kept, kFrames> kept_{};
  int count_ = 0;
};

}  // namespace corvid
