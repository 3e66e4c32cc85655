#include "corvid/safety.hpp"

#include <algorithm>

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

}  // namespace

Clearance clearance(const Distances& distances_m, const std::array<SensorStatus, kSensorCount>& status,
                    const SafetyParams& params) {
  auto seen = [&](int i) {
    return status[static_cast<std::size_t>(i)] == SensorStatus::ok ? distances_m(i) : params.invalid_distance_m;
  };
  Clearance c{1e9F, 1e9F};
  for (int i : kAhead) c.ahead_m = std::min(c.ahead_m, seen(i));
  for (int i : kAheadSides) c.ahead_m = std::min(c.ahead_m, seen(i) + params.side_offset_m);
  for (int i : kBehind) c.behind_m = std::min(c.behind_m, seen(i));
  for (int i : kBehindSides) c.behind_m = std::min(c.behind_m, seen(i) + params.side_offset_m);
  return c;
}

MotorState govern(MotorState candidate, const Clearance& c, const SafetyParams& params) {
  if (!params.enabled) {
    return candidate;
  }
  MotorState governed = candidate;
  if (governed.forward > 0.0F) {
    governed.forward = std::min(governed.forward, limit_for(c.ahead_m, params));
  } else if (governed.forward < 0.0F) {
    governed.forward = std::max(governed.forward, -limit_for(c.behind_m, params));
  }
  return governed;
}

}  // namespace corvid
