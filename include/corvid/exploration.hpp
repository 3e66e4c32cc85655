// How the robot chooses an action when it explores (beyond the thesis).
// The thesis draws one of the five actions uniformly; the alternatives are
// the original implementation's motor babbling, learning-progress
// (curiosity) exploration after Intelligent Adaptive Curiosity (thesis
// 3.1), and ensemble disagreement (active learning, thesis 3.2).
//
// The planner decides *whether* a step explores (epsilon) and scores every
// candidate either way; an Explorer decides *which* candidate an exploring
// step takes. No heap, no throw: it runs inside the control step.
#pragma once

#include "corvid/planner.hpp"
#include "corvid/rng.hpp"
#include "corvid/safety.hpp"
#include "corvid/types.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace corvid {

enum class ExplorationKind : std::uint8_t { uniform = 0, babble = 1, progress = 2, disagreement = 3 };
const char* to_string(ExplorationKind kind);
std::optional<ExplorationKind> exploration_from_string(std::string_view name);

struct ExplorationParams {
  ExplorationKind kind = ExplorationKind::uniform;
  // progress and disagreement: this share of exploring steps still draws
  // uniformly, so no action is ever starved of data.
  float uniform_floor = 0.2F;

  // Motor babbling with the original's obstacle reflex: a drive direction
  // that flips with this probability per step, a random walk on the turn,
  // reversing when something is nearer ahead than `reverse_below_m`,
  // turning on the spot away from it below `turn_away_below_m`.
  float babble_flip_probability = 0.01F;
  float babble_speed = 0.6F;     // fraction of full forward speed
  float babble_turn_sd = 0.25F;  // per step
  float babble_reverse_below_m = 0.25F;
  float babble_turn_away_below_m = 0.45F;

  // Learning progress: each region's prediction error (mean square, m^2)
  // followed at two rates; progress is the slow average less the fast one
  // (positive while the error falls).
  float progress_fast_rate = 0.2F;
  float progress_slow_rate = 0.04F;
};
// Every field alike: a reload that leaves them so keeps the explorer's state.
bool operator==(const ExplorationParams& a, const ExplorationParams& b);
inline bool operator!=(const ExplorationParams& a, const ExplorationParams& b) {
  return !(a == b);
}

class Explorer {
 public:
  // Regions of the sensorimotor space for learning progress: the action
  // taken x how near the nearest thing ahead is.
  static constexpr int kDistanceBands = 3;
  static constexpr int kRegions = kActionCount * kDistanceBands;

  explicit Explorer(const ExplorationParams& params = {}) : params_(params) { reset(); }
  const ExplorationParams& params() const { return params_; }
  void reset();

  static int region(const Frame& frame, Action action);

  // The last step's chosen action, made from `region`, predicted
  // `predicted_m` and the sonars then measured `measured_m`.
  void observe(int region, const Distances& predicted_m, const Frame& measured);

  // Rewrites an exploring plan's choice (plan.explored true) by the
  // strategy; uniform leaves the planner's draw. `room` governs babbling,
  // which is not one of the five candidates. Returns false when the chosen
  // motors are not a scored candidate (babble), so no prediction exists.
  bool choose(Plan& plan, const Frame& last, const Clearance& room, const SafetyParams& safety, Rng& rng);

  float progress(int region) const;

 private:
  int pick_uniform(Rng& rng) const { return static_cast<int>(rng.below(kActionCount)); }
  void take(Plan& plan, int candidate) const;
  void babble(Plan& plan, const Frame& last, const Clearance& room, const SafetyParams& safety, Rng& rng);

  ExplorationParams params_;
  std::array<float, kRegions> fast_{};
  std::array<float, kRegions> slow_{};
  std::array<int, kRegions> visits_{};
  float babble_direction_ = 1.0F;
  float babble_turn_ = 0.0F;
};

}  // namespace corvid
