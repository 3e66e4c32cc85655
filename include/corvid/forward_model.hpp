// The forward model of thesis 4.2 / 5.4.1: a one-hidden-layer perceptron
// 22 -> H -> 8 with tanh units and biases (Encog's default network), which
// predicts the change of the eight distances from two frames of history and
// a candidate motor state.
//
// Representation: weights live in fixed-size Eigen matrices of the largest
// hidden size model selection may pick (16); units beyond `hidden()` are
// zero. Inference dispatches once on H to a fixed-size instance, so it
// neither allocates nor wastes work on the unused units.
#pragma once

#include "corvid/rng.hpp"
#include "corvid/types.hpp"

#include <Eigen/Core>

namespace corvid {

inline constexpr int kMaxHidden = 16;
inline constexpr int kMinHidden = 1;

class ForwardModel {
 public:
  using InputWeights = Eigen::Matrix<float, kMaxHidden, kInputSize>;
  using HiddenBias = Eigen::Matrix<float, kMaxHidden, 1>;
  using OutputWeights = Eigen::Matrix<float, kOutputSize, kMaxHidden>;
  using OutputBias = Eigen::Matrix<float, kOutputSize, 1>;

  // All weights zero: predicts "no change" everywhere.
  explicit ForwardModel(int hidden = 8);

  // Uniform weights in [-range, range], as an untrained network starts.
  static ForwardModel random(int hidden, Rng& rng, float range = 0.5F);

  // Model selection tries 2, 4, ..., 16 (thesis 6.1); any size up to the
  // fixed maximum is accepted so a user can pin one.
  static bool valid_hidden(int hidden) { return hidden >= kMinHidden && hidden <= kMaxHidden; }

  int hidden() const { return hidden_; }

  ModelOutput predict(const ModelInput& input) const;

  // The same pass split for the planner: the 20 history inputs are the
  // same for all five candidates from one sensorimotor state, so their
  // share of the hidden layer is computed once (history_activation) and
  // each candidate only adds its two motor inputs (predict_from).
  using HistoryActivation = Eigen::Matrix<float, kMaxHidden, 1>;
  HistoryActivation history_activation(const ModelInput& input) const;
  ModelOutput predict_from(const HistoryActivation& history, MotorState candidate) const;

  // Many samples at once, one per column (22 x N -> 8 x N), for training and
  // evaluation. Allocates its result.
  Eigen::MatrixXf predict_batch(const Eigen::MatrixXf& inputs) const;

  // Raw access for training and the model file. Writers must keep units
  // beyond hidden() zero; zero_unused() restores that.
  InputWeights& input_weights() { return w1_; }
  HiddenBias& hidden_bias() { return b1_; }
  OutputWeights& output_weights() { return w2_; }
  OutputBias& output_bias() { return b2_; }
  const InputWeights& input_weights() const { return w1_; }
  const HiddenBias& hidden_bias() const { return b1_; }
  const OutputWeights& output_weights() const { return w2_; }
  const OutputBias& output_bias() const { return b2_; }
  void zero_unused();

  // Number of trainable parameters for this hidden size.
  int parameter_count() const { return hidden_ * (kInputSize + 1) + kOutputSize * (hidden_ + 1); }

  // True when every weight is finite (a NaN must never reach a motor).
  bool finite() const;

  bool operator==(const ForwardModel& other) const;
  bool operator!=(const ForwardModel& other) const { return !(*this == other); }

 private:
  template <int H>
  ModelOutput predict_fixed(const ModelInput& input) const;
  template <int H>
  HistoryActivation history_fixed(const ModelInput& input) const;
  template <int H>
  ModelOutput predict_from_fixed(const HistoryActivation& history, MotorState candidate) const;

  int hidden_;
  InputWeights w1_;
  HiddenBias b1_;
  OutputWeights w2_;
  OutputBias b2_;
};

}  // namespace corvid
