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
// to clear it. A second test watches the direction: on steps where the
// model expects a clear change, a healthy sonar moves that way most of the
// time (the thesis's direction accuracy, ~70 % for front and back); a
// sonar wired to another's place moves the other way, a frozen one not at
// all. Its running agreement falling far below half raises the status too.
// No heap, no throw.
#pragma once

#include "corvid/types.hpp"

#include <array>
#include <cstdint>

namespace corvid {

struct FaultDetectionParams {
  bool enabled = false;
  int warmup_steps = 300;        // residuals a sonar needs before it is judged
  float baseline_rate = 0.002F;  // the usual residual: ~500 steps
  // The short-term score: ~50 steps. Residuals are heavy-tailed (an edge
  // passing through a cone, a dropout): shorter windows and looser limits
  // raised 7-46 false alarms per hour on the fault-free simulated robot.
  float score_rate = 0.02F;
  float z_clip = 3.0F;         // |z| counted at most this
  float suspect_above = 4.0F;  // mean z^2: twice the usual residual, sustained
  float clear_below = 1.5F;
  int suspect_after_steps = 5;         // consecutive steps above
  int clear_after_steps = 30;          // consecutive steps below
  float min_residual_sd_m = 0.01F;     // the sonar's own resolution: 1 cm
  float informative_change_m = 0.02F;  // predicted change that makes a step count for direction
  float agreement_rate = 0.05F;        // running agreement: ~20 informative steps
  int agreement_warmup = 50;           // informative steps before it is judged
  float suspect_agreement_below = 0.25F;
  float clear_agreement_above = 0.5F;
};
// Every field alike: a reload that leaves them so keeps the baselines.
bool operator==(const FaultDetectionParams& a, const FaultDetectionParams& b);
inline bool operator!=(const FaultDetectionParams& a, const FaultDetectionParams& b) {
  return !(a == b);
}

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
  float agreement(int sensor) const { return state_[slot(sensor)].agreement; }
  // How many times a sonar became suspect (each episode counted once).
  std::uint64_t episodes(int sensor) const { return state_[slot(sensor)].episodes; }

 private:
  struct Sensor {
    int samples = 0;
    float mean_m = 0.0F;
    float variance_m2 = 0.0F;
    float score = 0.0F;
    int informative = 0;
    float agreement = 1.0F;
    int above = 0;
    int below = 0;
    bool suspect = false;
    std::uint64_t episodes = 0;
  };
  static std::size_t slot(int sensor) { return static_cast<std::size_t>(sensor); }
  void judge_direction(Sensor& s, float predicted_change_m, float measured_change_m) const;

  FaultDetectionParams params_;
  std::array<Sensor, kSensorCount> state_{};
};

}  // namespace corvid
