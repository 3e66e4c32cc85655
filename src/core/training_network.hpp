// The trainer's network (trainer.cpp): an I-H-8 network's parameters in
// one vector and the chunked forward and backward passes over a set of
// pairs, apart from the RPROP rule and the selection that drive them.
#pragma once

#include "corvid/encoding.hpp"
#include "corvid/forward_model.hpp"
#include "corvid/metrics.hpp"
#include "corvid/rng.hpp"
#include "corvid/trainer.hpp"

#include <algorithm>
#include <cmath>

namespace corvid::training {

// All parameters of an I-H-8 network in one vector, so one vectorised
// expression performs the RPROP update. Layout: W1 (H x I, column-major),
// b1 (H), W2 (8 x H, column-major), b2 (8). I is the pairs' input layout's
// (22 for the thesis's).
struct Layout {
  int h;
  InputLayout inputs;
  Eigen::Index in() const { return inputs.input_size(); }
  Eigen::Index w1() const { return 0; }
  Eigen::Index b1() const { return static_cast<Eigen::Index>(h) * in(); }
  Eigen::Index w2() const { return b1() + h; }
  Eigen::Index b2() const { return w2() + static_cast<Eigen::Index>(kOutputSize) * h; }
  Eigen::Index size() const { return b2() + kOutputSize; }
};

using MapM = Eigen::Map<Eigen::MatrixXf>;
using MapV = Eigen::Map<Eigen::VectorXf>;
using CMapM = Eigen::Map<const Eigen::MatrixXf>;
using CMapV = Eigen::Map<const Eigen::VectorXf>;

// A pass works a chunk of kPassChunkPairs at a time (trainer.hpp): a run
// allocates only at its start, and its activation buffers do not grow
// with the set: full-batch activations of 20000 pairs at 16 hidden were
// 3.8 MB, and corvidd locks every page the heap touches (issue #13). A set
// of at most one chunk is one full-batch pass; more pairs add up per chunk.
inline constexpr Eigen::Index kChunk = kPassChunkPairs;

struct PassResult {
  double mse = 0.0;
  double loss = 0.0;                // the training loss summed (trainer.hpp), only with a gradient
  double direction_accuracy = 0.0;  // only when asked for
};

// Forward and backward passes over one set of pairs, the one it is made
// for. The pairs' inputs and targets are gathered out of the view once
// when they are at most `resident_pairs` (or one chunk), else a chunk at
// a time in every pass: the gather is a random read of the Dataset and
// cost a fifth of a pass. Either way the chunks hold the same pairs in
// the same order, so the sums are the same bit for bit.
class Network {
 public:
  Network(const Layout& layout, const PairView& pairs, Eigen::Index resident_pairs, const Loss& loss = {})
      : layout_(layout),
        loss_(loss.kind),
        delta_(loss.huber_delta_m / kOutputChangeScale_m),
        pairs_(pairs),
        resident_(pairs.size() <= std::max(kChunk, resident_pairs)),
        masked_(loss.skip_no_echo && pairs.data().has_echoed()),
        inputs_(layout.in(), resident_ ? pairs.size() : kChunk),
        targets_(kOutputSize, resident_ ? pairs.size() : kChunk),
        echoed_(kOutputSize, masked_ ? (resident_ ? pairs.size() : kChunk) : 0),
        hidden_(layout.h, std::min(pairs.size(), kChunk)),
        output_(kOutputSize, std::min(pairs.size(), kChunk)),
        delta_out_(kOutputSize, std::min(pairs.size(), kChunk)),
        delta_hidden_(layout.h, std::min(pairs.size(), kChunk)) {
    if (resident_) gather(0, pairs.size());
  }

  // Mean squared error on the pairs' targets; fills the gradient (summed
  // over the pairs) and the direction accuracy when asked.
  PassResult pass(const Eigen::VectorXf& theta, Eigen::VectorXf* gradient, bool direction = false) {
    const int h = layout_.h;
    const Eigen::Index in = layout_.in();
    const CMapM w1(theta.data() + layout_.w1(), h, in);
    const CMapV b1(theta.data() + layout_.b1(), h);
    const CMapM w2(theta.data() + layout_.w2(), kOutputSize, h);
    const CMapV b2(theta.data() + layout_.b2(), kOutputSize);
    const Eigen::Index n = pairs_.size();
    double squared = 0.0;
    double right = 0.0;
    double loss = 0.0;
    for (Eigen::Index start = 0; start < n; start += kChunk) {
      const Eigen::Index m = std::min(kChunk, n - start);
      if (!resident_) gather(start, m);
      const Eigen::Index first = resident_ ? start : 0;
      auto inputs = inputs_.middleCols(first, m);
      auto targets = targets_.middleCols(first, m);
      auto echoed = echoed_.middleCols(masked_ ? first : 0, masked_ ? m : 0);
      auto hidden = hidden_.leftCols(m);
      auto output = output_.leftCols(m);
      auto delta_out = delta_out_.leftCols(m);
      auto delta_hidden = delta_hidden_.leftCols(m);
      // The bias first, the product added to it: the same sum as adding
      // the bias after, without Eigen zeroing the block for `=`.
      hidden.colwise() = b1;
      hidden.noalias() += w1 * inputs;
      hidden = hidden.array().tanh();
      output.colwise() = b2;
      output.noalias() += w2 * hidden;
      output = output.array().tanh();
      delta_out = output - targets;
      const double chunk_squared = static_cast<double>(delta_out.squaredNorm());
      squared += chunk_squared;
      if (direction) right += direction_agreements(output, targets);
      if (gradient == nullptr) continue;
      if (masked_) delta_out.array() *= echoed.array();
      if (loss_ != LossKind::squared) {
        loss += robust_loss(delta_out);
      } else {
        loss += 0.5 * (masked_ ? static_cast<double>(delta_out.squaredNorm()) : chunk_squared);
      }
      delta_out.array() *= 1.0F - output.array().square();
      delta_hidden.noalias() = w2.transpose() * delta_out;
      delta_hidden.array() *= 1.0F - hidden.array().square();
      MapM gw1(gradient->data() + layout_.w1(), h, in);
      MapV gb1(gradient->data() + layout_.b1(), h);
      MapM gw2(gradient->data() + layout_.w2(), kOutputSize, h);
      MapV gb2(gradient->data() + layout_.b2(), kOutputSize);
      if (start == 0) {
        gw1.noalias() = delta_hidden * inputs.transpose();
        gb1 = delta_hidden.rowwise().sum();
        gw2.noalias() = delta_out * hidden.transpose();
        gb2 = delta_out.rowwise().sum();
      } else {
        gw1.noalias() += delta_hidden * inputs.transpose();
        gb1 += delta_hidden.rowwise().sum();
        gw2.noalias() += delta_out * hidden.transpose();
        gb2 += delta_out.rowwise().sum();
      }
    }
    const double count = static_cast<double>(n) * kOutputSize;
    return {squared / count, loss, direction ? right / count : 0.0};
  }

 private:
  // The Huber or absolute loss of the errors `e` (output - target),
  // summed; `e` becomes its derivative by the output (the squared loss's
  // is `e` itself).
  template <typename Errors>
  double robust_loss(Errors&& e) const {
    const auto a = e.array().abs();
    if (loss_ == LossKind::absolute) {
      const double sum = static_cast<double>(a.sum());
      e = e.array().sign().matrix();
      return sum;
    }
    const double sum = static_cast<double>((a <= delta_).select(0.5F * a.square(), delta_ * (a - 0.5F * delta_)).sum());
    e = e.array().cwiseMax(-delta_).cwiseMin(delta_).matrix();
    return sum;
  }

  // The view's pairs first..first+m-1 into the buffers: from column
  // `first` when all are kept, else from column 0.
  void gather(Eigen::Index first, Eigen::Index m) {
    const Eigen::Index to = resident_ ? first : 0;
    for (Eigen::Index i = 0; i < m; ++i) {
      const Eigen::Index c = pairs_.column(first + i);
      inputs_.col(to + i) = pairs_.data().inputs.col(c).head(layout_.in());
      targets_.col(to + i) = pairs_.data().targets.col(c);
      if (masked_) echoed_.col(to + i) = pairs_.data().echoed.col(c).cast<float>();
    }
  }

  Layout layout_;
  LossKind loss_;
  float delta_;  // Huber's, in output units
  PairView pairs_;
  bool resident_;
  bool masked_;  // the no-echo outputs left out of the loss
  Eigen::MatrixXf inputs_, targets_, echoed_, hidden_, output_, delta_out_, delta_hidden_;
};

inline ForwardModel to_model(const Layout& layout, const Eigen::VectorXf& theta) {
  ForwardModel model(layout.h, layout.inputs);
  model.input_weights().topLeftCorner(layout.h, layout.in()) = CMapM(theta.data() + layout.w1(), layout.h, layout.in());
  model.hidden_bias().head(layout.h) = CMapV(theta.data() + layout.b1(), layout.h);
  model.output_weights().leftCols(layout.h) = CMapM(theta.data() + layout.w2(), kOutputSize, layout.h);
  model.output_bias() = CMapV(theta.data() + layout.b2(), kOutputSize);
  return model;
}

// The model's weights in the parameter layout (to_model's inverse).
inline Eigen::VectorXf from_model(const Layout& layout, const ForwardModel& model) {
  Eigen::VectorXf theta(layout.size());
  MapM(theta.data() + layout.w1(), layout.h, layout.in()) = model.input_weights().topLeftCorner(layout.h, layout.in());
  MapV(theta.data() + layout.b1(), layout.h) = model.hidden_bias().head(layout.h);
  MapM(theta.data() + layout.w2(), kOutputSize, layout.h) = model.output_weights().leftCols(layout.h);
  MapV(theta.data() + layout.b2(), kOutputSize) = model.output_bias();
  return theta;
}

// Uniform weights: the hidden layer scaled by fan-in (LeCun), so tanh units
// start in their linear range; the output layer small (+-0.2), so the
// untrained network predicts changes near zero. On the benchmark pairs a
// fan-in-scaled output layer ended 20 % higher in error after 500 epochs.
inline Eigen::VectorXf initial_weights(const Layout& layout, std::uint64_t seed) {
  Rng rng(seed);
  Eigen::VectorXf theta(layout.size());
  const float r1 = std::sqrt(3.0F / static_cast<float>(layout.in() + 1));
  const float r2 = 0.2F;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    const bool first_layer = i < layout.w2();
    const float r = first_layer ? r1 : r2;
    theta(i) = rng.uniform(-r, r);
  }
  return theta;
}

inline double criterion_error(Criterion c, const PassResult& pass) {
  return c == Criterion::mse ? pass.mse : 1.0 - pass.direction_accuracy;
}

}  // namespace corvid::training
