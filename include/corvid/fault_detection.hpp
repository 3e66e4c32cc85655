// Sensor faults seen through the forward model (beyond the thesis; its
// section 2.2, the "robotic immune system"): a sonar whose measured next
// reading keeps missing the model's prediction by far more than it usually
// does is suspect - an offset transducer, a value frozen while the robot
// moves, two sonars' wires swapped - even when each reading on its own
// looks plausible. Suspect is treated like failed.
//
// Per sonar: the residual (measured - predicted next distance) is scored
// against that sonar's usual residual (a slow running mean and variance,
// frozen while it is suspect), z clipped so one echo from a passing edge
// cannot decide; the short-term mean of z^2 must stay above a threshold
// for a number of steps to raise the status, and below another for longer
// to clear it. No heap, no throw.
#pragma once

#include "corvid/types.hpp"

#include <array>
#include <cstdint>

namespace corvid {

struct FaultDetectionParams {
  bool enabled = false;
  int warmup_steps = 300;             // residuals a sonar needs before it is judged
  float baseline_rate = 0.002F;       // the usual residual: ~500 steps
  float score_rate = 0.1F;            // the short-term score: ~10 steps
  float z_clip = 4.0F;                // |z| counted at most this
  float suspect_above = 6.0F;         // mean z^2 (z ~ 2.4 on every step)
  float clear_below = 2.0F;
  int suspect_after_steps = 5;        // consecutive steps above
  int clear_after_steps = 30;         // consecutive steps below
  float min_residual_sd_m = 0.01F;    // the sonar's own resolution: 1 cm
};

class ResidualMonitor {
 public:
  explicit ResidualMonitor(const FaultDetectionParams& params = {}) : params_(params) { reset(); }
  const FaultDetectionParams& params() const { return params_; }
  // Forget every baseline (a new model predicts differently).
  void reset();

  // The step's prediction for `measured` (made on the previous frame, for
  // the action then taken); sonars not ok in either frame are skipped.
  void observe(const Distances& predicted_m, const Frame& previous, const Frame& measured);
  // Sets `suspect` on each ok sonar the monitor suspects.
  void mark(Frame& frame) const;

  bool suspect(int sensor) const { return state_[slot(sensor)].suspect; }
  float score(int sensor) const { return state_[slot(sensor)].score; }
  // How many times a sonar became suspect (each episode counted once).
  std::uint64_t episodes(int sensor) const { return state_[slot(sensor)].episodes; }

 private:
  struct Sensor {
    int samples = 0;
    float mean_m = 0.0F;
    float variance_m2 = 0.0F;
    float score = 0.0F;
    int above = 0;
    int below = 0;
    bool suspect = false;
    std::uint64_t episodes = 0;
  };
  static std::size_t slot(int sensor) { return static_cast<std::size_t>(sensor); }

  FaultDetectionParams params_;
  std::array<Sensor, kSensorCount> state_{};
};

}  // namespace corvid
