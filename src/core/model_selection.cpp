// The thesis's model selection over hidden sizes, and a warm start from the
// model in use: both split the pairs the same way and train with
// train_network (trainer.cpp).
#include "corvid/trainer.hpp"

#include "corvid/rng.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>

namespace corvid {
namespace {

// A pair's side by its timestamp alone: validation when the hash, as a
// share of 2^64, falls under the validation fraction.
bool validation_side(std::int64_t timestamp_ms, double validation_fraction) {
  constexpr double kTwoTo64 = 18446744073709551616.0;
  const std::uint64_t h = splitmix64(static_cast<std::uint64_t>(timestamp_ms) ^ 0x5EEDC0DE5EEDC0DEULL);
  return static_cast<double>(h) < validation_fraction * kTwoTo64;
}

// One training's row of the selection table.
SelectionEntry entry_of(const TrainParams& trained, int restart, const TrainOutcome& run) {
  return {trained.hidden,     restart,  trained.seed,         run.iterations,
          run.best_iteration, run.stop, run.validation_error, run.validation_direction_accuracy,
          run.validation_mse};
}

}  // namespace

// A seeded shuffle of the pairs, the last validation_fraction of it held
// out: the same seed gives the same split, so errors of runs compare. Or,
// stable_split, each pair's side by its timestamp (a set with one side
// empty, a handful of pairs, falls back to the shuffle).
Result<PairSplit> split_pairs(const Dataset& data, const SelectionParams& params) {
  const auto n = static_cast<std::size_t>(data.size());
  if (n < params.min_pairs) {
    return Error{"too few usable training pairs: " + std::to_string(n) + ", need at least " +
                 std::to_string(params.min_pairs)};
  }
  if (!(params.validation_fraction > 0.0 && params.validation_fraction < 1.0)) {
    return Error{"validation fraction must be between 0 and 1"};
  }
  if (params.stable_split && data.last_timestamp_ms.size() == n) {
    PairSplit split;
    for (std::size_t i = 0; i < n; ++i) {
      (validation_side(data.last_timestamp_ms[i], params.validation_fraction) ? split.validation : split.train)
          .push_back(static_cast<Eigen::Index>(i));
    }
    if (!split.train.empty() && !split.validation.empty()) return split;
  }
  const auto order = shuffled_indices(data.size(), params.seed);
  auto validation_count = static_cast<std::size_t>(std::lround(params.validation_fraction * static_cast<double>(n)));
  validation_count = std::clamp<std::size_t>(validation_count, 1, n - 1);
  const auto cut = order.end() - static_cast<std::ptrdiff_t>(validation_count);
  return PairSplit{{order.begin(), cut}, {cut, order.end()}};
}

std::vector<Eigen::Index> shuffled_indices(Eigen::Index n, std::uint64_t seed) {
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  Rng rng(seed);
  for (std::size_t i = order.size(); i > 1; --i) {
    const std::size_t j = rng.below(static_cast<std::uint32_t>(i));
    std::swap(order[i - 1], order[j]);
  }
  return order;
}

Result<SelectionResult> select_model(const Dataset& data, const SelectionParams& params, const TrainControl& control) {
  if (params.hidden_sizes.empty() || params.restarts < 1) {
    return Error{"model selection needs at least one hidden size and one restart"};
  }
  for (int h : params.hidden_sizes) {
    if (!ForwardModel::valid_hidden(h)) {
      return Error{"hidden size " + std::to_string(h) + " is outside 1.." + std::to_string(kMaxHidden)};
    }
  }
  auto split = split_pairs(data, params);
  if (!split) return Error{split.error()};
  // Views, not copies: the pairs are read in place (issue #13).
  const PairView train(data, split->train);
  const PairView validation(data, split->validation);

  // Every training first, each into its own slot (the order and the
  // threads they ran on do not matter), then the table in the grid's order.
  struct Slot {
    TrainParams params;
    TrainOutcome run;
    bool ran = false;
  };
  const int runs = static_cast<int>(params.hidden_sizes.size()) * params.restarts;
  std::vector<Slot> slots(static_cast<std::size_t>(runs));
  const std::function<void(int)> train_one = [&](int i) {
    if (control.cancelled()) return;
    Slot& slot = slots[static_cast<std::size_t>(i)];
    slot.params = params.train;
    slot.params.hidden = params.hidden_sizes[static_cast<std::size_t>(i / params.restarts)];
    slot.params.seed = params.seed * 1000003ULL + static_cast<std::uint64_t>(i);
    TrainProgress where;
    where.run = i;
    where.runs = runs;
    slot.run = train_network(train, validation, slot.params, control, where);
    slot.ran = true;
  };
  if (control.parallel) {
    control.parallel(runs, train_one);
  } else {
    for (int i = 0; i < runs; ++i) train_one(i);
  }

  SelectionResult result;
  result.train_pairs = train.size();
  result.validation_pairs = validation.size();
  double best_error = std::numeric_limits<double>::infinity();
  for (int i = 0; i < runs; ++i) {
    const Slot& slot = slots[static_cast<std::size_t>(i)];
    // A selection cancelled part way keeps what finished before it.
    if (!slot.ran) {
      result.cancelled = true;
      break;
    }
    result.table.push_back(entry_of(slot.params, i % params.restarts, slot.run));
    if (slot.run.cancelled) {
      result.cancelled = true;
      break;
    }
    if (slot.run.validation_error < best_error && slot.run.model.finite()) {
      best_error = slot.run.validation_error;
      result.model = slot.run.model;
      result.best_index = result.table.size() - 1;
    }
  }
  if (!std::isfinite(best_error)) {
    return Error{result.cancelled ? "model selection cancelled before any network finished"
                                  : "no network finished training with a finite validation error"};
  }
  result.validation = evaluate_model(result.model, data.subset(split->validation));
  return result;
}

Result<SelectionResult> retrain_model(const Dataset& data, const ForwardModel& start, const SelectionParams& params,
                                      const TrainControl& control) {
  if (start.layout() != data.layout) {
    return Error{"the model in use reads other inputs than the pairs: it cannot be retrained on them"};
  }
  auto split = split_pairs(data, params);
  if (!split) return Error{split.error()};
  const PairView train(data, split->train);
  const PairView validation(data, split->validation);
  TrainParams tp = params.train;
  tp.hidden = start.hidden();
  tp.seed = params.seed * 1000003ULL;
  TrainOutcome run = train_network_from(start, train, validation, tp, control, {0, 1, start.hidden()});
  SelectionResult result;
  result.train_pairs = train.size();
  result.validation_pairs = validation.size();
  result.table.push_back(entry_of(tp, 0, run));
  result.cancelled = run.cancelled;
  if (!run.model.finite() || !std::isfinite(run.validation_error)) {
    return Error{"the warm start ended without a finite validation error"};
  }
  result.model = run.model;
  result.validation = evaluate_model(result.model, data.subset(split->validation));
  return result;
}

}  // namespace corvid
