// Training of the forward model: full-batch iRPROP+ with early stopping on a
// validation set, and the thesis's model selection over hidden sizes.
//
// Variant: iRPROP+ (Igel & Huesken 2000: "improved RPROP with weight
// backtracking") by default; Igel & Huesken found it the best of the four
// on their benchmarks, and it is Encog's default from Encog 3.1 on. The
// original is not quite this, in two ways:
//  - It shipped an Encog whose ResilientPropagation has no variant choice
//    and does iRPROP-: on a sign change the step shrinks and the weight
//    does not move, and no weight is ever taken back (so Encog 2.6's
//    TrainFlatNetworkResilient reads; issue #23 says the same of the 3.0
//    the original shipped). RpropVariant::irprop_minus is that rule
//    (corvid-sim's learner option `irprop-`). Encog also moved no weight
//    in its first iteration and after a sign change by the remembered
//    gradient, zero; irprop_minus moves by the step, as Igel & Huesken.
//  - Its hidden units had no bias (issue #23); corvid's have one, as the
//    output units do in both. Not an option here.
// Constants are Riedmiller's: eta+ = 1.2, eta- = 0.5, initial step 0.1,
// steps bounded to [1e-6, 50]. RPROP uses only the sign of the gradient,
// so the error's scale does not matter.
#pragma once

#include "corvid/dataset.hpp"
#include "corvid/forward_model.hpp"
#include "corvid/metrics.hpp"
#include "corvid/result.hpp"

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace corvid {

enum class Criterion : std::uint8_t { direction_error, mse };
const char* to_string(Criterion criterion);

// Why a training ended. There is no convergence test: RPROP runs until the
// validation error has not improved for `patience` validations, the
// iteration cap, or a cancel.
enum class StopReason : std::uint8_t { patience, iteration_cap, cancelled };
const char* to_string(StopReason reason);

enum class RpropVariant : std::uint8_t { irprop_plus, irprop_minus };

struct RpropConstants {
  RpropVariant variant = RpropVariant::irprop_plus;
  float eta_plus = 1.2F;
  float eta_minus = 0.5F;
  float initial_step = 0.1F;
  float min_step = 1e-6F;
  float max_step = 50.0F;
};

// Beyond the thesis (issue 23): what a training minimises. The thesis's is
// the squared error. A jump the network cannot foresee (an echo lost, a
// wall heard through a gap: targets clamped at +-1, 10 cm) weighs on the
// squared error's gradient a hundred times a 1 mm error, and drags the
// fit of every small change with it; the Huber loss (Huber 1964) is
// squared within `huber_delta_m` of the target and absolute beyond, so no
// error pulls harder than that; the absolute loss (L1) pulls as hard for
// any error, and fits the median change. RPROP follows only the sign of
// each weight's summed gradient, so it is the balance between pairs that
// changes, not the scale.
enum class LossKind : std::uint8_t { squared, huber, absolute };
const char* to_string(LossKind kind);

// Also beyond the thesis: a change to or from "no echo" is the maximum
// range standing in for a distance, not a distance that moved: with
// `skip_no_echo` such an output counts for nothing in the loss (the
// Dataset's `echoed`); validation still scores every output.
struct Loss {
  LossKind kind = LossKind::squared;
  float huber_delta_m = 0.02F;  // huber: the error, metres, where squared turns absolute
  bool skip_no_echo = false;
};

struct TrainParams {
  int hidden = 8;
  std::uint64_t seed = 1;
  int validate_every = 50;  // iterations between validations
  int patience = 20;        // validations without improvement before stopping
  int max_iterations = 5000;
  Criterion criterion = Criterion::direction_error;
  RpropConstants rprop;
  Loss loss;
  // Sets of at most this many pairs (and always of one chunk) are gathered
  // out of their view once per training instead of once per pass: faster,
  // bit for bit the same, but 30 floats a pair more held. Off beyond one
  // chunk by default: corvidd trains inside 24 MiB (issue #13); the
  // simulator has the room.
  Eigen::Index resident_pairs = 0;
};

// Pairs a pass works on at a time (the chunk that bounds its buffers).
inline constexpr Eigen::Index kPassChunkPairs = 2048;

struct TrainProgress {
  int run = 0;  // 0-based index in a model selection, 0 for a single run
  int runs = 1;
  int hidden = 0;
  int iteration = 0;
  double train_mse = 0.0;
  double best_validation_error = 0.0;
};

// Cancellation is polled every iteration (about a millisecond on the host
// for a few thousand pairs), so a cancel takes effect within milliseconds.
struct TrainControl {
  const std::atomic<bool>* cancel = nullptr;
  std::function<void(const TrainProgress&)> progress;  // called at every validation
  // How a model selection runs its trainings: calls run(0) .. run(count -
  // 1), each once, in any order and on any threads, and returns when all
  // have returned. Empty: one after another on the caller's thread. Each
  // training is seeded by its index and reads the pairs only, so the
  // selection is the same either way; `progress` is then called from those
  // threads. The core starts no threads itself: a caller that has cores to
  // spare (the simulator, a workstation) brings them.
  std::function<void(int count, const std::function<void(int)>& run)> parallel;
  bool cancelled() const { return cancel != nullptr && cancel->load(std::memory_order_relaxed); }
};

struct TrainOutcome {
  ForwardModel model;  // the best network seen on the validation set
  int iterations = 0;
  int best_iteration = 0;
  StopReason stop = StopReason::iteration_cap;
  double validation_error = 0.0;  // by the chosen criterion
  double validation_direction_accuracy = 0.0;
  double validation_mse = 0.0;
  double train_mse = 0.0;
  bool cancelled = false;
};

// Pairs of one Dataset read in place: all of them, or the listed columns
// (repeats allowed, as a bootstrap resample draws them). A split or a
// resample is trained on without a copy of its pairs, so corvidd's training
// fits the board's memory (issue #13). The Dataset and the list must outlive
// the view and whatever keeps it (an RpropRun).
class PairView {
 public:
  PairView(const Dataset& data) : data_(&data) {}  // NOLINT(google-explicit-constructor): every pair
  PairView(const Dataset& data, const std::vector<Eigen::Index>& columns) : data_(&data), columns_(&columns) {}
  PairView(const Dataset& data, std::vector<Eigen::Index>&& columns) = delete;

  Eigen::Index size() const {
    return columns_ != nullptr ? static_cast<Eigen::Index>(columns_->size()) : data_->size();
  }
  // The Dataset column of the view's i-th pair.
  Eigen::Index column(Eigen::Index i) const {
    return columns_ != nullptr ? (*columns_)[static_cast<std::size_t>(i)] : i;
  }
  const Dataset& data() const { return *data_; }

 private:
  const Dataset* data_;
  const std::vector<Eigen::Index>* columns_ = nullptr;
};

// One full-batch iRPROP+ (or iRPROP-) training of an I-H-8 network (I from
// the pairs' input layout, 22 for the thesis's) on a fixed set; each
// epoch() is one gradient pass and one weight update. train_network() drives
// it with validation and early stopping; benchmarks drive it directly.
class RpropRun {
 public:
  RpropRun(const PairView& train, int hidden, std::uint64_t seed, const RpropConstants& constants = {},
           Eigen::Index resident_pairs = 0, const Loss& loss = {});
  ~RpropRun();
  RpropRun(const RpropRun&) = delete;
  RpropRun& operator=(const RpropRun&) = delete;

  // One epoch; returns the training MSE at the weights it started from.
  double epoch();
  // The gradient epoch() follows, at the current weights, into `gradient`
  // (parameters() order); returns the loss it is the gradient of, summed
  // over pairs and outputs, in output units: half the squared error (the
  // MSE times half the number of target values); Huber's e^2 / 2 within
  // delta and delta (|e| - delta / 2) beyond; or |e|. For the gradient
  // check.
  double error_gradient(Eigen::VectorXf& gradient);
  // The current weights as a model.
  ForwardModel model() const;
  // All weights as one vector (to remember the best seen) and back.
  const Eigen::VectorXf& parameters() const;
  void set_parameters(const Eigen::VectorXf& parameters);
  int hidden() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Both sets need at least one pair.
TrainOutcome train_network(const PairView& train, const PairView& validation, const TrainParams& params,
                           const TrainControl& control = {}, const TrainProgress& where = {});

// Beyond the thesis (issue 23): a warm start. `start`'s weights are the
// first iterate instead of seeded random ones (its hidden size; its input
// layout must be the pairs'), and `start` is validated before the first
// iteration, so the outcome is never worse than it on the validation set.
TrainOutcome train_network_from(const ForwardModel& start, const PairView& train, const PairView& validation,
                                const TrainParams& params, const TrainControl& control = {},
                                const TrainProgress& where = {});

struct SelectionParams {
  std::vector<int> hidden_sizes{2, 4, 6, 8, 10, 12, 14, 16};
  int restarts = 3;
  std::uint64_t seed = 1;
  double validation_fraction = 0.5;
  std::size_t min_pairs = 20;  // fewer usable pairs than this is an error
  TrainParams train;           // hidden and seed are set per run
  // Each pair's side fixed by a hash of its timestamp, not by the seeded
  // shuffle: over a robot's life no pair ever moves from training to
  // validation, so a warm start is never judged on pairs it trained on
  // (issue 38). The shuffle is the thesis's, and the simulator's thesis
  // learner keeps it.
  bool stable_split = false;
};

// Which pairs a selection or a warm start trains on, and which it
// validates on.
struct PairSplit {
  std::vector<Eigen::Index> train, validation;
};
Result<PairSplit> split_pairs(const Dataset& data, const SelectionParams& params);

struct SelectionEntry {
  int hidden = 0;
  int restart = 0;
  std::uint64_t seed = 0;
  int iterations = 0;
  int best_iteration = 0;
  StopReason stop = StopReason::iteration_cap;
  double validation_error = 0.0;
  double validation_direction_accuracy = 0.0;
  double validation_mse = 0.0;
};

struct SelectionResult {
  ForwardModel model;
  std::size_t best_index = 0;
  std::vector<SelectionEntry> table;
  Eigen::Index train_pairs = 0;
  Eigen::Index validation_pairs = 0;
  PredictionMetrics validation;  // the chosen model on the validation set
  bool cancelled = false;
};

// Shuffle (seeded), split, train every hidden size `restarts` times, keep the
// best by the validation criterion.
Result<SelectionResult> select_model(const Dataset& data, const SelectionParams& params,
                                     const TrainControl& control = {});

// Beyond the thesis (issue 23): select_model, then, while the best network
// has the largest size tried, the grid goes on in its own step (the last
// two sizes' difference) up to `hidden_max`, one size at a time with the
// same split and restarts; the best of all is kept. At most kMaxHidden.
Result<SelectionResult> select_model_growing(const Dataset& data, const SelectionParams& params, int hidden_max,
                                             const TrainControl& control = {});

// Beyond the thesis (issue 23): the model in use retrained on the pairs,
// split as select_model splits them, instead of a grid of fresh networks:
// one training at its size from its weights (train_network_from), as a
// robot that has learned for a month would take another hour's frames.
// A table of one entry; refused when the model reads other inputs.
Result<SelectionResult> retrain_model(const Dataset& data, const ForwardModel& start, const SelectionParams& params,
                                      const TrainControl& control = {});

// Seeded shuffle of 0..n-1 (Fisher-Yates over corvid::Rng).
std::vector<Eigen::Index> shuffled_indices(Eigen::Index n, std::uint64_t seed);

}  // namespace corvid
