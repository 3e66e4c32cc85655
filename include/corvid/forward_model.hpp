// The forward model of thesis 4.2 / 5.4.1: a one-hidden-layer perceptron
// 22 -> H -> 8 with tanh units and biases (Encog's default network), which
// predicts the change of the eight distances from two frames of history and
// a candidate motor state. Beyond the thesis, its InputLayout may add inputs
// (types.hpp); the thesis's layout is the default.
//
// Representation: weights live in fixed-size Eigen matrices of the largest
// hidden size model selection may pick and the largest layout; units beyond
// `hidden()` and input columns beyond the layout's are zero. Inference runs at a fixed size (FixedForwardModel, below),
// so it neither allocates nor does more than a packet's worth of work on the unused units.
#pragma once

#include "corvid/rng.hpp"
#include "corvid/types.hpp"

#include <Eigen/Core>

namespace corvid {

// The thesis's selection tops out at 16; past it (issue 23), up to 32.
inline constexpr int kMaxHidden = 32;
inline constexpr int kMinHidden = 1;

class ForwardModel {
 public:
  using HiddenBias = Eigen::Matrix<float, kMaxHidden, 1>;
  using OutputWeights = Eigen::Matrix<float, kOutputSize, kMaxHidden>;
  using OutputBias = Eigen::Matrix<float, kOutputSize, 1>;

  using InputWeights = Eigen::Matrix<float, kMaxHidden, kMaxInputSize>;
  // All weights zero: predicts "no change" everywhere.
  explicit ForwardModel(int hidden = 8, const InputLayout& layout = {});

  // Uniform weights in [-range, range], as an untrained network starts.
  static ForwardModel random(int hidden, Rng& rng, float range = 0.5F, const InputLayout& layout = {});

  // Model selection tries 2, 4, ..., 16 (thesis 6.1), and may grow past
  // it (select_model_growing); any size up to the fixed maximum is
  // accepted so a user can pin one.
  static bool valid_hidden(int hidden) { return hidden >= kMinHidden && hidden <= kMaxHidden; }

  int hidden() const { return hidden_; }
  const InputLayout& layout() const { return layout_; }
  int input_size() const { return layout_.input_size(); }

  // One input at a time, through FixedForwardModel (below); `input` has
  // input_size() rows (std::invalid_argument otherwise).
  ModelOutput predict(const LayoutInput& input) const;

  // Many samples at once, one per column (inputs x N -> 8 x N), for
  // training and evaluation. Pairs encoded for a richer layout serve too:
  // the second form reads this layout's rows from pairs encoded for
  // `encoded`; the first reads its first input_size() rows, the pairs'
  // layout taken to be its own (std::invalid_argument when `encoded` lacks
  // an input this layout reads). Allocates its result.
  Eigen::MatrixXf predict_batch(const Eigen::MatrixXf& inputs) const;
  Eigen::MatrixXf predict_batch(const Eigen::MatrixXf& inputs, const InputLayout& encoded) const;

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
  int parameter_count() const { return hidden_ * (input_size() + 1) + kOutputSize * (hidden_ + 1); }

  // True when every weight is finite (a NaN must never reach a motor).
  bool finite() const;

  bool operator==(const ForwardModel& other) const;
  bool operator!=(const ForwardModel& other) const { return !(*this == other); }

 private:
  int hidden_;
  InputLayout layout_;
  InputWeights w1_;
  HiddenBias b1_;
  OutputWeights w2_;
  OutputBias b2_;
};

// Inference at a hidden size fixed at compile time: the model's own,
// rounded up to a multiple of four (one SSE or NEON packet), so that each
// pass is unrolled, vectorised code and the size is dispatched once per
// plan step (with_fixed) instead of once per pass. The units beyond
// hidden() have zero weights and bias, tanh(0) = 0, and they add exact
// zeros: the outputs are those of the model's own size.
//
// The pass is split as the planner needs it: the hidden layer's input from
// the older history frame (with the bias) is shared by all children of a
// node of the search tree, the newer frame's is added once per node, and
// each of its candidates adds only its two motor inputs. A layout's change
// inputs depend on both frames and are added per node with the newer one;
// its oldest frame is the grandparent's, shared with the older frame.
inline constexpr int kHiddenPacket = 4;
using FrameInputs = Eigen::Matrix<float, kFrameInputs, 1>;

template <int P>
class FixedForwardModel {
 public:
  static_assert(P % kHiddenPacket == 0 && P >= kHiddenPacket && P <= kMaxHidden);
  static constexpr int kHidden = P;
  using Hidden = Eigen::Matrix<float, P, 1>;

  explicit FixedForwardModel(const ForwardModel& model) : model_(model) {}

  bool change_inputs() const { return model_.layout().change_inputs; }
  bool oldest_frame() const { return model_.layout().oldest_frame(); }

  // Products are lazy (coefficient-based): Eigen's default for a 4..16 x 10
  // block is its general matrix-vector kernel, whose set-up costs several
  // times the arithmetic at this size.
  template <typename Inputs>
  Hidden older(const Eigen::MatrixBase<Inputs>& x) const {
    return model_.input_weights().template block<P, kFrameInputs>(0, 0).lazyProduct(x) +
           model_.hidden_bias().template head<P>();
  }
  template <typename Inputs>
  Hidden newer(const Eigen::MatrixBase<Inputs>& x) const {
    return model_.input_weights().template block<P, kFrameInputs>(0, kFrameInputs).lazyProduct(x);
  }
  template <typename Inputs>
  Hidden change(const Eigen::MatrixBase<Inputs>& x) const {
    return model_.input_weights().template block<P, kChangeInputs>(0, kChangeOffset).lazyProduct(x);
  }
  template <typename Inputs>
  Hidden oldest(const Eigen::MatrixBase<Inputs>& x) const {
    return model_.input_weights().template block<P, kFrameInputs>(0, model_.layout().oldest_offset()).lazyProduct(x);
  }
  ModelOutput predict_from(const Hidden& history, MotorState candidate) const {
    const auto& w1 = model_.input_weights();
    const Hidden h = (history + w1.template block<P, 1>(0, kInputSize - 2) * candidate.forward +
                      w1.template block<P, 1>(0, kInputSize - 1) * candidate.turn)
                         .array()
                         .tanh()
                         .matrix();
    return (model_.output_weights().template leftCols<P>().lazyProduct(h) + model_.output_bias())
        .array()
        .tanh()
        .matrix();
  }
  template <typename Input>
  ModelOutput predict(const Input& input) const {
    Hidden history =
        older(input.template head<kFrameInputs>()) + newer(input.template segment<kFrameInputs>(kFrameInputs));
    if (change_inputs()) history += change(input.template segment<kChangeInputs>(kChangeOffset));
    if (oldest_frame()) history += oldest(input.template segment<kFrameInputs>(model_.layout().oldest_offset()));
    return predict_from(history, {input(kInputSize - 2), input(kInputSize - 1)});
  }

 private:
  const ForwardModel& model_;
};

// f(FixedForwardModel<P>(model)) for the model's padded size P.
template <typename F>
decltype(auto) with_fixed(const ForwardModel& model, F&& f) {
  switch ((model.hidden() + kHiddenPacket - 1) / kHiddenPacket) {
    case 1: return f(FixedForwardModel<4>(model));
    case 2: return f(FixedForwardModel<8>(model));
    case 3: return f(FixedForwardModel<12>(model));
    case 4: return f(FixedForwardModel<16>(model));
    // Past the thesis's sizes, two packets a step: fewer instantiations of
    // the search, and a few zero units more.
    case 5:
    case 6: return f(FixedForwardModel<24>(model));
    default: return f(FixedForwardModel<32>(model));
  }
}

}  // namespace corvid
