// An ensemble of forward models (beyond the thesis): K networks of one
// hidden size and input layout, each trained on its own bootstrap resample of the pairs.
// The planner plans on their mean; where they disagree the model does not
// know, which the planner can avoid (a risk-averse leaf score, as PETS
// does) and exploration can seek out (active learning, thesis 3.2).
//
// Fixed capacity, so a loop-owned copy never touches the heap.
#pragma once

#include "corvid/dataset.hpp"
#include "corvid/forward_model.hpp"
#include "corvid/trainer.hpp"

#include <array>
#include <cstdint>

namespace corvid {

inline constexpr int kMaxEnsemble = 8;

class ForwardEnsemble {
 public:
  ForwardEnsemble() = default;
  explicit ForwardEnsemble(const ForwardModel& single) { add(single); }

  // False (and nothing changes) when full or the hidden size or the input
  // layout differs.
  bool add(const ForwardModel& member);
  int size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const ForwardModel& member(int i) const { return members_[static_cast<std::size_t>(i)]; }
  int hidden() const { return size_ > 0 ? members_[0].hidden() : 0; }
  InputLayout layout() const { return size_ > 0 ? members_[0].layout() : InputLayout{}; }

  // The members' mean output, for training metrics and tools (the planner
  // uses the split pass of its engine instead).
  ModelOutput predict(const LayoutInput& input) const;
  // Pairs encoded for `encoded`, which carries the members' inputs.
  Eigen::MatrixXf predict_batch(const Eigen::MatrixXf& inputs, const InputLayout& encoded) const;

 private:
  std::array<ForwardModel, kMaxEnsemble> members_;
  int size_ = 0;
};

struct EnsembleParams {
  int members = 1;  // 1: the thesis's single model
  // Members beyond the first are trained by this, at the selected model's
  // hidden size, each on a bootstrap resample and validated on the pairs
  // its resample left out (about 37 %).
  TrainParams train;
  std::uint64_t seed = 1;
};

// `selected` (the model selection's winner) is the first member; the rest
// are trained as EnsembleParams says. Cost: members - 1 trainings of one
// hidden size, against the selection's sizes x restarts.
ForwardEnsemble train_ensemble(const ForwardModel& selected, const Dataset& data, const EnsembleParams& params,
                               const TrainControl& control = {});

}  // namespace corvid
