#include "corvid/obstacle_memory.hpp"

#include "corvid/body.hpp"

#include <algorithm>
#include <cmath>

namespace corvid {
namespace {

constexpr float kPi = 3.14159265F;
constexpr float kTwoPi = 2.0F * kPi;
constexpr float kDegree = kPi / 180.0F;
constexpr float kHalfLength_m = static_cast<float>(kBodyLength_m) / 2.0F;
constexpr float kHalfWidth_m = static_cast<float>(kBodyWidth_m) / 2.0F;
// The smallest radius a point gets, so that one at the minimum range still
// covers its stretch of the arc.
constexpr float kMinRadius_m = 0.01F;
// The points at a cone's edges reach exactly to it; float rounding must not
// decide whether their own sonar can clear them.
constexpr float kRounding_m = 1e-4F;
// A below-minimum echo says only "nearer than the minimum range", and the
// nearest the obstacle can be is what a turn on the spot hits first: its
// point goes on the sonar's axis this far out, which with kMinRadius_m
// keeps it just outside the footprint (a sonar sits on the body's edge,
// and the front and back pairs are toed out 15 degrees). At the minimum
// range itself (0.16 m) a side echo would lie 0.31 m from the centre,
// outside the 0.21 m circle the corners sweep, and a turn into the thing
// would never be limited. The cone is 0.017 m wide here: one point of
// kMinRadius_m covers it.
constexpr float kTooClosePlaced_m = 0.025F;
// A point this near the centre that no cone covers outlives the timeout:
// nothing can hear past it, and it is what the memory exists for (a leg
// beside a corner the robot has stood next to for ten seconds is still
// there). The circle the corners sweep plus a point's turn margin and
// more; beyond it a point limits no turn, and drift is the likelier story.
// (Keeping one that no cone covers in the path ahead too, wherever it is,
// held the robot in front of ghosts: over 10 seeds in cluttered it hit
// box corners 15 times against 7, 11 of them backing; bench/README.md.)
constexpr float kBlindKept_m = 0.30F;
// A sonar that hears past a point clears it only if it looks the way the
// echo that placed it was heard, within this (cos 30 degrees): a flat
// face echoes only to a sonar facing it within specular_deg (Fig. 11), so
// one that looks at it from the side hears past it as if it were not
// there. The front pair (30 degrees apart) clear each other's points, and
// each side's pair, their own; a round thing is heard from anywhere, and
// is cleared later than it could be.
constexpr float kClearsAlong = 0.866F;

// In the path ahead or behind the footprint (its width plus the side
// margin each side): where a point limits forward or backward speed.
bool in_path(const RememberedPoint& p, float path_half_m) {
  return std::abs(p.y_m) - p.radius_m <= path_half_m && std::abs(p.x_m) + p.radius_m > kHalfLength_m;
}

float wrap(float angle) {
  angle = std::fmod(angle, kTwoPi);
  return angle < 0.0F ? angle + kTwoPi : angle;
}

}  // namespace

ObstacleMemory::ObstacleMemory() {
  for (std::size_t i = 0; i < sonars_.size(); ++i) {
    const SonarPlacement& p = kSonarPlacements[i];
    const float axis = static_cast<float>(p.axis_deg) * kDegree;
    const float half = static_cast<float>(kSonarCone_deg) * kDegree / 2.0F;
    sonars_[i] = {static_cast<float>(p.x_m), static_cast<float>(p.y_m), std::cos(axis),        std::sin(axis),
                  std::cos(axis + half),     std::sin(axis + half),     std::cos(axis - half), std::sin(axis - half)};
  }
  const float cone = static_cast<float>(kSonarCone_deg) * kDegree;
  for (int k = 0; k < kPointsPerEcho; ++k) {
    const float offset = cone * ((static_cast<float>(k) + 0.5F) / kPointsPerEcho - 0.5F);
    cos_offset_[static_cast<std::size_t>(k)] = std::cos(offset);
    sin_offset_[static_cast<std::size_t>(k)] = std::sin(offset);
  }
  sin_point_half_ = std::sin(cone / (2.0F * kPointsPerEcho));
}

const char* to_string(Forgotten why) {
  switch (why) {
    case Forgotten::timeout: return "timeout";
    case Forgotten::heard_past: return "heard_past";
    case Forgotten::crowded_out: return "crowded_out";
  }
  return "?";
}

void ObstacleMemory::note_forgotten(const ForgottenPoint& gone) {
  if (forgotten_count_ >= MemorySnapshot::kForgottenShown) return;
  forgotten_[static_cast<std::size_t>(forgotten_count_++)] = gone;
}

void ObstacleMemory::forget(int i, ForgottenPoint gone) {
  gone.placed_by = points_[static_cast<std::size_t>(i)].sonar;
  note_forgotten(gone);
  points_[static_cast<std::size_t>(i)] = points_[static_cast<std::size_t>(--count_)];
}

bool ObstacleMemory::inside_wedge(const Axis& a, float dx, float dy, float need_m) {
  // How far inside each edge of the cone's wedge the point lies, and that
  // it is in front of the sonar.
  const float in_from_left = a.left_y * dx - a.left_x * dy;
  const float in_from_right = a.right_x * dy - a.right_y * dx;
  return in_from_left >= need_m && in_from_right >= need_m && dx * a.cos_a + dy * a.sin_a > 0.0F;
}

bool ObstacleMemory::in_a_cone(float x_m, float y_m) const {
  for (const Axis& a : sonars_) {
    if (inside_wedge(a, x_m - a.x_m, y_m - a.y_m, 0.0F)) return true;
  }
  return false;
}

void ObstacleMemory::gather(const Axis& a, float range_m, float merge_m) {
  // A point within merge_m of one on the arc lies within merge_m of the
  // arc's radius from the sonar (the slack only widens the net).
  const float lo = std::max(0.0F, range_m - merge_m - kRounding_m), hi = range_m + merge_m + kRounding_m;
  candidates_count_ = 0;
  for (int i = 0; i < count_; ++i) {
    const RememberedPoint& q = points_[static_cast<std::size_t>(i)];
    const float dx = q.x_m - a.x_m, dy = q.y_m - a.y_m;
    const float d2 = dx * dx + dy * dy;
    if (d2 >= lo * lo && d2 <= hi * hi) candidates_[static_cast<std::size_t>(candidates_count_++)] = i;
  }
}

void ObstacleMemory::place(const RememberedPoint& fresh, float merge_m, int capacity) {
  // The same obstacle seen again (within half the new point's stretch of
  // arc, `merge_m`) refreshes its point rather than taking another; only
  // the echo's candidates (gather) can be it, in the order of the whole
  // memory, so the first match is the one a full scan would find. The
  // echo's own new points are no candidates, and never merge with each
  // other anyway. A full memory gives up its point farthest from the robot
  // for a nearer one: the near points are what limit the governor, and the
  // old ones among them are the obstacles no sonar sees any more, the
  // reason for the memory.
  for (int c = 0; c < candidates_count_; ++c) {
    RememberedPoint& q = points_[static_cast<std::size_t>(candidates_[static_cast<std::size_t>(c)])];
    const float dx = q.x_m - fresh.x_m, dy = q.y_m - fresh.y_m;
    if (dx * dx + dy * dy < merge_m * merge_m) {
      q = fresh;
      return;
    }
  }
  if (count_ < capacity) {
    points_[static_cast<std::size_t>(count_++)] = fresh;
    return;
  }
  int farthest = 0;
  float farthest_d2 = -1.0F;
  for (int i = 0; i < count_; ++i) {
    const RememberedPoint& q = points_[static_cast<std::size_t>(i)];
    const float d2 = q.x_m * q.x_m + q.y_m * q.y_m;
    if (d2 > farthest_d2) {
      farthest_d2 = d2;
      farthest = i;
    }
  }
  if (fresh.x_m * fresh.x_m + fresh.y_m * fresh.y_m < farthest_d2) {
    RememberedPoint& out = points_[static_cast<std::size_t>(farthest)];
    note_forgotten({{out.x_m, out.y_m}, Forgotten::crowded_out, out.sonar});
    out = fresh;
  }
}

void ObstacleMemory::feel(int direction, const SafetyParams& params) {
  const int capacity = std::min(params.memory_points, kCapacity);
  if (!params.enabled || capacity <= 0 || direction == 0) return;
  // Which part of the face touched is not known: three points, each
  // standing for a third of it.
  const float half_length_m = static_cast<float>(kBodyLength_m) / 2.0F;
  const float third_m = static_cast<float>(kBodyWidth_m) / 3.0F;
  const float way = direction > 0 ? 1.0F : -1.0F;
  candidates_count_ = 0;
  for (int k = -1; k <= 1; ++k) {
    place({way * (half_length_m + kMinRadius_m), static_cast<float>(k) * third_m, third_m / 2.0F, 0.0F, false, way,
           0.0F, -1},
          0.0F, capacity);
  }
}

void ObstacleMemory::undo(float advance_m, float older_s) {
  for (int i = 0; i < count_; ++i) {
    RememberedPoint& p = points_[static_cast<std::size_t>(i)];
    if (p.age_s >= older_s) p.x_m += advance_m;
  }
}

void ObstacleMemory::update(const Frame& frame, MotorState commanded, float dt_s, const SafetyParams& params) {
  forgotten_count_ = 0;
  const int capacity = std::min(params.memory_points, kCapacity);
  if (!params.enabled || capacity <= 0) {
    count_ = 0;
    return;
  }
  count_ = std::min(count_, capacity);

  const FrameMotion motion(commanded, dt_s, params);
  for (int i = count_ - 1; i >= 0; --i) {
    RememberedPoint& p = points_[static_cast<std::size_t>(i)];
    p.age_s += dt_s;
    if (p.age_s > params.memory_timeout_s &&
        (p.x_m * p.x_m + p.y_m * p.y_m > kBlindKept_m * kBlindKept_m || in_a_cone(p.x_m, p.y_m))) {
      // Where it would have moved to, in this frame as the others are.
      float x = p.x_m, y = p.y_m;
      motion.move(x, y);
      forget(i, {{x, y}, Forgotten::timeout});
      continue;
    }
    if (params.memory_drift_share > 0.0F) {
      const float turned_arc_m = std::abs(motion.turned_rad) * std::sqrt(p.x_m * p.x_m + p.y_m * p.y_m);
      p.drift_m += params.memory_drift_share * (std::abs(motion.advance_m) + turned_arc_m);
    }
    motion.move(p.x_m, p.y_m);
    motion.turn(p.heard_x, p.heard_y);
  }

  // Farther than this an echo limits nothing (the governor allows full
  // speed from stop_margin_m + 1 m on); it is heard again, nearer, before
  // it could.
  const float reach_m = params.stop_margin_m + 1.0F;
  for (int i = 0; i < kSensorCount; ++i) {
    const auto slot = static_cast<std::size_t>(i);
    const float range_m = frame.distances_m(i);
    if (!carries_distance(frame.status[slot]) || range_m > reach_m) continue;
    const Axis& a = sonars_[slot];
    if (frame.status[slot] == SensorStatus::below_minimum || range_m < params.inside_minimum_answer_m) {
      // Felt again after the robot crept less than a point's width: the
      // same thing, refreshed, not a trail of points.
      const float merge_m = 2.0F * kMinRadius_m;
      gather(a, kTooClosePlaced_m, merge_m);
      place({a.x_m + kTooClosePlaced_m * a.cos_a, a.y_m + kTooClosePlaced_m * a.sin_a, kMinRadius_m, 0.0F, true,
             a.cos_a, a.sin_a, static_cast<std::int8_t>(i)},
            merge_m, capacity);
      continue;
    }
    // Points of one echo never merge with each other: their spacing is
    // twice `merge_m`, whatever the minimum radius.
    const float merge_m = range_m * sin_point_half_;
    const float radius_m = std::max(kMinRadius_m, merge_m);
    gather(a, range_m, merge_m);
    for (std::size_t k = 0; k < cos_offset_.size(); ++k) {
      const float dx = a.cos_a * cos_offset_[k] - a.sin_a * sin_offset_[k];
      const float dy = a.sin_a * cos_offset_[k] + a.cos_a * sin_offset_[k];
      place({a.x_m + range_m * dx, a.y_m + range_m * dy, radius_m, 0.0F, false, a.cos_a, a.sin_a,
             static_cast<std::int8_t>(i)},
            merge_m, capacity);
    }
  }

  // A sonar's reading is its nearest echo: a point that its cone covers
  // whole (the point's stretch of arc included) and that is clearly nearer
  // than the reading is not there (any more). Its own new points lie at
  // its reading, so it never clears them; a point only partly inside a
  // cone stays, since what it stands for may lie just outside. A
  // below-minimum point stands for something inside the cone that heard
  // it, not for a stretch of arc: its centre inside a cone is enough (so
  // that its own sonar, reading a range again, clears it). Only a sonar
  // looking about the way the point was heard counts (kClearsAlong).
  for (int i = 0; i < kSensorCount; ++i) {
    const auto slot = static_cast<std::size_t>(i);
    if (frame.status[slot] != SensorStatus::ok) continue;
    if (frame.distances_m(i) < params.inside_minimum_answer_m) continue;
    const float past_m = frame.distances_m(i) - kHeardPast_m;
    if (past_m <= 0.0F) continue;
    const Axis& a = sonars_[slot];
    for (int j = count_ - 1; j >= 0; --j) {
      const RememberedPoint& p = points_[static_cast<std::size_t>(j)];
      const float dx = p.x_m - a.x_m, dy = p.y_m - a.y_m;
      // A point that may have drifted may lie that much farther too.
      const float within_m = past_m - p.drift_m;
      if (within_m <= 0.0F || dx * dx + dy * dy >= within_m * within_m) continue;
      const float need_m = p.drift_m + (p.too_close ? 0.0F : p.radius_m - kRounding_m);
      if (!inside_wedge(a, dx, dy, need_m)) continue;
      const float along = a.cos_a * p.heard_x + a.sin_a * p.heard_y;
      if (along >= kClearsAlong) {
        forget(j,
               {{p.x_m, p.y_m}, Forgotten::heard_past, -1, static_cast<std::int8_t>(i), frame.distances_m(i), along});
      }
    }
  }
}

Clearance ObstacleMemory::limit(Clearance room, const SafetyParams& params) const {
  if (!params.enabled || params.memory_points <= 0) return room;
  const float path_half_m = kHalfWidth_m + params.memory_side_margin_m;
  const float reach_rad = params.full_turn_rps * params.turn_lookahead_s;
  for (int i = 0; i < count_; ++i) {
    const RememberedPoint& p = points_[static_cast<std::size_t>(i)];
    const float ax = std::abs(p.x_m), ay = std::abs(p.y_m), r = p.radius_m;
    // In the path ahead or behind: the gap to the front or back face
    // stands for a reading of the front or back sonars.
    if (in_path(p, path_half_m)) {
      const float gap_m = std::max(0.0F, ax - r - kHalfLength_m);
      if (p.x_m > 0.0F) {
        room.ahead_m = std::min(room.ahead_m, gap_m);
      } else {
        room.behind_m = std::min(room.behind_m, gap_m);
      }
    }
    // Turning on the spot: the point circles the centre at its distance
    // rho; it is hit where that circle enters the footprint (grown by the
    // point's radius), in four arcs around the corners. Measure how far it
    // may turn each way before reaching one.
    const float a = kHalfLength_m + r, b = kHalfWidth_m + r;
    if (reach_rad <= 0.0F || ax * ax + ay * ay >= a * a + b * b) continue;
    // Inside already: a ghost, or contact that no turn avoids; the speed
    // limits above hold it.
    if (ax <= a && ay <= b) continue;
    const float rho = std::sqrt(ax * ax + ay * ay);
    const float lo = rho > a ? std::acos(a / rho) : 0.0F;
    const float hi = rho > b ? std::asin(b / rho) : kPi / 2.0F;
    const float phi = wrap(std::atan2(p.y_m, p.x_m));
    const float starts[4] = {lo, kPi - hi, kPi + lo, kTwoPi - hi};
    const float ends[4] = {hi, kPi - lo, kPi + hi, kTwoPi - lo};
    float ccw = kTwoPi, cw = kTwoPi;
    for (int k = 0; k < 4; ++k) {
      ccw = std::min(ccw, wrap(starts[k] - phi));
      cw = std::min(cw, wrap(phi - ends[k]));
    }
    const float margin_rad = params.memory_turn_margin_m / rho;
    // A right turn turns the robot clockwise: the point goes counter-clockwise.
    room.turn_right = std::min(room.turn_right, std::clamp((ccw - margin_rad) / reach_rad, 0.0F, 1.0F));
    room.turn_left = std::min(room.turn_left, std::clamp((cw - margin_rad) / reach_rad, 0.0F, 1.0F));
  }
  return room;
}

float ObstacleMemory::nearest_m() const {
  float nearest = 1e9F;
  for (int i = 0; i < count_; ++i) {
    const RememberedPoint& p = points_[static_cast<std::size_t>(i)];
    const float dx = std::max(0.0F, std::abs(p.x_m) - kHalfLength_m);
    const float dy = std::max(0.0F, std::abs(p.y_m) - kHalfWidth_m);
    nearest = std::min(nearest, std::max(0.0F, std::sqrt(dx * dx + dy * dy) - p.radius_m));
  }
  return nearest;
}

void ObstacleMemory::snapshot(MemorySnapshot& out) const {
  out.count = count_;
  out.forgotten = forgotten_count_;
  out.forgotten_points = forgotten_;
  out.nearest_m = nearest_m();
  std::array<int, kCapacity> order{};
  for (int i = 0; i < count_; ++i) order[static_cast<std::size_t>(i)] = i;
  out.shown = std::min(count_, MemorySnapshot::kShown);
  const auto d2 = [this](int i) {
    const RememberedPoint& p = points_[static_cast<std::size_t>(i)];
    return p.x_m * p.x_m + p.y_m * p.y_m;
  };
  if (count_ > out.shown) {
    std::nth_element(order.begin(), order.begin() + out.shown, order.begin() + count_,
                     [&](int a, int b) { return d2(a) < d2(b); });
  }
  for (int k = 0; k < out.shown; ++k) {
    const RememberedPoint& p = points_[static_cast<std::size_t>(order[static_cast<std::size_t>(k)])];
    out.points_m[static_cast<std::size_t>(k)] = {p.x_m, p.y_m};
  }
}

}  // namespace corvid
