#include "corvid/ensemble.hpp"

#include "corvid/rng.hpp"

#include <vector>

namespace corvid {

bool ForwardEnsemble::add(const ForwardModel& member) {
  if (size_ >= kMaxEnsemble || (size_ > 0 && (member.hidden() != hidden() || member.layout() != layout())))
    return false;
  members_[static_cast<std::size_t>(size_++)] = member;
  return true;
}

ModelOutput ForwardEnsemble::predict(const LayoutInput& input) const {
  ModelOutput sum = ModelOutput::Zero();
  for (int i = 0; i < size_; ++i) sum += member(i).predict(input);
  return size_ > 0 ? ModelOutput(sum / static_cast<float>(size_)) : sum;
}

Eigen::MatrixXf ForwardEnsemble::predict_batch(const Eigen::MatrixXf& inputs, const InputLayout& encoded) const {
  Eigen::MatrixXf sum = Eigen::MatrixXf::Zero(kOutputSize, inputs.cols());
  for (int i = 0; i < size_; ++i) sum += member(i).predict_batch(inputs, encoded);
  if (size_ > 0) sum /= static_cast<float>(size_);
  return sum;
}

ForwardEnsemble train_ensemble(const ForwardModel& selected, const Dataset& data, const EnsembleParams& params,
                               const TrainControl& control) {
  ForwardEnsemble ensemble(selected);
  const Eigen::Index n = data.size();
  if (n < 4) return ensemble;
  Rng rng(params.seed);
  for (int k = 1; k < params.members && k < kMaxEnsemble; ++k) {
    std::vector<Eigen::Index> drawn;
    std::vector<bool> in_bag(static_cast<std::size_t>(n), false);
    drawn.reserve(static_cast<std::size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto pick = static_cast<Eigen::Index>(rng.below(static_cast<std::uint32_t>(n)));
      drawn.push_back(pick);
      in_bag[static_cast<std::size_t>(pick)] = true;
    }
    std::vector<Eigen::Index> out_of_bag;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!in_bag[static_cast<std::size_t>(i)]) out_of_bag.push_back(i);
    }
    if (out_of_bag.empty()) out_of_bag.push_back(drawn.front());
    TrainParams train = params.train;
    train.hidden = selected.hidden();
    train.seed = params.seed * 1009U + static_cast<std::uint64_t>(k);
    const TrainOutcome outcome = train_network(PairView(data, drawn), PairView(data, out_of_bag), train, control);
    if (outcome.cancelled) break;
    if (outcome.model.finite()) ensemble.add(outcome.model);
  }
  return ensemble;
}

}  // namespace corvid
