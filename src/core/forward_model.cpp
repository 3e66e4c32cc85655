#include "corvid/forward_model.hpp"

#include <cmath>
#include <stdexcept>
#include <type_traits>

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

template <int H>
ModelOutput ForwardModel::predict_fixed(const ModelInput& input) const {
  const Eigen::Matrix<float, H, 1> h =
      (w1_.template topRows<H>() * input + b1_.template head<H>()).array().tanh().matrix();
  return (w2_.template leftCols<H>() * h + b2_).array().tanh().matrix();
}

namespace {
constexpr int kHistoryInputs = kInputSize - 2;
}  // namespace

template <int H>
ForwardModel::HistoryActivation ForwardModel::history_fixed(const ModelInput& input) const {
  HistoryActivation a = HistoryActivation::Zero();
  a.template head<H>() =
      w1_.template block<H, kHistoryInputs>(0, 0) * input.template head<kHistoryInputs>() + b1_.template head<H>();
  return a;
}

template <int H>
ModelOutput ForwardModel::predict_from_fixed(const HistoryActivation& history, MotorState candidate) const {
  const Eigen::Matrix<float, H, 1> h =
      (history.template head<H>() + w1_.template block<H, 1>(0, kHistoryInputs) * candidate.forward +
       w1_.template block<H, 1>(0, kHistoryInputs + 1) * candidate.turn)
          .array()
          .tanh()
          .matrix();
  return (w2_.template leftCols<H>() * h + b2_).array().tanh().matrix();
}

// Calls f with std::integral_constant<int, H>: one switch per call, and
// each case a fully fixed-size, unrolled computation.
namespace {
template <typename F>
auto dispatch_hidden(int hidden, F&& f) {
  switch (hidden) {
    case 1: return f(std::integral_constant<int, 1>{});
    case 2: return f(std::integral_constant<int, 2>{});
    case 3: return f(std::integral_constant<int, 3>{});
    case 4: return f(std::integral_constant<int, 4>{});
    case 5: return f(std::integral_constant<int, 5>{});
    case 6: return f(std::integral_constant<int, 6>{});
    case 7: return f(std::integral_constant<int, 7>{});
    case 8: return f(std::integral_constant<int, 8>{});
    case 9: return f(std::integral_constant<int, 9>{});
    case 10: return f(std::integral_constant<int, 10>{});
    case 11: return f(std::integral_constant<int, 11>{});
    case 12: return f(std::integral_constant<int, 12>{});
    case 13: return f(std::integral_constant<int, 13>{});
    case 14: return f(std::integral_constant<int, 14>{});
    case 15: return f(std::integral_constant<int, 15>{});
    default: return f(std::integral_constant<int, 16>{});
  }
}
}  // namespace

ForwardModel::HistoryActivation ForwardModel::history_activation(const ModelInput& input) const {
  return dispatch_hidden(hidden_, [&](auto h) { return history_fixed<decltype(h)::value>(input); });
}

ModelOutput ForwardModel::predict_from(const HistoryActivation& history, MotorState candidate) const {
  return dispatch_hidden(hidden_, [&](auto h) { return predict_from_fixed<decltype(h)::value>(history, candidate); });
}

ModelOutput ForwardModel::predict(const ModelInput& input) const {
  return dispatch_hidden(hidden_, [&](auto h) { return predict_fixed<decltype(h)::value>(input); });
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
