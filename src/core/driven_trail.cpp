#include "corvid/driven_trail.hpp"

#include "corvid/backing.hpp"
#include "corvid/body.hpp"

#include <algorithm>
#include <cmath>

namespace corvid {
namespace {

constexpr float kHalfLength_m = static_cast<float>(kBodyLength_m) / 2.0F;
constexpr float kHalfWidth_m = static_cast<float>(kBodyWidth_m) / 2.0F;
// A new pose is kept once the robot is this far from the newest, or turned
// this much: close enough that neighbouring footprints overlap whole.
constexpr float kSpacing_m = 0.05F;
const float kCosSpacing = std::cos(0.15F);
// Backing is judged along three lines: the middle and backing::kSideIn_m
// in from either side.
using backing::keeping_on;
using backing::kLead_m;
using backing::kSideIn_m;
// Each pass over the poses may extend the reach by one footprint; bounded,
// as the loop's time must be (oldest-first order usually needs one or two).
constexpr int kPasses = 4;
// A kept footprint lies within this of its centre (half its diagonal).
const float kReach_m = std::hypot(kHalfLength_m - kLead_m, kHalfWidth_m);

// The stretch of the line y = y0 (robot frame) that lies inside the
// rectangle of half-extents (a, b) at `p`: lo > hi when none does.
void inside(float y0, float px, float py, float c, float s, float a, float b, float& lo, float& hi) {
  lo = -1e9F;
  hi = 1e9F;
  // Along the line x runs free; in the rectangle's frame u = c (x - px) +
  // s (y0 - py) and v = -s (x - px) + c (y0 - py).
  const float slopes[2] = {c, -s};
  const float offsets[2] = {-c * px + s * (y0 - py), s * px + c * (y0 - py)};
  const float halves[2] = {a, b};
  for (int k = 0; k < 2; ++k) {
    if (std::abs(slopes[k]) < 1e-6F) {
      if (std::abs(offsets[k]) > halves[k]) lo = 1e9F;
      continue;
    }
    const float x0 = (-halves[k] - offsets[k]) / slopes[k], x1 = (halves[k] - offsets[k]) / slopes[k];
    lo = std::max(lo, std::min(x0, x1));
    hi = std::min(hi, std::max(x0, x1));
  }
}

}  // namespace

float DrivenTrail::kept_s(const SafetyParams& params) {
  return params.enabled ? std::max(params.back_over_trail_s, params.escape_trail_s) : 0.0F;
}

void DrivenTrail::update(MotorState commanded, float dt_s, const SafetyParams& params) {
  const float kept = kept_s(params);
  if (kept <= 0.0F) {
    count_ = 0;
    return;
  }
  // The pose before this motion is the origin of the previous frame.
  bool far = true;
  if (count_ > 0) {
    const Pose& newest = poses_[static_cast<std::size_t>(count_ - 1)];
    far = newest.x_m * newest.x_m + newest.y_m * newest.y_m > kSpacing_m * kSpacing_m || newest.cos_h < kCosSpacing;
  }
  if (far) {
    if (count_ == kCapacity) {
      std::copy(poses_.begin() + 1, poses_.end(), poses_.begin());
      --count_;
    }
    poses_[static_cast<std::size_t>(count_++)] = {0.0F, 0.0F, 1.0F, 0.0F, 0.0F};
  }
  const FrameMotion motion(commanded, dt_s, params);
  const float aged_s = ground_age_s(commanded, dt_s, params);
  int expired = 0;
  for (int i = 0; i < count_; ++i) {
    Pose& p = poses_[static_cast<std::size_t>(i)];
    p.age_s += aged_s;
    if (p.age_s > kept) expired = i + 1;
    motion.move(p.x_m, p.y_m);
    motion.turn(p.cos_h, p.sin_h);
  }
  // Oldest first: the expired are a prefix.
  if (expired > 0) {
    std::copy(poses_.begin() + expired, poses_.begin() + count_, poses_.begin());
    count_ -= expired;
  }
}

void DrivenTrail::undo(float advance_m, float older_s) {
  for (int i = 0; i < count_; ++i) {
    Pose& p = poses_[static_cast<std::size_t>(i)];
    if (p.age_s >= older_s) p.x_m += advance_m;
  }
}

float DrivenTrail::behind_free_m(float within_s) const {
  const float a = kHalfLength_m - kLead_m, b = kHalfWidth_m;
  const float lines[3] = {-(kHalfWidth_m - kSideIn_m), 0.0F, kHalfWidth_m - kSideIn_m};
  float free_m = 1e9F;
  for (const float y0 : lines) {
    // The robot's own footprint reaches to its back face; every kept one
    // whose stretch of the line starts at or behind the reach and reaches
    // it carries the reach back to where its stretch starts.
    float reach = -kHalfLength_m;
    for (int pass = 0; pass < kPasses; ++pass) {
      bool grew = false;
      for (int i = count_ - 1; i >= 0; --i) {
        const Pose& p = poses_[static_cast<std::size_t>(i)];
        // Oldest first: the rest are older still.
        if (p.age_s > within_s) break;
        // Too far ahead of the reach or beside the line to touch it.
        if (p.x_m - kReach_m >= reach || std::abs(p.y_m - y0) > kReach_m) continue;
        float lo = 0.0F, hi = 0.0F;
        inside(y0, p.x_m, p.y_m, p.cos_h, p.sin_h, a, b, lo, hi);
        if (lo < reach && hi >= reach) {
          reach = lo;
          grew = true;
        }
      }
      if (!grew) break;
    }
    free_m = std::min(free_m, -kHalfLength_m - reach);
  }
  return std::max(0.0F, free_m);
}

float DrivenTrail::back_limit(const SafetyParams& params) const {
  if (!params.enabled || params.back_over_trail_s <= 0.0F) return 1.0F;
  return keeping_on(behind_free_m(params.back_over_trail_s), params);
}

float DrivenTrail::escape_limit(const SafetyParams& params) const {
  if (!params.enabled || params.escape_trail_s <= 0.0F) return 0.0F;
  return keeping_on(behind_free_m(params.escape_trail_s), params);
}

}  // namespace corvid
