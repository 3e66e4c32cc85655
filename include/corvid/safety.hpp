// The safety governor ("damage prevention" in the original implementation,
// "slow down below 0.4 m" in thesis 6.2). It is applied to every candidate
// motor state before the planner scores it and before anything is sent to
// the tracks, so the planner never counts on a motion the robot won't make.
#pragma once

#include "corvid/actions.hpp"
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
  // A sensor that failed (bus error, stale, failed, stuck) is treated as an
  // obstacle at this range (the SRF02's minimum), so a dead sonar stops
  // motion towards it.
  float invalid_distance_m = 0.15F;
  // A sonar that hears no echo may be facing open space or a flat surface
  // at a glancing angle that reflects the sound away (thesis 6.2). Neither
  // "obstacle at minimum range" (the robot would never drive into open
  // space) nor "far" (it would drive into the glancing wall) is right: the
  // last valid reading is held, moved by the robot's own commanded motion,
  // for this long, and only then does the silence count as far.
  float no_echo_hold_s = 1.5F;
  // Full forward speed, to move held readings by the commanded motion: the
  // real robot's (original implementation), which the simulator shares.
  float full_speed_mps = kFullForwardSpeed_mps;
  // Its full turn speed, to turn remembered points with the commanded turn.
  float full_turn_rps = kFullTurnSpeed_rps;
  // The obstacle memory (obstacle_memory.hpp): every echo leaves points on
  // its cone's arc, kept in the robot's frame for this long (or until a
  // sonar hears past them), so that what went into a blind spot between
  // two cones, or beside a front corner, still counts. Long enough for the
  // governed approach to an obstacle that went blind to end in a stop
  // (about 6 s from 0.86 m, where the front cones stop covering the
  // centre line); ArduPilot's object database keeps its points 10 s too.
  // A point beside the body that no cone covers is kept past it.
  float memory_timeout_s = 10.0F;
  // How many points it keeps at most (the farthest gives way). 0 turns the
  // memory off: the governor sees this frame's readings only.
  int memory_points = 128;
  // A remembered point this far beside the footprint's path still limits
  // forward and backward speed (the path is the body's width plus this on
  // each side).
  float memory_side_margin_m = 0.05F;
  // Turning on the spot stops this far (arc length) short of a remembered
  // point inside the circle the footprint sweeps.
  float memory_turn_margin_m = 0.03F;
  // The dead reckoning moves remembered points by the commanded motion,
  // which the tracks follow only roughly (their ramp, slip, a dead zone):
  // a point stands for somewhere within this share of the motion since it
  // was placed (the distance driven plus the arc its distance turned
  // through). A sonar clears it only once its cone holds all of that, so
  // that a leg the dead reckoning has slid into a cone is not cleared by
  // a reading that passes beside it. 0: a point is where it was moved to.
  // 0.1 by default: with back_evidence_s 30 and the ground aged by motion,
  // collisions over the nine shipped worlds fell from 42 to 21 (10 seeds,
  // no goal's phase-4 reward worse beyond its interval) and in the
  // simulator's envelope from 487 to 287 (20 seeds; bench/README.md,
  // "Evidence of free space behind").
  float memory_drift_share = 0.1F;
  // Some SRF02 units answer an echo inside their minimum range with 17-18 cm
  // and no below-minimum sign (worlds/README.md): a valid reading nearer
  // than this is taken for a below-minimum one (the thing may be as near as
  // the body's edge) and clears nothing it looks past. In the simulator's
  // envelope, a reading placed at its range let a turn on the spot swing
  // into what it stood for. 0 takes every valid reading at its range.
  float inside_minimum_answer_m = 0.19F;
  // A turn on the spot may not bring the footprint nearer than the margin
  // within this long at the governed speed: the rest of this step's frame
  // under the last command (0.14 s), the step the new one holds (0.3 s),
  // and the tracks' ramp down from a full turn (0.5 s at 2 /s, taken at
  // half speed). At 0.3 s a full turn ran 0.39 rad past its limit: the
  // corners swung into legs they had been kept clear of.
  float turn_lookahead_s = 0.7F;
  // Backing is allowed only over ground the footprint covered within this
  // long (driven_trail.hpp), as fast as keeps the back face on it for
  // turn_lookahead_s: the back cones leave a blind wedge behind the
  // body's middle, and a corner pointing at the robot echoes to neither.
  // 0, the default, turns the rule off: over 10 seeds it took cluttered's
  // last backing collisions away, but (at 60 s) stood the robot still for
  // 7-18 points more of its steps, and in corridor held distance worse
  // (bench/README.md, "Backing over the driven trail").
  float back_over_trail_s = 0.0F;
  // Backing is allowed only over ground with evidence of free space within
  // this long (free_space.hpp): cells a sonar measured free or the
  // footprint covered; unknown counts as occupied. 0: off. On by default
  // with the drift rule (above).
  float back_evidence_s = 30.0F;
  // The way out of a deadlock (a body-side echo inside the minimum bounds
  // both ahead and behind, ghosts at both front corners forbid both turns):
  // the ground the body itself covered within this long is free, whatever
  // the side sonars and the memory say of it now, so backing over it stays
  // allowed, as fast as keeps the back face on it for turn_lookahead_s and
  // the back pair's own readings allow. A deadlock in cluttered (nominal,
  // seed 10) held the robot 2976 steps against a box. 0: no such escape.
  float escape_trail_s = 30.0F;
  // Blocked this long (asked to drive, not advancing, no advance allowed),
  // the control step backs out over that ground by itself, kEscape_m or
  // until the trail ends; 0: it never backs by itself (the planner may).
  float escape_after_s = 3.0F;
  // A stall seen from the readings (stall_detector.hpp): the direction is
  // refused, the face felt goes into the memory, the dead reckoning takes
  // the motion back, and the step pulls 0.10 m away.
  bool stall_detection = true;
  // The ground known free (the free-space grid's cells, the driven trail's
  // poses) ages with the time passed, or with false only while the tracks
  // are commanded to move: what spoils it is the dead reckoning, and that
  // moves only with them. By the clock, a robot held in front for
  // back_evidence_s (or escape_trail_s) lost all it knew behind, and with
  // it every way out (in the envelope a cluttered seed stood in contact
  // for a whole phase). The memory's points keep the clock: their timeout
  // is also what frees a robot held by a ghost no cone can hear past, and
  // aged by motion it stood so for good (tests/test_standstill.cpp).
  // false by default.
  bool ground_ages_standing = false;
};

// How much the ground known free ages over a frame of `commanded` motion.
inline float ground_age_s(MotorState commanded, float dt_s, const SafetyParams& params) {
  const bool moving = commanded.forward != 0.0F || commanded.turn != 0.0F;
  return params.ground_ages_standing || moving ? dt_s : 0.0F;
}

// A reading says "free" only up to this much short of it: the echo's
// centimetre noise and what the dead reckoning drifts in a few steps (the
// commanded speed leads the tracks' ramp by ~2 cm a step). The obstacle
// memory's points are heard past, and the free-space grid's cells measured
// free, by this rule.
inline constexpr float kHeardPast_m = 0.05F;

// What the commanded motion over dt_s does to a fixed thing kept in the
// robot's frame (the obstacle memory's points, the driven trail's poses):
// it moves back by the advance, then turns against the robot's turn
// (positive turn = right = clockwise, so the thing turns
// counter-clockwise). Directions only turn.
struct FrameMotion {
  FrameMotion(MotorState commanded, float dt_s, const SafetyParams& params);
  void move(float& x_m, float& y_m) const {
    const float x = x_m - advance_m;
    x_m = c * x - s * y_m;
    y_m = s * x + c * y_m;
  }
  void turn(float& x, float& y) const {
    const float x0 = x;
    x = c * x0 - s * y;
    y = s * x0 + c * y;
  }
  float advance_m, c, s;
  float turned_rad;  // how far the robot turned (positive: right)
};

// Nearest obstacle ahead and behind, sides included with their offset;
// failed sensors counted at `invalid_distance_m`, a no-echo as the range it
// reports (its maximum: far). The obstacle memory lowers them by what it
// remembers in the footprint's path and sets the turn limits: the largest
// turn on the spot allowed to each side (fractions of full turn speed);
// the driven trail caps backing.
struct Clearance {
  float ahead_m;
  float behind_m;
  float turn_right = 1.0F;
  float turn_left = 1.0F;
  // The largest backward speed the driven trail allows (fraction of full).
  float back_max = 1.0F;
  // The escape (escape_trail_s): the backward speed allowed over the ground
  // the body covered, whatever `behind_m` says, and the back pair's own
  // nearest reading that still limits it.
  float escape_back = 0.0F;
  float behind_direct_m = 1e9F;
};
Clearance clearance(const Distances& distances_m, const std::array<SensorStatus, kSensorCount>& status,
                    const SafetyParams& params);

// The same clearance after the robot has moved `forward` (fraction of full
// speed) for `dt_s`: what was ahead is nearer, what was behind farther;
// the turn limits stay.
Clearance moved(const Clearance& clearance, float forward, float dt_s, const SafetyParams& params);

// Each sonar's last valid reading, kept through no-echo frames for
// `no_echo_hold_s` and moved by the commanded motion meanwhile. No heap.
class EchoHold {
 public:
  EchoHold() { reset(); }
  void reset();
  // Takes the new frame; `commanded` is the motor state in force since the
  // previous one, `dt_s` the time between them.
  void update(const Frame& frame, MotorState commanded, float dt_s, const SafetyParams& params);
  // The clearance of that frame, held readings standing in for no-echoes.
  Clearance clearance(const Frame& frame, const SafetyParams& params) const;
  // Whether sonar `sensor`'s no-echo is being covered by a held reading.
  bool holding(int sensor, const SafetyParams& params) const;

 private:
  Distances held_m_;
  std::array<float, kSensorCount> age_s_{};
};

// The candidate with forward, backward and turning speed limited by
// `clearance`; the last word over every command sent to the tracks.
MotorState govern(MotorState candidate, const Clearance& clearance, const SafetyParams& params);

inline MotorState govern(MotorState candidate, const Frame& frame, const SafetyParams& params) {
  return govern(candidate, clearance(frame.distances_m, frame.status, params), params);
}

}  // namespace corvid
