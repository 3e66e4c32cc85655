#include "corvid/taught_goal.hpp"

#include "corvid/reward.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace corvid {

namespace {

Distances capped(const Distances& d) {
  return d.cwiseMax(0.0F).cwiseMin(kTaughtRangeCap_m);
}

bool usable(SensorStatus s) {
  return carries_distance(s) || s == SensorStatus::no_echo;
}

}  // namespace

const char* TaughtGoal::name_error(std::string_view name) {
  if (name.empty()) return "a taught goal needs a name";
  if (name.size() > kMaxTaughtNameLength) return "a taught goal's name has at most 31 characters";
  for (char c : name) {
    const bool allowed = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!allowed) return "a taught goal's name has only a-z, 0-9, '_' and '-'";
  }
  if (goal_from_string(name) || name == to_string(Goal::taught)) return "that name is a programmed goal's";
  // corvidctl goal's own words.
  if (name == "teach" || name == "list" || name == "forget") return "teach, list and forget are corvidctl goal's words";
  return nullptr;
}

TaughtGoal::TaughtGoal(std::string_view name) {
  if (const char* why = name_error(name)) throw std::invalid_argument(why);
  std::copy(name.begin(), name.end(), name_.begin());
}

Status TaughtGoal::teach(const Frame* frames, int count) {
  if (count <= 0) return Error{"teaching needs at least one frame"};
  Distances sum = Distances::Zero(), squares = Distances::Zero();
  std::array<int, kSensorCount> n{};
  for (int f = 0; f < count; ++f) {
    const Frame& frame = frames[f];
    for (int i = 0; i < kSensorCount; ++i) {
      const SensorStatus s = frame.status[static_cast<std::size_t>(i)];
      if (!usable(s)) continue;
      const float d = s == SensorStatus::no_echo ? kTaughtRangeCap_m : capped(frame.distances_m)(i);
      sum(i) += d;
      squares(i) += d * d;
      ++n[static_cast<std::size_t>(i)];
    }
  }
  TaughtExample e;
  e.frames = count;
  for (int i = 0; i < kSensorCount; ++i) {
    const int k = n[static_cast<std::size_t>(i)];
    if (k == 0)
      return Error{"sonar " + std::to_string(i) + " gave no reading in the " + std::to_string(count) +
                   " frames taught (it must read ok, below minimum or no echo)"};
    e.mean_m(i) = sum(i) / static_cast<float>(k);
    e.spread_m(i) = std::sqrt(std::max(0.0F, squares(i) / static_cast<float>(k) - e.mean_m(i) * e.mean_m(i)));
  }
  return add(e);
}

Status TaughtGoal::add(const TaughtExample& example) {
  if (count_ >= kMaxTaughtExamples) {
    return Error{"goal " + std::string(name()) + " has its " + std::to_string(kMaxTaughtExamples) +
                 " examples already: forget it and teach it again"};
  }
  if (example.frames <= 0) return Error{"an example needs at least one frame"};
  const bool finite = example.mean_m.allFinite() && example.spread_m.allFinite();
  if (!finite || (example.mean_m.array() < 0.0F).any() || (example.mean_m.array() > kTaughtRangeCap_m).any() ||
      (example.spread_m.array() < 0.0F).any()) {
    return Error{"an example's readings must lie in [0, 2.5] m, and its spreads be >= 0"};
  }
  examples_[static_cast<std::size_t>(count_++)] = example;
  update_weights();
  return success();
}

void TaughtGoal::update_weights() {
  // The pooled spread of every frame taught, about the mean of them all:
  // the examples' own jitter and how far they lie apart.
  float frames = 0.0F;
  Distances grand = Distances::Zero();
  for (int k = 0; k < count_; ++k) {
    const auto n = static_cast<float>(examples_[static_cast<std::size_t>(k)].frames);
    grand += n * examples_[static_cast<std::size_t>(k)].mean_m;
    frames += n;
  }
  grand /= frames;
  Distances variance = Distances::Zero();
  for (int k = 0; k < count_; ++k) {
    const TaughtExample& e = examples_[static_cast<std::size_t>(k)];
    variance += static_cast<float>(e.frames) * (e.spread_m.cwiseAbs2() + (e.mean_m - grand).cwiseAbs2());
  }
  const Distances inverse = ((variance / frames).cwiseSqrt().array() + kTaughtSpreadFloor_m).inverse().matrix();
  weights_ = inverse / inverse.sum();
}

float TaughtGoal::distance_to(const TaughtExample& e, const Distances& d) const {
  return weights_.dot((d - e.mean_m).cwiseAbs());
}

int TaughtGoal::nearest(const Distances& distances_m) const {
  const Distances d = capped(distances_m);
  int best = -1;
  float best_distance = std::numeric_limits<float>::infinity();
  for (int k = 0; k < count_; ++k) {
    const float distance = distance_to(examples_[static_cast<std::size_t>(k)], d);
    if (distance < best_distance) {
      best_distance = distance;
      best = k;
    }
  }
  return best;
}

float TaughtGoal::reward(const Distances& distances_m) const {
  // A model that predicts no number scores none, as the programmed goals do.
  if (!distances_m.allFinite()) return std::numeric_limits<float>::quiet_NaN();
  const int k = nearest(distances_m);
  if (k < 0) return -kTaughtRangeCap_m;
  return -distance_to(examples_[static_cast<std::size_t>(k)], capped(distances_m));
}

int TaughtGoals::index_of(std::string_view name) const {
  for (int i = 0; i < count_; ++i) {
    if (goals_[static_cast<std::size_t>(i)].name() == name) return i;
  }
  return -1;
}

const TaughtGoal* TaughtGoals::find(std::string_view name) const {
  const int i = index_of(name);
  return i < 0 ? nullptr : &goals_[static_cast<std::size_t>(i)];
}

Result<TaughtGoal*> TaughtGoals::find_or_add(std::string_view name) {
  if (const int i = index_of(name); i >= 0) return &goals_[static_cast<std::size_t>(i)];
  if (const char* why = TaughtGoal::name_error(name)) return Error{why};
  if (count_ >= kMaxTaughtGoals) {
    return Error{"there are " + std::to_string(kMaxTaughtGoals) + " taught goals already: forget one first"};
  }
  TaughtGoal& goal = goals_[static_cast<std::size_t>(count_++)];
  goal = TaughtGoal(name);
  return &goal;
}

bool TaughtGoals::forget(std::string_view name) {
  const int i = index_of(name);
  if (i < 0) return false;
  for (int k = i + 1; k < count_; ++k) goals_[static_cast<std::size_t>(k - 1)] = goals_[static_cast<std::size_t>(k)];
  goals_[static_cast<std::size_t>(--count_)] = TaughtGoal();
  return true;
}

}  // namespace corvid
