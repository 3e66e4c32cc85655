#include "corvid/forward_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace corvid {

ForwardModel::ForwardModel(int hidden, const InputLayout& layout)
    : hidden_(hidden),
      layout_(layout),
      w1_(InputWeights::Zero()),
      b1_(HiddenBias::Zero()),
      w2_(OutputWeights::Zero()),
      b2_(OutputBias::Zero()) {
  if (!valid_hidden(hidden)) {
    throw std::invalid_argument("forward model: hidden size " + std::to_string(hidden) + " is outside 1.." +
                                std::to_string(kMaxHidden));
  }
  if (!layout.valid()) {
    throw std::invalid_argument("forward model: " + std::to_string(layout.frames) +
                                " frames of history, this build knows 2 and 3");
  }
}

ForwardModel ForwardModel::random(int hidden, Rng& rng, float range, const InputLayout& layout) {
  ForwardModel model(hidden, layout);
  auto fill = [&](auto&& m) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      for (Eigen::Index r = 0; r < m.rows(); ++r) {
        m(r, c) = rng.uniform(-range, range);
      }
    }
  };
  // First in the order of the 16 x 22 network corvid 0.1 drew, so that a
  // seed still gives the model it always gave; what a layout or a hidden
  // size beyond that adds is drawn after.
  constexpr int kLegacyHidden = 16;
  const int inputs = model.input_size();
  const int legacy = std::min(kLegacyHidden, kMaxHidden);
  fill(model.w1_.topLeftCorner(legacy, kInputSize));
  fill(model.b1_.head(legacy));
  fill(model.w2_.leftCols(legacy));
  fill(model.b2_);
  if (inputs > kInputSize) fill(model.w1_.block(0, kInputSize, legacy, inputs - kInputSize));
  if (hidden > legacy) {
    fill(model.w1_.block(legacy, 0, hidden - legacy, inputs));
    fill(model.b1_.segment(legacy, hidden - legacy));
    fill(model.w2_.block(0, legacy, kOutputSize, hidden - legacy));
  }
  model.zero_unused();
  return model;
}

void ForwardModel::zero_unused() {
  const int unused = kMaxHidden - hidden_;
  w1_.bottomRows(unused).setZero();
  w1_.rightCols(kMaxInputSize - input_size()).setZero();
  b1_.tail(unused).setZero();
  w2_.rightCols(unused).setZero();
}

ModelOutput ForwardModel::predict(const LayoutInput& input) const {
  if (input.size() != input_size()) {
    throw std::invalid_argument("forward model: " + std::to_string(input.size()) + " inputs, its layout reads " +
                                std::to_string(input_size()));
  }
  return with_fixed(*this, [&](const auto& fixed) { return fixed.predict(input); });
}

Eigen::MatrixXf ForwardModel::predict_batch(const Eigen::MatrixXf& inputs) const {
  return predict_batch(inputs, layout_);
}

Eigen::MatrixXf ForwardModel::predict_batch(const Eigen::MatrixXf& inputs, const InputLayout& encoded) const {
  if (!encoded.covers(layout_) || inputs.rows() < encoded.input_size()) {
    throw std::invalid_argument("forward model: pairs of " + std::to_string(inputs.rows()) +
                                " inputs do not carry the " + std::to_string(input_size()) + " its layout reads");
  }
  // The thesis's 22 and the change inputs are a prefix of every layout
  // that has them; the oldest frame sits after whatever `encoded` has.
  const int prefix = layout_.oldest_offset();
  Eigen::MatrixXf pre = w1_.topLeftCorner(hidden_, prefix) * inputs.topRows(prefix);
  if (layout_.oldest_frame()) {
    pre += w1_.block(0, prefix, hidden_, kFrameInputs) * inputs.middleRows(encoded.oldest_offset(), kFrameInputs);
  }
  const Eigen::MatrixXf hidden = (pre.colwise() + b1_.head(hidden_)).array().tanh().matrix();
  return ((w2_.leftCols(hidden_) * hidden).colwise() + b2_).array().tanh().matrix();
}

bool ForwardModel::finite() const {
  return w1_.allFinite() && b1_.allFinite() && w2_.allFinite() && b2_.allFinite();
}

bool ForwardModel::operator==(const ForwardModel& other) const {
  return hidden_ == other.hidden_ && layout_ == other.layout_ && w1_ == other.w1_ && b1_ == other.b1_ &&
         w2_ == other.w2_ && b2_ == other.b2_;
}

}  // namespace corvid
