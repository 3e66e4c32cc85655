#include "corvid/forward_model.hpp"

#include <cmath>
#include <stdexcept>

namespace corvid {

ForwardModel::ForwardModel(int hidden)
    : hidden_(hidden),
      w1_(InputWeights::Zero()),
      b1_(HiddenBias::Zero()),
      w2_(OutputWeights::Zero()),
      b2_(OutputBias::Zero()) {
  if (!valid_hidden(hidden)) {
    throw std::invalid_argument("forward model: hidden size " + std::to_string(hidden) + " is outside 1.." +
                                std::to_string(kMaxHidden));
  }
}

ForwardModel ForwardModel::random(int hidden, Rng& rng, float range) {
  ForwardModel model(hidden);
  auto fill = [&](auto& m) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      for (Eigen::Index r = 0; r < m.rows(); ++r) {
        m(r, c) = rng.uniform(-range, range);
      }
    }
  };
  fill(model.w1_);
  fill(model.b1_);
  fill(model.w2_);
  fill(model.b2_);
  model.zero_unused();
  return model;
}

void ForwardModel::zero_unused() {
  const int unused = kMaxHidden - hidden_;
  w1_.bottomRows(unused).setZero();
  b1_.tail(unused).setZero();
  w2_.rightCols(unused).setZero();
}

ModelOutput ForwardModel::predict(const ModelInput& input) const {
  return with_fixed(*this, [&](const auto& fixed) { return fixed.predict(input); });
}

Eigen::MatrixXf ForwardModel::predict_batch(const Eigen::MatrixXf& inputs) const {
  const Eigen::MatrixXf hidden =
      ((w1_.topRows(hidden_) * inputs).colwise() + b1_.head(hidden_)).array().tanh().matrix();
  return ((w2_.leftCols(hidden_) * hidden).colwise() + b2_).array().tanh().matrix();
}

bool ForwardModel::finite() const {
  return w1_.allFinite() && b1_.allFinite() && w2_.allFinite() && b2_.allFinite();
}

bool ForwardModel::operator==(const ForwardModel& other) const {
  return hidden_ == other.hidden_ && w1_ == other.w1_ && b1_ == other.b1_ && w2_ == other.w2_ && b2_ == other.b2_;
}

}  // namespace corvid
