#include "corvid/trainer.hpp"

#include "gradient_check.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

using namespace corvid;

namespace {
// A known smooth mapping: a 22-3-8 teacher network with fixed weights.
Dataset teacher_data(int n, std::uint64_t seed) {
  Rng teacher_rng(1234);
  const ForwardModel teacher = ForwardModel::random(3, teacher_rng, 0.8F);
  Rng rng(seed);
  Dataset d;
  d.inputs.resize(kInputSize, n);
  for (int c = 0; c < n; ++c)
    for (int r = 0; r < kInputSize; ++r) d.inputs(r, c) = rng.uniform(-1.0F, 1.0F);
  d.targets = teacher.predict_batch(d.inputs);
  d.changes_m = d.targets * 0.1F;
  return d;
}
}  // namespace

TEST_CASE("RPROP drives the error of a known mapping below a literal threshold") {
  const Dataset train = teacher_data(400, 1);
  const Dataset validation = teacher_data(200, 2);
  TrainParams p;
  p.hidden = 6;
  p.criterion = Criterion::mse;
  p.max_iterations = 1500;
  const TrainOutcome out = train_network(train, validation, p);
  CHECK(out.train_mse < 0.002);
  CHECK(out.validation_mse < 0.004);
  CHECK(out.validation_direction_accuracy > 0.9);
  CHECK(out.model.hidden() == 6);
  CHECK(out.model.finite());
}

TEST_CASE("early stopping returns the best network seen, not the last") {
  // Few noisy pairs and a large network overfit: validation error rises
  // while training error keeps falling.
  Dataset train = teacher_data(30, 3);
  Rng noise(5);
  for (Eigen::Index i = 0; i < train.targets.size(); ++i) train.targets(i) = noise.uniform(-1.0F, 1.0F);
  const Dataset validation = teacher_data(200, 4);
  TrainParams p;
  p.hidden = 16;
  p.criterion = Criterion::mse;
  p.validate_every = 10;
  p.patience = 5;
  p.max_iterations = 3000;
  const TrainOutcome out = train_network(train, validation, p);
  CHECK(out.iterations == out.best_iteration + p.validate_every * p.patience);
  CHECK(out.iterations < p.max_iterations);
  CHECK(out.stop == StopReason::patience);
  // The returned model scores the best validation error recorded.
  const PredictionMetrics m = evaluate_model(out.model, validation);
  CHECK(m.mse == Approx(out.validation_mse).epsilon(1e-4));
}

TEST_CASE("the same seed and data give the same model bit for bit") {
  const Dataset data = teacher_data(300, 6);
  SelectionParams s;
  s.hidden_sizes = {2, 4};
  s.restarts = 2;
  s.seed = 77;
  s.train.max_iterations = 300;
  const auto a = select_model(data, s);
  const auto b = select_model(data, s);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(a->model == b->model);
  s.seed = 78;
  const auto c = select_model(data, s);
  REQUIRE(c.ok());
  CHECK(c->model != a->model);
}

TEST_CASE("model selection records the whole table and keeps the best") {
  const Dataset data = teacher_data(300, 7);
  SelectionParams s;
  s.hidden_sizes = {2, 4, 6};
  s.restarts = 2;
  s.train.max_iterations = 400;
  const auto r = select_model(data, s);
  REQUIRE(r.ok());
  REQUIRE(r->table.size() == 6);
  CHECK(r->train_pairs == 150);
  CHECK(r->validation_pairs == 150);
  double best = 2.0;
  for (const auto& e : r->table) best = std::min(best, e.validation_error);
  CHECK(r->table[r->best_index].validation_error == best);
  CHECK(r->model.hidden() == r->table[r->best_index].hidden);
  CHECK(r->validation.pairs == 150);
}

TEST_CASE("a model selection whose trainings run on two threads, last first, selects the same model bit for bit") {
  const Dataset data = teacher_data(300, 9);
  SelectionParams s;
  s.hidden_sizes = {2, 4, 6};
  s.restarts = 2;
  s.seed = 5;
  s.train.max_iterations = 300;
  const auto in_order = select_model(data, s);
  REQUIRE(in_order.ok());

  std::mutex mutex;
  std::vector<int> ran;
  std::set<std::thread::id> threads;
  TrainControl control;
  control.parallel = [&](int count, const std::function<void(int)>& run) {
    // Odd indices on a thread of their own, even ones here, each from the
    // last down.
    const auto half = [&](int parity) {
      for (int i = count - 1; i >= 0; --i) {
        if (i % 2 != parity) continue;
        {
          const std::lock_guard<std::mutex> lock(mutex);
          ran.push_back(i);
          threads.insert(std::this_thread::get_id());
        }
        run(i);
      }
    };
    std::thread odd(half, 1);
    half(0);
    odd.join();
  };
  const auto parallel = select_model(data, s, control);
  REQUIRE(parallel.ok());
  std::sort(ran.begin(), ran.end());
  CHECK(ran == std::vector<int>{0, 1, 2, 3, 4, 5});
  CHECK(threads.size() == 2);
  CHECK(parallel->model == in_order->model);
  CHECK(parallel->best_index == in_order->best_index);
  REQUIRE(parallel->table.size() == in_order->table.size());
  for (std::size_t i = 0; i < in_order->table.size(); ++i) {
    const SelectionEntry& a = parallel->table[i];
    const SelectionEntry& b = in_order->table[i];
    INFO("run " << i);
    CHECK(a.hidden == b.hidden);
    CHECK(a.restart == b.restart);
    CHECK(a.seed == b.seed);
    CHECK(a.iterations == b.iterations);
    CHECK(a.validation_error == b.validation_error);
  }
  CHECK(parallel->table[5].hidden == 6);
  CHECK(parallel->table[5].restart == 1);
}

TEST_CASE("too few pairs and bad parameters are errors") {
  SelectionParams s;
  CHECK_THAT(select_model(teacher_data(10, 1), s).error(), Catch::Contains("too few usable training pairs: 10"));
  s.hidden_sizes = {40};
  CHECK_THAT(select_model(teacher_data(100, 1), s).error(), Catch::Contains("hidden size 40"));
}

TEST_CASE("cancellation stops training within an iteration or two") {
  const Dataset data = teacher_data(3000, 8);
  SelectionParams s;
  // The largest network: an iteration long enough (about a millisecond on
  // the host) that a cancel seen a hundred iterations late cannot hide in
  // the scheduling allowance below.
  s.hidden_sizes = {16};
  s.train.max_iterations = 1000000;
  s.train.patience = 1000000;
  std::atomic<bool> cancel{false};
  using Clock = std::chrono::steady_clock;
  // The first two progress reports (validations, iterations apart) time an
  // iteration of this very run, in this build, on this machine.
  std::mutex mutex;
  std::condition_variable reported;
  std::vector<std::pair<int, Clock::time_point>> reports;
  TrainControl control;
  control.cancel = &cancel;
  control.progress = [&](const TrainProgress& p) {
    std::lock_guard<std::mutex> lock(mutex);
    reports.emplace_back(p.iteration, Clock::now());
    reported.notify_one();
  };
  Clock::time_point cancelled_at;
  double iteration_ms = 0.0;
  std::thread stopper([&] {
    std::unique_lock<std::mutex> lock(mutex);
    reported.wait_for(lock, std::chrono::seconds(60), [&] { return reports.size() >= 2; });
    if (reports.size() >= 2 && reports[1].first > reports[0].first) {
      iteration_ms = std::chrono::duration<double, std::milli>(reports[1].second - reports[0].second).count() /
                     (reports[1].first - reports[0].first);
    }
    cancelled_at = Clock::now();
    cancel = true;
  });
  const auto r = select_model(data, s, control);
  const auto stopped_at = Clock::now();
  stopper.join();
  const double latency_ms = std::chrono::duration<double, std::milli>(stopped_at - cancelled_at).count();
  INFO("one iteration " << iteration_ms << " ms, stopped " << latency_ms << " ms after the cancel");
  REQUIRE(iteration_ms > 0.0);
  // Polled every iteration: the one under way ends, and the selection
  // returns. 10 ms covers being scheduled on a loaded 2-core machine.
  CHECK(latency_ms < 2.0 * iteration_ms + 10.0);
  if (r.ok()) {
    CHECK(r->cancelled);
  } else {
    CHECK_THAT(r.error(), Catch::Contains("cancelled"));
  }
}

TEST_CASE("cancellation is polled every iteration") {
  const Dataset train = teacher_data(200, 9);
  const Dataset validation = teacher_data(100, 10);
  std::atomic<bool> cancel{false};
  TrainControl control;
  control.cancel = &cancel;
  // Raised at the first validation (iteration 50): the run must stop before
  // iteration 51 starts.
  control.progress = [&](const TrainProgress&) { cancel = true; };
  TrainParams p;
  p.max_iterations = 10000;
  const TrainOutcome out = train_network(train, validation, p, control);
  CHECK(out.cancelled);
  CHECK(out.stop == StopReason::cancelled);
  CHECK(out.iterations == 50);
  CHECK(out.best_iteration == 50);
}

TEST_CASE("a training that is still improving stops at the iteration cap and says so") {
  const Dataset train = teacher_data(200, 11);
  const Dataset validation = teacher_data(100, 12);
  TrainParams p;
  p.criterion = Criterion::mse;
  p.max_iterations = 120;  // fewer than patience x validate_every: patience cannot end it
  const TrainOutcome out = train_network(train, validation, p);
  CHECK(out.stop == StopReason::iteration_cap);
  CHECK(out.iterations == 120);
  CHECK(std::string(to_string(out.stop)) == "cap");
}

namespace {
// The error the trainer's gradient is of, computed independently in double
// from the model's weights: half the sum of squared errors of every output
// of every pair, through tanh hidden and output layers.
double reference_error(const ForwardModel& m, const Dataset& d) {
  double error = 0.0;
  const int h = m.hidden();
  for (Eigen::Index j = 0; j < d.size(); ++j) {
    std::vector<double> hidden(static_cast<std::size_t>(h));
    for (int r = 0; r < h; ++r) {
      double a = static_cast<double>(m.hidden_bias()(r));
      for (int c = 0; c < kInputSize; ++c) {
        a += static_cast<double>(m.input_weights()(r, c)) * static_cast<double>(d.inputs(c, j));
      }
      hidden[static_cast<std::size_t>(r)] = std::tanh(a);
    }
    for (int o = 0; o < kOutputSize; ++o) {
      double a = static_cast<double>(m.output_bias()(o));
      for (int r = 0; r < h; ++r)
        a += static_cast<double>(m.output_weights()(o, r)) * hidden[static_cast<std::size_t>(r)];
      const double e = std::tanh(a) - static_cast<double>(d.targets(o, j));
      error += 0.5 * e * e;
    }
  }
  return error;
}
}  // namespace

TEST_CASE("the trainer's backpropagated gradient matches central differences") {
  // A small network with random weights large enough to bend the tanh
  // units, on random pairs; every one of its 4*22 + 4 + 8*4 + 8 weights.
  const Dataset d = teacher_data(6, 21);
  RpropRun run(d, 4, 77);
  Rng rng(5);
  Eigen::VectorXf theta = run.parameters();
  for (Eigen::Index i = 0; i < theta.size(); ++i) theta(i) = rng.uniform(-0.9F, 0.9F);
  run.set_parameters(theta);
  Eigen::VectorXf gradient;
  const double error = run.error_gradient(gradient);
  CHECK(error == Approx(reference_error(run.model(), d)).epsilon(1e-5));
  REQUIRE(gradient.size() == 4 * kInputSize + 4 + kOutputSize * 4 + kOutputSize);

  const double worst =
      test::worst_gradient_error(run, theta, gradient, [&](const ForwardModel& m) { return reference_error(m, d); });
  INFO("largest relative error " << worst);
  CHECK(worst < 1e-2);
}

TEST_CASE("a pass over more pairs than one chunk adds up every chunk's error and gradient") {
  // 5000 pairs are three chunks in one pass; split in three views of at
  // most one chunk each, the same pairs give the same sums (float rounding).
  const Dataset d = teacher_data(5000, 22);
  std::vector<Eigen::Index> parts[3];
  for (Eigen::Index c = 0; c < d.size(); ++c) parts[c % 3].push_back(c);
  RpropRun whole(d, 4, 78);
  Eigen::VectorXf gradient;
  const double error = whole.error_gradient(gradient);
  CHECK(error == Approx(reference_error(whole.model(), d)).epsilon(1e-5));
  double error_sum = 0.0;
  Eigen::VectorXf gradient_sum = Eigen::VectorXf::Zero(gradient.size());
  for (const auto& part : parts) {
    RpropRun run(PairView(d, part), 4, 78);
    Eigen::VectorXf g;
    error_sum += run.error_gradient(g);
    gradient_sum += g;
  }
  CHECK(error == Approx(error_sum).epsilon(1e-5));
  CHECK((gradient - gradient_sum).norm() <= 1e-4F * gradient.norm());
}

TEST_CASE("training on listed columns of a set equals training on a copy of them") {
  // A bootstrap resample (repeats) and its out-of-bag pairs, each over one
  // chunk: the view is read in place, the copy is what the trainer took
  // before issue #13; the same seed must give the same model bit for bit.
  const Dataset d = teacher_data(3000, 23);
  Rng rng(9);
  std::vector<Eigen::Index> drawn, out_of_bag;
  std::vector<bool> in_bag(3000, false);
  for (int i = 0; i < 3000; ++i) {
    drawn.push_back(static_cast<Eigen::Index>(rng.below(3000)));
    in_bag[static_cast<std::size_t>(drawn.back())] = true;
  }
  for (Eigen::Index c = 0; c < 3000; ++c) {
    if (!in_bag[static_cast<std::size_t>(c)]) out_of_bag.push_back(c);
  }
  TrainParams p;
  p.hidden = 3;
  p.max_iterations = 60;
  p.validate_every = 10;
  const TrainOutcome viewed = train_network(PairView(d, drawn), PairView(d, out_of_bag), p);
  const TrainOutcome copied = train_network(d.subset(drawn), d.subset(out_of_bag), p);
  CHECK(viewed.model == copied.model);
  CHECK(viewed.validation_mse == copied.validation_mse);
  CHECK(viewed.train_mse == copied.train_mse);
  CHECK(viewed.best_iteration == copied.best_iteration);
}
