// The safety governor's obstacle memory. This frame's nearest front and
// back readings (safety.hpp) miss what the robot saw a moment ago and no
// longer sees: a chair leg that slipped into the blind spot between two
// cones, a pillar beside a front corner, a wall the robot is turning into.
// So every valid echo leaves points in the robot's frame, on its cone's
// arc at the measured range and as wide as the cone (the echo came from
// somewhere on that arc; a below-minimum echo, from anywhere nearer, leaves
// one point where the nearest such obstacle could be); the points move
// with the commanded motion (the dead reckoning EchoHold uses), and are
// forgotten after a timeout (unless it is beside the body where no cone
// covers it: nothing could hear past it) or once a sonar whose cone
// covers one, looking the way the point's echo was heard, hears past it.
// Like ArduPilot's object-avoidance database, a fixed number of points,
// each with an age and a radius; when it is full the farthest gives way
// to a nearer one.
//
// The governor then limits forward and backward speed by the nearest point
// in the footprint's path, and a turn on the spot by the points inside the
// circle the footprint sweeps: each side's turn is allowed only as fast as
// keeps the footprint (plus a margin) from reaching a point within
// `turn_lookahead_s`. Turning away from an obstacle at a front corner moves
// that corner away, so it stays allowed; turning into it does not.
//
// Fixed size, no heap, no throw; with about 100 points, 47,000
// instructions a step (host or armhf; bench/README.md), 13 us on the host.
#pragma once

#include "corvid/driven_trail.hpp"
#include "corvid/safety.hpp"
#include "corvid/types.hpp"

#include <array>
#include <cstdint>

namespace corvid {

struct RememberedPoint {
  float x_m = 0.0F;  // robot frame: x forward, y left, from the body's centre
  float y_m = 0.0F;
  float radius_m = 0.0F;   // the stretch of arc it stands for, each side
  float age_s = 0.0F;      // since the echo that placed it
  bool too_close = false;  // placed by a below-minimum echo, at the nearest it could be
  // The axis of the sonar that heard it (a unit vector, robot frame, turned
  // with the robot): which sonars may hear past it.
  float heard_x = 1.0F;
  float heard_y = 0.0F;
  std::int8_t sonar = -1;  // the one that heard it
  // How far the dead reckoning may have moved it from where it is
  // (SafetyParams::memory_drift_share of the motion since it was placed).
  float drift_m = 0.0F;
};

// Why a point was forgotten.
enum class Forgotten : std::uint8_t {
  timeout,      // older than memory_timeout_s, and a cone covers it
  heard_past,   // a sonar looking its way heard past it
  crowded_out,  // the memory was full and a nearer point took its place
};
const char* to_string(Forgotten why);

// A point the memory let go of, where it was (robot frame) and why; for
// one heard past, by which sonar and at what reading.
struct ForgottenPoint {
  std::array<float, 2> at_m{};
  Forgotten why = Forgotten::timeout;
  std::int8_t placed_by = -1;  // the sonar whose echo placed it
  std::int8_t cleared_by = -1;
  float cleared_reading_m = 0.0F;
  // The cosine between the clearing sonar's axis and the way the point
  // was heard (1: the same direction).
  float cleared_along = 1.0F;
};

// What the status shows of the memory: how many points, how near the
// nearest is to the footprint, and up to kShown of the nearest points;
// for the simulator's collision probe, up to kForgottenShown of the
// points this frame forgot.
struct MemorySnapshot {
  static constexpr int kShown = 64;
  static constexpr int kForgottenShown = 32;
  int count = 0;
  float nearest_m = 1e9F;
  int shown = 0;
  std::array<std::array<float, 2>, kShown> points_m{};  // robot frame (x forward, y left)
  int forgotten = 0;
  std::array<ForgottenPoint, kForgottenShown> forgotten_points{};
};

class ObstacleMemory {
 public:
  // The most points SafetyParams::memory_points may ask for.
  static constexpr int kCapacity = 256;
  // Points an echo leaves across its cone: each stands for a fifth of the
  // cone's arc (8 degrees of the 40), and half that stretch is its radius.
  static constexpr int kPointsPerEcho = 5;

  ObstacleMemory();
  void reset() { count_ = 0; }

  // Takes the new frame: moves and ages the points by `commanded` (the
  // motor state in force since the previous frame) over `dt_s`, forgets
  // the expired, places the echoes of this frame, forgets what a sonar
  // heard past.
  void update(const Frame& frame, MotorState commanded, float dt_s, const SafetyParams& params);

  // `sonars` (this frame's clearance) lowered by the points in the
  // footprint's path, with the turn limits of the points in its swept
  // circle. Unchanged when the governor or the memory is off.
  Clearance limit(Clearance sonars, const SafetyParams& params) const;

  // Something felt, not heard: a stall against the front face (direction
  // +1) or the back (-1). Leaves points across that face, which no sonar
  // placed; kept while they lie in the blind ring round the body, as any
  // point there is.
  void feel(int direction, const SafetyParams& params);

  // Takes back `advance_m` of commanded motion that did not happen (a
  // stall) from the points at least `older_s` old, which it moved whole;
  // a point placed during it moved by part of it only and stays.
  void undo(float advance_m, float older_s);

  int size() const { return count_; }
  const RememberedPoint& point(int i) const { return points_[static_cast<std::size_t>(i)]; }
  // How far the nearest point is from the footprint's edge (its radius
  // taken off), metres; a large number when there is none.
  float nearest_m() const;
  // Allocation-free: for the step's result.
  void snapshot(MemorySnapshot& out) const;

 private:
  struct Axis;
  // The points an echo of sonar `a` at `range_m` may merge with (a full
  // scan per new point was most of the memory's cost).
  void gather(const Axis& a, float range_m, float merge_m);
  void place(const RememberedPoint& fresh, float merge_m, int capacity);
  // Whether (dx, dy) from sonar `a` lies inside its cone's wedge with
  // `need_m` to spare from either edge.
  static bool inside_wedge(const Axis& a, float dx, float dy, float need_m);
  // Whether some sonar's cone (its wedge, from the sonar) holds the point.
  bool in_a_cone(float x_m, float y_m) const;
  // Point i goes; `gone` says where it was in this frame and why, and is
  // noted with the sonar that placed it.
  void forget(int i, ForgottenPoint gone);
  void note_forgotten(const ForgottenPoint& gone);

  // A sonar's position, axis and the two edges of its cone (unit vectors).
  struct Axis {
    float x_m, y_m, cos_a, sin_a, left_x, left_y, right_x, right_y;
  };
  std::array<Axis, kSensorCount> sonars_{};
  // The cone's arc: each point's bearing from the sonar's axis.
  std::array<float, kPointsPerEcho> cos_offset_{}, sin_offset_{};
  float sin_point_half_ = 0.0F;
  std::array<RememberedPoint, kCapacity> points_{};
  int count_ = 0;
  std::array<int, kCapacity> candidates_{};
  int candidates_count_ = 0;
  // This frame's forgotten points (the first kForgottenShown).
  int forgotten_count_ = 0;
  std::array<ForgottenPoint, MemorySnapshot::kForgottenShown> forgotten_{};
};

// What the governor works from: this frame's clearance (held readings
// through no-echoes), the memory's limits on top, and the driven trail's
// cap on backing and its way out.
inline Clearance governed_room(const EchoHold& hold, const ObstacleMemory& memory, const DrivenTrail& trail,
                               const Frame& frame, const SafetyParams& params) {
  Clearance room = memory.limit(hold.clearance(frame, params), params);
  room.back_max = trail.back_limit(params);
  room.escape_back = trail.escape_limit(params);
  return room;
}

}  // namespace corvid
