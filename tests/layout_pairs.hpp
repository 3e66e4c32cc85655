// Hand-made training pairs for the input options beyond the thesis (issue
// 23): random inputs in a layout whose targets only some of them show, and
// a network trained on them, to see that it reads those inputs.
#pragma once

#include "corvid/dataset.hpp"
#include "corvid/encoding.hpp"
#include "corvid/metrics.hpp"
#include "corvid/trainer.hpp"

#include <vector>

namespace corvid::test {

// `n` pairs of inputs uniform in [-1, 1] whose targets are 0.8 x the eight
// inputs from row `shown` on.
inline Dataset pairs_shown_by(const InputLayout& layout, int shown, Eigen::Index n, std::uint64_t seed) {
  Rng rng(seed);
  Dataset d;
  d.layout = layout;
  d.inputs.resize(layout.input_size(), n);
  d.targets.resize(kOutputSize, n);
  d.changes_m.resize(kOutputSize, n);
  for (Eigen::Index c = 0; c < n; ++c) {
    for (int r = 0; r < layout.input_size(); ++r) d.inputs(r, c) = rng.uniform(-1.0F, 1.0F);
    for (int o = 0; o < kOutputSize; ++o) {
      d.targets(o, c) = 0.8F * d.inputs(shown + o, c);
      d.changes_m(o, c) = d.targets(o, c) * kOutputChangeScale_m;
    }
  }
  return d;
}

struct ShownByTraining {
  TrainOutcome outcome;
  // Validation direction accuracy with the input weights of the columns
  // the targets follow set to zero: the model guessing.
  double blind_accuracy = 0.0;
};

// 8 hidden units, 400 iterations, on three pairs in four; the fourth
// validates. `first`, `count`: the input columns the targets follow.
inline ShownByTraining train_on_shown(const Dataset& d, int first, int count) {
  std::vector<Eigen::Index> train_idx, valid_idx;
  for (Eigen::Index c = 0; c < d.size(); ++c) (c % 4 == 0 ? valid_idx : train_idx).push_back(c);
  TrainParams p;
  p.hidden = 8;
  p.max_iterations = 400;
  ShownByTraining out{train_network(PairView(d, train_idx), PairView(d, valid_idx), p)};
  ForwardModel blind = out.outcome.model;
  blind.input_weights().middleCols(first, count).setZero();
  out.blind_accuracy = evaluate_model(blind, d.subset(valid_idx)).direction_accuracy;
  return out;
}

}  // namespace corvid::test
