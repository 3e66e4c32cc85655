// Where the footprint has been: the ground the robot itself drove over.
// The back sonars sit toed out 15 degrees at the back face, so right
// behind its middle lies a blind wedge reaching 0.86 m out, and a box
// corner pointing at the robot may echo to neither cone (its faces are
// more than specular_deg from both axes, Fig. 11; only the corner's own
// weak echo, heard near if at all, is left). No reading and no memory can
// say that ground is free; having been there can. So the governor lets the
// robot back only as fast as keeps its back face, for `turn_lookahead_s`,
// on ground its footprint covered within `back_over_trail_s`. Driving
// forward needs no such rule: the front cones see what is ahead before the
// robot gets there, and the obstacle memory keeps it once it goes blind.
//
// The same ground is the way out of a deadlock (escape_trail_s): having
// been there is evidence of free space that no reading gives, so backing
// over it stays allowed when the side sonars or the memory forbid it. The
// evidence is the commanded motion's: tracks that stalled while commanded
// forward leave a trail longer than the ground driven, which is why an
// escape backs a short way (control_step.hpp) and the back pair's own
// readings still limit it.
//
// Poses are kept in the robot's frame and moved by the commanded motion,
// as the obstacle memory's points are. Fixed size, no heap, no throw.
#pragma once

#include "corvid/safety.hpp"
#include "corvid/types.hpp"

#include <array>

namespace corvid {

class DrivenTrail {
 public:
  // A pose each 0.05 m or more (each step at more than 0.42 of full
  // speed), each 0.15 rad of a turn on the spot (42 for a full turn):
  // 6.4 m of path at least, the most the dead reckoning is trusted over.
  static constexpr int kCapacity = 128;

  void reset() { count_ = 0; }

  // Moves and ages the kept poses by `commanded` over `dt_s`, forgets those
  // older than both back_over_trail_s and escape_trail_s, and keeps the
  // pose the robot had before this motion if it lies far enough from the
  // newest kept one.
  void update(MotorState commanded, float dt_s, const SafetyParams& params);

  // How far (metres) the back face may move straight back and stay on
  // ground some footprint kept within `within_s` covered; 0 when there is
  // none.
  float behind_free_m(float within_s = 1e9F) const;

  // The largest backward speed (fraction of full) allowed by the ground of
  // the last back_over_trail_s over `turn_lookahead_s`: 1 when the rule is
  // off.
  float back_limit(const SafetyParams& params) const;
  // The same over the ground of the last escape_trail_s: 0 when the escape
  // is off.
  float escape_limit(const SafetyParams& params) const;

  // Takes back `advance_m` of commanded motion that did not happen (a
  // stall) from the poses at least `older_s` old: the ground it claimed
  // behind was never driven.
  void undo(float advance_m, float older_s);

  int size() const { return count_; }

 private:
  // How long a pose is kept: the longer of the two rules'.
  static float kept_s(const SafetyParams& params);

  struct Pose {
    float x_m, y_m, cos_h, sin_h, age_s;
  };
  // Oldest first; a full trail drops its oldest pose.
  std::array<Pose, kCapacity> poses_{};
  int count_ = 0;
};

}  // namespace corvid
