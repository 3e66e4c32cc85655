#include "corvid/stall_detector.hpp"

#include <algorithm>
#include <cmath>

namespace corvid {
namespace {

// Front and back pairs (safety.cpp's numbering: 0 front right, 3-4 back,
// 7 front left).
constexpr int kAlongMotion[] = {0, 7, 3, 4};
// Straight motion only: a turn changes every reading by itself, and one
// smaller than this moves a 1 m reading by under a centimetre a step.
constexpr float kStraightTurn = 0.1F;
// Slower commands barely move the robot, and the ramp lags them.
constexpr float kMovingForward = 0.05F;
// A face the front or back pair hears moves by at least half the travel
// (a corner by more): a quarter leaves room for the readings' noise.
constexpr float kQuarter = 0.25F;

}  // namespace

StallDetector::Stall StallDetector::update(const Frame& frame, MotorState commanded, float dt_s,
                                           const SafetyParams& params) {
  const float advance_m = commanded.forward * params.full_speed_mps * dt_s;
  const bool straight = std::abs(commanded.turn) <= kStraightTurn && std::abs(commanded.forward) >= kMovingForward;
  // A new run when the motion stops being straight or changes direction:
  // the last frame is where it starts.
  if (count_ > 1 &&
      (!straight || (kept_[static_cast<std::size_t>(count_ - 1)].advance_m > 0.0F) != (advance_m > 0.0F))) {
    kept_[0] = kept_[static_cast<std::size_t>(count_ - 1)];
    count_ = 1;
  }
  if (count_ == kFrames) {
    std::copy(kept_.begin() + 1, kept_.end(), kept_.begin());
    --count_;
  }
  Kept& now = kept_[static_cast<std::size_t>(count_++)];
  now.distances_m = frame.distances_m;
  for (int i = 0; i < kSensorCount; ++i) {
    now.valid[static_cast<std::size_t>(i)] = frame.status[static_cast<std::size_t>(i)] == SensorStatus::ok;
  }
  now.advance_m = straight ? advance_m : 0.0F;
  now.dt_s = dt_s;
  if (!straight) {
    kept_[0] = now;
    count_ = 1;
    return {};
  }
  // The newest stretch that travelled kTravel_m: from frame `from` to now.
  float travelled_m = 0.0F, over_s = 0.0F;
  int from = count_ - 1;
  while (from > 0 && std::abs(travelled_m) < kTravel_m) {
    travelled_m += kept_[static_cast<std::size_t>(from)].advance_m;
    over_s += kept_[static_cast<std::size_t>(from)].dt_s;
    --from;
  }
  if (std::abs(travelled_m) < kTravel_m) return {};
  const Kept& then = kept_[static_cast<std::size_t>(from)];
  const float moved_m = kQuarter * std::abs(travelled_m);
  bool along = false;
  for (const int i : kAlongMotion) {
    const auto s = static_cast<std::size_t>(i);
    along = along || (then.valid[s] && now.valid[s]);
  }
  if (!along) return {};
  for (int i = 0; i < kSensorCount; ++i) {
    const auto s = static_cast<std::size_t>(i);
    if (then.valid[s] && now.valid[s] && std::abs(now.distances_m(i) - then.distances_m(i)) >= moved_m) return {};
  }
  // Judged once: the next stall needs travel of its own, from here.
  kept_[0] = now;
  count_ = 1;
  return {travelled_m > 0.0F ? 1 : -1, travelled_m, over_s};
}

}  // namespace corvid
