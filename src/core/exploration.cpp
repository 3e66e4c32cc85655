#include "corvid/exploration.hpp"

#include "corvid/reward.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace corvid {

const char* to_string(ExplorationKind kind) {
  switch (kind) {
    case ExplorationKind::uniform: return "uniform";
    case ExplorationKind::babble: return "babble";
    case ExplorationKind::progress: return "progress";
    case ExplorationKind::disagreement: return "disagreement";
  }
  return "?";
}

std::optional<ExplorationKind> exploration_from_string(std::string_view name) {
  for (ExplorationKind k :
       {ExplorationKind::uniform, ExplorationKind::babble, ExplorationKind::progress, ExplorationKind::disagreement}) {
    if (name == to_string(k)) return k;
  }
  return std::nullopt;
}

bool operator==(const ExplorationParams& a, const ExplorationParams& b) {
  return a.kind == b.kind && a.uniform_floor == b.uniform_floor &&
         a.babble_flip_probability == b.babble_flip_probability && a.babble_speed == b.babble_speed &&
         a.babble_turn_sd == b.babble_turn_sd && a.babble_reverse_below_m == b.babble_reverse_below_m &&
         a.babble_turn_away_below_m == b.babble_turn_away_below_m && a.progress_fast_rate == b.progress_fast_rate &&
         a.progress_slow_rate == b.progress_slow_rate;
}

void Explorer::reset() {
  fast_.fill(0.0F);
  slow_.fill(0.0F);
  visits_.fill(0);
  babble_direction_ = 1.0F;
  babble_turn_ = 0.0F;
}

int Explorer::region(const Frame& frame, Action action) {
  const float ahead = std::min(frame.distances_m(kFrontRight), frame.distances_m(kFrontLeft));
  // Bands where the motion changes what the front sonars see differently:
  // within the governor's slow zone and stop margin, at working distance,
  // and far (mostly the other sonars change).
  const int band = ahead < 0.5F ? 0 : (ahead < 1.2F ? 1 : 2);
  return static_cast<int>(action) * kDistanceBands + band;
}

void Explorer::observe(int region, const Distances& predicted_m, const Frame& measured) {
  if (region < 0 || region >= kRegions) return;
  float sum = 0.0F;
  int n = 0;
  for (int i = 0; i < kSensorCount; ++i) {
    if (!measured.valid(i)) continue;
    const float e = measured.distances_m(i) - predicted_m(i);
    sum += e * e;
    ++n;
  }
  if (n == 0) return;
  const auto r = static_cast<std::size_t>(region);
  const float error = sum / static_cast<float>(n);
  if (visits_[r] == 0) {
    fast_[r] = slow_[r] = error;
  } else {
    fast_[r] += params_.progress_fast_rate * (error - fast_[r]);
    slow_[r] += params_.progress_slow_rate * (error - slow_[r]);
  }
  visits_[r] = std::min(visits_[r] + 1, 1 << 30);
}

float Explorer::progress(int region) const {
  const auto r = static_cast<std::size_t>(region);
  // A region never tried is the most promising of all (novelty).
  if (visits_[r] == 0) return std::numeric_limits<float>::infinity();
  return slow_[r] - fast_[r];
}

void Explorer::take(Plan& plan, int candidate) const {
  const auto c = static_cast<std::size_t>(candidate);
  plan.action = kAllActions[c];
  plan.motors = plan.candidates[c];
  plan.predicted_next_m = plan.predicted_m[c];
  plan.predicted_total = plan.action_totals[c];
}

void Explorer::babble(Plan& plan, const Frame& last, const Clearance& room, const SafetyParams& safety, Rng& rng) {
  if (rng.uniform() < params_.babble_flip_probability) babble_direction_ = -babble_direction_;
  // A uniform step with the given standard deviation (sqrt 3 x half-width).
  constexpr float kUniformSd = 1.7320508F;
  babble_turn_ =
      std::clamp(0.8F * babble_turn_ + params_.babble_turn_sd * kUniformSd * rng.uniform(-1.0F, 1.0F), -1.0F, 1.0F);
  MotorState m{babble_direction_ * params_.babble_speed, babble_turn_};
  const float ahead = std::min(last.distances_m(kFrontRight), last.distances_m(kFrontLeft));
  if (ahead < params_.babble_reverse_below_m) {
    m = {-params_.babble_speed, 0.0F};
  } else if (ahead < params_.babble_turn_away_below_m && m.forward > 0.0F) {
    // Turn on the spot towards the side that sees more room (positive
    // turn turns right: sonars 1-2 are the right side).
    const float right = last.distances_m(1) + last.distances_m(2);
    const float left = last.distances_m(5) + last.distances_m(6);
    m = {0.0F, right > left ? 1.0F : -1.0F};
  }
  plan.action = Action::hold;  // not one of the five: the record carries the motors
  plan.motors = govern(m, room, safety);
  plan.predicted_next_m = last.distances_m;
  plan.predicted_total = 0.0F;
}

bool Explorer::choose(Plan& plan, const Frame& last, const Clearance& room, const SafetyParams& safety, Rng& rng) {
  if (!plan.explored) return true;
  switch (params_.kind) {
    case ExplorationKind::uniform: return true;
    case ExplorationKind::babble: babble(plan, last, room, safety, rng); return false;
    case ExplorationKind::progress:
    case ExplorationKind::disagreement: break;
  }
  if (rng.uniform() < params_.uniform_floor) {
    take(plan, pick_uniform(rng));
    return true;
  }
  // The best by the strategy's score; ties (all spreads zero with one
  // model, regions equally promising) broken at random, so a strategy
  // without information falls back to the thesis's uniform draw.
  std::array<float, kActionCount> score{};
  for (int a = 0; a < kActionCount; ++a) {
    const auto s = static_cast<std::size_t>(a);
    score[s] =
        params_.kind == ExplorationKind::disagreement ? plan.spread_m[s] : progress(region(last, kAllActions[s]));
  }
  const float best = *std::max_element(score.begin(), score.end());
  int ties = 0;
  for (float v : score) ties += v == best ? 1 : 0;
  int nth = static_cast<int>(rng.below(static_cast<std::uint32_t>(std::max(ties, 1))));
  for (int a = 0; a < kActionCount; ++a) {
    if (score[static_cast<std::size_t>(a)] == best && nth-- == 0) {
      take(plan, a);
      break;
    }
  }
  return true;
}

}  // namespace corvid
