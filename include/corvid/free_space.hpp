// Evidence of free space behind the robot: an evidence grid (Elfes;
// Borenstein and Koren's histogram grid) that keeps, per cell, when some
// sonar last measured it free or the footprint last covered it. The back
// pair is toed out 15 degrees, so right behind the back face's middle lies
// a wedge no cone covers out to 0.86 m: a thin rod there is never heard,
// and a governor that counts unknown ground as free backs into it (over 10
// seeds in worlds/chairs.toml most collisions were such backing). With
// `safety.back_evidence_s` set, backing is allowed only as fast as keeps the
// back face, for `turn_lookahead_s`, on cells measured free or driven over
// within that long; unknown counts as occupied. Ground seen free by the
// front or side sonars before a turn counts, which the driven trail alone
// (driven_trail.hpp) does not know. The escape (escape_trail_s) still
// backs over that trail whatever the grid says, held to the back pair's own
// readings: the way out of a deadlock stays open.
//
// The grid lives in the frame of the commanded motion's dead reckoning and
// is shifted by whole cells to stay centred on the robot. A cell counts as
// free only if the whole of it lay inside a cone nearer than the reading
// (less kHeardPast_m) or under the footprint; an echo marks the cells on
// its arc unknown again, whatever another sonar said of them. A no-echo
// reading is no evidence. Fixed size, no heap, no throw.
#pragma once

#include "corvid/safety.hpp"
#include "corvid/types.hpp"

#include <array>

namespace corvid {

class FreeSpace {
 public:
  // 64 cells of 5 cm a side: 3.2 m square, at least 1.2 m round the robot
  // once it has moved the most allowed off the centre.
  static constexpr int kCells = 64;
  static constexpr float kCell_m = 0.05F;
  // A reading is evidence out to this far from its sonar: beyond it the
  // ground is judged again before backing could reach it.
  static constexpr float kReach_m = 0.8F;

  FreeSpace() { reset(); }
  void reset();

  // Moves the robot by `commanded` over `dt_s`, then takes the frame's
  // evidence: the footprint's cells, the cones' free cells, the echoes'.
  // Off (back_evidence_s 0 or the governor off) it does nothing.
  void update(const Frame& frame, MotorState commanded, float dt_s, const SafetyParams& params);

  // How far (metres) the back face may move straight back over cells with
  // evidence of free space within `back_evidence_s`.
  float behind_free_m(const SafetyParams& params) const;
  // The largest backward speed (fraction of full) that keeps the back face
  // on that ground for turn_lookahead_s; 1 when the rule is off.
  float back_limit(const SafetyParams& params) const;

  // A stall: `advance_m` of commanded motion over the last `over_s` did
  // not happen. What was marked in that time was marked from where the
  // robot was not: it goes back to unknown (ground known before is lost
  // with it; a stall is no time to trust the dead reckoning).
  void undo(float advance_m, float over_s);

  // Cells with evidence within `within_s` (the tests count them).
  int free_cells(float within_s) const;

 private:
  // Robot frame (x forward, y left) to the grid's, metres from its corner.
  void to_grid(float x_m, float y_m, float& gx, float& gy) const;
  float& cell(int i, int j) { return seen_s_[static_cast<std::size_t>(j * kCells + i)]; }
  float seen(float gx, float gy) const;
  void recentre();
  void mark_footprint();
  void mark_cone(int sonar, float free_m);
  // Every cell the arc at `range_m` touches, or with `from_body` every
  // cell of the cone out to it, made unknown.
  void mark_echo(int sonar, float range_m, bool from_body);

  float x_m_ = 0.0F, y_m_ = 0.0F, cos_h_ = 1.0F, sin_h_ = 0.0F;
  // Seconds since the reset that count (ground_age_s: by default those
  // the tracks were commanded to move), rebased now and then so that a
  // float keeps a frame's resolution over months of running.
  float now_s_ = 0.0F;
  // Off, it keeps nothing: turned on again by a reload, what it held
  // would stand at a pose long since wrong.
  bool active_ = false;
  std::array<float, static_cast<std::size_t>(kCells* kCells)> seen_s_{};
};

}  // namespace corvid
