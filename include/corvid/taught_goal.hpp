// A goal shown rather than programmed (thesis 9.2's outlook): a person
// puts the robot at a good place and teaches it, and the readings there
// become examples; the reward of any readings is how near they come to the
// nearest example. Snapshot homing (Cartwright & Collett 1983), with the
// forward model the robot learned predicting the readings a path leads to.
// Fixed size throughout: the loop plans on it without allocating.
#pragma once

#include "corvid/result.hpp"
#include "corvid/types.hpp"

#include <array>
#include <string>
#include <string_view>

namespace corvid {

inline constexpr int kMaxTaughtExamples = 16;
inline constexpr int kMaxTaughtGoals = 8;
inline constexpr std::size_t kMaxTaughtNameLength = 31;
// Readings compare only up to this range. Past it a reading says "open"
// and no more: a no-echo (reported at the 6 m maximum) and a far wall are
// alike, and a no-echo's 6 m cannot outweigh the near sonars that place
// the robot.
inline constexpr float kTaughtRangeCap_m = 2.5F;
// A sonar's weight is 1 / (spread + this): the SRF02's own jitter and a
// few centimetres of placement, so that a sonar read alike in every
// example does not take all the weight.
inline constexpr float kTaughtSpreadFloor_m = 0.05F;

// One teaching: the mean and standard deviation of each sonar's reading
// over the frames taken, each capped at kTaughtRangeCap_m.
struct TaughtExample {
  Distances mean_m = Distances::Zero();
  Distances spread_m = Distances::Zero();
  int frames = 0;
};

class TaughtGoal {
 public:
  // Why `name` cannot name a taught goal (empty, longer than
  // kMaxTaughtNameLength, a character outside [a-z0-9_-], or a programmed
  // goal's name), or nullptr.
  static const char* name_error(std::string_view name);

  TaughtGoal() = default;
  // Throws std::invalid_argument for a name name_error refuses.
  explicit TaughtGoal(std::string_view name);

  std::string_view name() const { return std::string_view(name_.data()); }
  int examples() const { return count_; }
  const TaughtExample& example(int k) const { return examples_[static_cast<std::size_t>(k)]; }
  // Per sonar, summing to 1: a sonar whose reading varies over the
  // examples (a door that was open once, a person passing) matters less.
  const Distances& weights() const { return weights_; }

  // One more example from `count` frames. A reading counts when it is ok,
  // below minimum (at its minimum range) or a no-echo (at the cap); a
  // sonar that gave none in any frame refuses the teaching, as does a
  // full goal. Nothing changes on an error.
  Status teach(const Frame* frames, int count);
  // An example as stored (a file, a test); its frames must be > 0.
  Status add(const TaughtExample& example);

  // Minus the weighted mean absolute difference, in metres, between the
  // capped readings and the nearest example: 0 at an example, about -1
  // a metre off on every sonar. -kTaughtRangeCap_m with no example.
  float reward(const Distances& distances_m) const;
  // The index of the nearest example, -1 with none.
  int nearest(const Distances& distances_m) const;

 private:
  float distance_to(const TaughtExample& e, const Distances& capped) const;
  void update_weights();

  std::array<char, kMaxTaughtNameLength + 1> name_{};
  std::array<TaughtExample, kMaxTaughtExamples> examples_{};
  int count_ = 0;
  Distances weights_ = Distances::Constant(1.0F / kSensorCount);
};

// The goals a robot was taught, by name: what corvidd keeps in its state
// directory (taught_goals_file.hpp).
class TaughtGoals {
 public:
  int size() const { return count_; }
  const TaughtGoal& at(int i) const { return goals_[static_cast<std::size_t>(i)]; }
  const TaughtGoal* find(std::string_view name) const;
  // The goal of that name, added without examples if there is none (an
  // error when its name is refused or kMaxTaughtGoals exist).
  Result<TaughtGoal*> find_or_add(std::string_view name);
  // False when there is no such goal.
  bool forget(std::string_view name);

 private:
  int index_of(std::string_view name) const;  // -1: none

  std::array<TaughtGoal, kMaxTaughtGoals> goals_{};
  int count_ = 0;
};

}  // namespace corvid
