#include "corvid/fault_detection.hpp"

#include <algorithm>
#include <cmath>

namespace corvid {

bool operator==(const FaultDetectionParams& a, const FaultDetectionParams& b) {
  return a.enabled == b.enabled && a.warmup_steps == b.warmup_steps && a.baseline_rate == b.baseline_rate &&
         a.score_rate == b.score_rate && a.z_clip == b.z_clip && a.suspect_above == b.suspect_above &&
         a.clear_below == b.clear_below && a.suspect_after_steps == b.suspect_after_steps &&
         a.clear_after_steps == b.clear_after_steps && a.min_residual_sd_m == b.min_residual_sd_m &&
         a.informative_change_m == b.informative_change_m && a.agreement_rate == b.agreement_rate &&
         a.agreement_warmup == b.agreement_warmup && a.suspect_agreement_below == b.suspect_agreement_below &&
         a.clear_agreement_above == b.clear_agreement_above;
}

void ResidualMonitor::reset() {
  state_.fill(Sensor{});
}

void ResidualMonitor::observe(const Distances& predicted_m, const Frame& previous, const Frame& measured) {
  if (!params_.enabled) return;
  const float floor = params_.min_residual_sd_m * params_.min_residual_sd_m;
  for (int i = 0; i < kSensorCount; ++i) {
    // A suspect reading is still an ok reading underneath: keep judging it,
    // or a sonar could never be cleared.
    const auto prev = previous.status[slot(i)];
    const auto now = measured.status[slot(i)];
    const bool usable = (prev == SensorStatus::ok || prev == SensorStatus::suspect) &&
                        (now == SensorStatus::ok || now == SensorStatus::suspect);
    if (!usable) continue;
    Sensor& s = state_[slot(i)];
    const float r = measured.distances_m(i) - predicted_m(i);
    if (!std::isfinite(r)) continue;
    judge_direction(s, predicted_m(i) - previous.distances_m(i), measured.distances_m(i) - previous.distances_m(i));
    if (s.samples < params_.warmup_steps) {
      // Welford's running mean and variance until the baseline is set.
      ++s.samples;
      const float delta = r - s.mean_m;
      s.mean_m += delta / static_cast<float>(s.samples);
      s.variance_m2 += (delta * (r - s.mean_m) - s.variance_m2) / static_cast<float>(s.samples);
      continue;
    }
    const float z =
        std::clamp((r - s.mean_m) / std::sqrt(std::max(s.variance_m2, floor)), -params_.z_clip, params_.z_clip);
    s.score += params_.score_rate * (z * z - s.score);
    if (!s.suspect) {
      // The usual error follows slow changes (a model that improves), but
      // never a fault's.
      const float delta = r - s.mean_m;
      s.mean_m += params_.baseline_rate * delta;
      s.variance_m2 += params_.baseline_rate * (delta * delta - s.variance_m2);
      const bool wrong_way = s.informative >= params_.agreement_warmup && s.agreement < params_.suspect_agreement_below;
      s.above = s.score > params_.suspect_above || wrong_way ? s.above + 1 : 0;
      if (s.above >= params_.suspect_after_steps) {
        s.suspect = true;
        s.below = 0;
        ++s.episodes;
      }
    } else {
      s.below = s.score < params_.clear_below && s.agreement > params_.clear_agreement_above ? s.below + 1 : 0;
      if (s.below >= params_.clear_after_steps) {
        s.suspect = false;
        s.above = 0;
      }
    }
  }
}

void ResidualMonitor::judge_direction(Sensor& s, float predicted_change_m, float measured_change_m) const {
  if (std::fabs(predicted_change_m) < params_.informative_change_m) return;
  // Below the sonar's resolution the reading did not move: half right, as
  // the thesis's direction accuracy counts a zero.
  constexpr float kStill_m = 0.005F;
  float agree = 0.5F;
  if (std::fabs(measured_change_m) >= kStill_m)
    agree = (measured_change_m > 0.0F) == (predicted_change_m > 0.0F) ? 1.0F : 0.0F;
  s.agreement += params_.agreement_rate * (agree - s.agreement);
  s.informative = std::min(s.informative + 1, 1 << 30);
}

void ResidualMonitor::mark(Frame& frame) const {
  for (int i = 0; i < kSensorCount; ++i) {
    if (state_[slot(i)].suspect && frame.status[slot(i)] == SensorStatus::ok) {
      frame.status[slot(i)] = SensorStatus::suspect;
    }
  }
}

}  // namespace corvid
