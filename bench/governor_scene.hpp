// The scene the governor's benchmarks share: a robot crossing a cluttered
// room, readings between 0.2 and 1.5 m that change every step, driving and
// turning on the spot in turn, so that the obstacle memory is full (the
// default 128 points) and every sonar places and clears points each step.
// The governor's defaults: back_over_trail_s off, the trail kept 30 s for
// the escape (escape_trail_s), whose backing limit it computes each step;
// the free-space grid as the params say (back_evidence_s, on by default).
#pragma once

#include "corvid/free_space.hpp"
#include "corvid/obstacle_memory.hpp"
#include "corvid/safety.hpp"

#include <algorithm>
#include <cstdint>

namespace corvid::bench {

// The governor of before 2026-12-25: no free-space grid, no drift rule.
inline SafetyParams governor_without_evidence() {
  SafetyParams params;
  params.back_evidence_s = 0.0F;
  params.memory_drift_share = 0.0F;
  return params;
}

class GovernorScene {
 public:
  explicit GovernorScene(const SafetyParams& params = {}) : params_(params) {
    frame_.distances_m = Distances::Constant(1.0F);
    // Fill the memory first: it holds 85-100 points from the 30th step on
    // (few, so that qemu's instruction count of a 0-step run stays short).
    for (int i = 0; i < 30; ++i) step();
  }
  // One step of the governor: the held readings and the memory take the
  // frame, then the room and one governed candidate. Returns the latter's
  // forward speed (so the work cannot be optimised away).
  float step() {
    for (int i = 0; i < kSensorCount; ++i) {
      state_ = state_ * 1664525U + 1013904223U;  // a fixed LCG: the same scene on every machine
      frame_.distances_m(i) = 0.2F + 1.3F * static_cast<float>(state_ >> 8U) / 16777216.0F;
    }
    const MotorState commanded = (++n_ % 4 == 0) ? MotorState{0.0F, 0.6F} : MotorState{0.5F, 0.0F};
    hold_.update(frame_, commanded, 0.3F, params_);
    memory_.update(frame_, commanded, 0.3F, params_);
    trail_.update(commanded, 0.3F, params_);
    free_space_.update(frame_, commanded, 0.3F, params_);
    Clearance room = governed_room(hold_, memory_, trail_, frame_, params_);
    room.back_max = std::min(room.back_max, free_space_.back_limit(params_));
    return govern({1.0F, 0.0F}, room, params_).forward + govern({0.0F, 1.0F}, room, params_).turn +
           govern({-1.0F, 0.0F}, room, params_).forward;
  }
  int points() const { return memory_.size(); }

 private:
  SafetyParams params_;
  EchoHold hold_;
  ObstacleMemory memory_;
  DrivenTrail trail_;
  FreeSpace free_space_;
  Frame frame_;
  std::uint32_t state_ = 12345U;
  std::uint32_t n_ = 0;
};

}  // namespace corvid::bench
