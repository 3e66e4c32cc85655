#include "corvid/safety.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace corvid {
namespace {

// Clockwise from front-right: 0 front-right, 1-2 right side (front, rear),
// 3-4 back, 5-6 left side (rear, front), 7 front-left.
constexpr int kAhead[] = {0, 7};
constexpr int kAheadSides[] = {1, 6};
constexpr int kBehind[] = {3, 4};
constexpr int kBehindSides[] = {2, 5};

float limit_for(float nearest_m, const SafetyParams& params) {
  float limit = std::max(0.0F, nearest_m - params.stop_margin_m);
  if (nearest_m < params.slow_down_m) {
    limit = std::min(limit, params.slow_speed);
  }
  return std::min(limit, 1.0F);
}

template <typename Seen>
Clearance nearest(const Seen& seen, const SafetyParams& params) {
  Clearance c{1e9F, 1e9F};
  for (int i : kAhead) c.ahead_m = std::min(c.ahead_m, seen(i));
  for (int i : kAheadSides) c.ahead_m = std::min(c.ahead_m, seen(i) + params.side_offset_m);
  for (int i : kBehind) c.behind_direct_m = std::min(c.behind_direct_m, seen(i));
  c.behind_m = c.behind_direct_m;
  for (int i : kBehindSides) c.behind_m = std::min(c.behind_m, seen(i) + params.side_offset_m);
  return c;
}

// How far a sonar's reading moves when the robot advances `advance_m`: the
// front pair sees things come nearer, the back pair go away; the side
// sonars look across the motion.
float along_axis(int sensor, float advance_m) {
  if (sensor == kAhead[0] || sensor == kAhead[1]) return -advance_m;
  if (sensor == kBehind[0] || sensor == kBehind[1]) return advance_m;
  return 0.0F;
}

}  // namespace

Clearance clearance(const Distances& distances_m, const std::array<SensorStatus, kSensorCount>& status,
                    const SafetyParams& params) {
  return nearest(
      [&](int i) {
        const SensorStatus s = status[static_cast<std::size_t>(i)];
        if (carries_distance(s) || s == SensorStatus::no_echo) return distances_m(i);
        return params.invalid_distance_m;
      },
      params);
}

Clearance moved(const Clearance& c, float forward, float dt_s, const SafetyParams& params) {
  const float advance_m = forward * params.full_speed_mps * dt_s;
  Clearance m = c;
  m.ahead_m -= advance_m;
  m.behind_m += advance_m;
  m.behind_direct_m += advance_m;
  return m;
}

FrameMotion::FrameMotion(MotorState commanded, float dt_s, const SafetyParams& params)
    : advance_m(commanded.forward * params.full_speed_mps * dt_s),
      turned_rad(commanded.turn * params.full_turn_rps * dt_s) {
  c = std::cos(turned_rad);
  s = std::sin(turned_rad);
}

void EchoHold::reset() {
  held_m_.setZero();
  age_s_.fill(std::numeric_limits<float>::infinity());
}

void EchoHold::update(const Frame& frame, MotorState commanded, float dt_s, const SafetyParams& params) {
  const float advance_m = FrameMotion(commanded, dt_s, params).advance_m;
  for (int i = 0; i < kSensorCount; ++i) {
    const auto slot = static_cast<std::size_t>(i);
    const SensorStatus s = frame.status[slot];
    if (carries_distance(s)) {
      held_m_(i) = frame.distances_m(i);
      age_s_[slot] = 0.0F;
    } else if (s == SensorStatus::no_echo) {
      held_m_(i) = std::max(0.0F, held_m_(i) + along_axis(i, advance_m));
      age_s_[slot] += dt_s;
    } else {
      // A failed sonar counts as an obstacle anyway; once it is back, an
      // old reading from before the failure is no evidence.
      age_s_[slot] = std::numeric_limits<float>::infinity();
    }
  }
}

bool EchoHold::holding(int sensor, const SafetyParams& params) const {
  const auto slot = static_cast<std::size_t>(sensor);
  return age_s_[slot] <= params.no_echo_hold_s;
}

Clearance EchoHold::clearance(const Frame& frame, const SafetyParams& params) const {
  return nearest(
      [&](int i) {
        const SensorStatus s = frame.status[static_cast<std::size_t>(i)];
        if (carries_distance(s)) return frame.distances_m(i);
        if (s == SensorStatus::no_echo) return holding(i, params) ? held_m_(i) : frame.distances_m(i);
        return params.invalid_distance_m;
      },
      params);
}

MotorState govern(MotorState candidate, const Clearance& c, const SafetyParams& params) {
  if (!params.enabled) {
    return candidate;
  }
  MotorState governed = candidate;
  if (governed.forward > 0.0F) {
    governed.forward = std::min(governed.forward, limit_for(c.ahead_m, params));
  } else if (governed.forward < 0.0F) {
    const float back = std::min(limit_for(c.behind_m, params), c.back_max);
    const float escape = std::min(c.escape_back, limit_for(c.behind_direct_m, params));
    governed.forward = std::max(governed.forward, -std::max(back, escape));
  }
  // Positive turn turns right.
  governed.turn = std::clamp(governed.turn, -c.turn_left, c.turn_right);
  return governed;
}

}  // namespace corvid
