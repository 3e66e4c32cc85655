// RPROP against FANN 2.2, the C library people use for small RPROP
// networks: the same 22-8-8 tanh network, the same 5000 pairs, one
// full-batch epoch each, and the error after the same number of epochs.
#include "bench_data.hpp"

#include "corvid/trainer.hpp"

#include <benchmark/benchmark.h>
#include <floatfann.h>

#include <cstdlib>

namespace {

using corvid::Dataset;

constexpr int kHidden = 8;
constexpr int kEpochsForError = 500;
constexpr int kSeedsForError = 5;  // the error is averaged over initial weights

struct FannNet {
  fann* ann;
  fann_train_data* data;
  explicit FannNet(unsigned seed = 1) {
    ann = fann_create_standard(3, corvid::kInputSize, kHidden, corvid::kOutputSize);
    // FANN's symmetric sigmoid is tanh(s x) with s = 0.5 by default; s = 1
    // makes it exactly corvid's tanh.
    fann_set_activation_function_hidden(ann, FANN_SIGMOID_SYMMETRIC);
    fann_set_activation_function_output(ann, FANN_SIGMOID_SYMMETRIC);
    fann_set_activation_steepness_hidden(ann, 1.0F);
    fann_set_activation_steepness_output(ann, 1.0F);
    fann_set_training_algorithm(ann, FANN_TRAIN_RPROP);
    // FANN draws its weights from rand(): seed it for a repeatable run.
    std::srand(seed);
    fann_randomize_weights(ann, -0.2F, 0.2F);
    data = fann_read_train_from_file(corvid::bench::pairs_file().c_str());
  }
  ~FannNet() {
    fann_destroy_train(data);
    fann_destroy(ann);
  }
  // Plain MSE (FANN's own halves the difference for symmetric activations).
  double mse() const {
    double sum = 0.0;
    for (unsigned n = 0; n < data->num_data; ++n) {
      const fann_type* y = fann_run(ann, data->input[n]);
      for (unsigned j = 0; j < data->num_output; ++j) {
        const double d = static_cast<double>(y[j]) - static_cast<double>(data->output[n][j]);
        sum += d * d;
      }
    }
    return sum / (static_cast<double>(data->num_data) * data->num_output);
  }
};

void BM_RpropEpoch_Corvid(benchmark::State& state) {
  const Dataset data = corvid::bench::load_pairs();
  corvid::RpropRun run(data, kHidden, 1);
  for (auto _ : state) benchmark::DoNotOptimize(run.epoch());
  state.SetItemsProcessed(state.iterations() * data.size());
}
BENCHMARK(BM_RpropEpoch_Corvid)->Unit(benchmark::kMicrosecond);

void BM_RpropEpoch_Fann(benchmark::State& state) {
  FannNet net;
  for (auto _ : state) benchmark::DoNotOptimize(fann_train_epoch(net.ann, net.data));
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(net.data->num_data));
}
BENCHMARK(BM_RpropEpoch_Fann)->Unit(benchmark::kMicrosecond);

// Error after the same number of epochs: reported as counters.
void BM_RpropError_Corvid(benchmark::State& state) {
  const Dataset data = corvid::bench::load_pairs();
  for (auto _ : state) {
    double sum = 0.0;
    for (int seed = 1; seed <= kSeedsForError; ++seed) {
      corvid::RpropRun run(data, kHidden, static_cast<std::uint64_t>(seed));
      for (int e = 0; e < kEpochsForError; ++e) run.epoch();
      sum += run.epoch();
    }
    state.counters["mean_mse"] = sum / kSeedsForError;
  }
}
BENCHMARK(BM_RpropError_Corvid)->Iterations(1)->Unit(benchmark::kMillisecond);

void BM_RpropError_Fann(benchmark::State& state) {
  for (auto _ : state) {
    double sum = 0.0;
    for (unsigned seed = 1; seed <= kSeedsForError; ++seed) {
      FannNet net(seed);
      for (int e = 0; e < kEpochsForError; ++e) fann_train_epoch(net.ann, net.data);
      sum += net.mse();
    }
    state.counters["mean_mse"] = sum / kSeedsForError;
  }
}
BENCHMARK(BM_RpropError_Fann)->Iterations(1)->Unit(benchmark::kMillisecond);

// The thesis's full model selection: 8 hidden sizes x 3 restarts.
void BM_ModelSelection(benchmark::State& state) {
  const Dataset data = corvid::bench::load_pairs();
  corvid::SelectionParams params;
  params.train.criterion = corvid::Criterion::direction_error;
  for (auto _ : state) {
    auto result = corvid::select_model(data, params);
    state.counters["val_direction"] = result ? result->validation.direction_accuracy : 0.0;
    state.counters["hidden"] = result ? result->model.hidden() : 0;
  }
}
BENCHMARK(BM_ModelSelection)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
