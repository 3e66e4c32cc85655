// Warm starts (issue 23): retraining the model in use from its weights
// instead of selecting among fresh networks.
#include "corvid/encoding.hpp"
#include "corvid/retrain_schedule.hpp"
#include "corvid/trainer.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

using namespace corvid;

namespace {

// A 22-4-8 teacher's mapping of uniform inputs (names unique among the
// test files: they share compile units).
Dataset warm_teacher_pairs(int n, std::uint64_t seed, const InputLayout& layout = {}) {
  Rng teacher_rng(4321);
  const ForwardModel teacher = ForwardModel::random(4, teacher_rng, 0.8F);
  Rng rng(seed);
  Dataset d;
  d.layout = layout;
  d.inputs.resize(layout.input_size(), n);
  for (int c = 0; c < n; ++c)
    for (int r = 0; r < layout.input_size(); ++r) d.inputs(r, c) = rng.uniform(-1.0F, 1.0F);
  d.targets = teacher.predict_batch(Eigen::MatrixXf(d.inputs.topRows(kInputSize)));
  d.changes_m = d.targets * kOutputChangeScale_m;
  return d;
}

SelectionParams warm_selection() {
  SelectionParams s;
  s.hidden_sizes = {4, 6};
  s.restarts = 1;
  s.seed = 9;
  s.train.max_iterations = 300;
  s.train.criterion = Criterion::mse;
  return s;
}

TrainParams warm_training(int hidden, int iterations) {
  TrainParams p;
  p.hidden = hidden;
  p.criterion = Criterion::mse;
  p.max_iterations = iterations;
  return p;
}

}  // namespace

TEST_CASE("a warm start is validated first: an epoch that only makes it worse returns it unchanged") {
  const Dataset train = warm_teacher_pairs(200, 1);
  const Dataset validation = warm_teacher_pairs(200, 2);
  const TrainParams p = warm_training(6, 400);
  const TrainOutcome trained = train_network(train, validation, p);
  // One epoch whose first steps are the largest RPROP allows: the weights
  // jump far off the fitted ones.
  TrainParams wreck = p;
  wreck.max_iterations = 1;
  wreck.rprop.initial_step = 5.0F;
  const TrainOutcome again = train_network_from(trained.model, train, validation, wreck);
  CHECK(again.iterations == 1);
  CHECK(again.best_iteration == 0);
  CHECK(again.model == trained.model);
  CHECK(again.validation_mse == Approx(trained.validation_mse));
}

TEST_CASE("retrain_model refuses a model in use that scores no finite error, instead of returning it") {
  const Dataset data = warm_teacher_pairs(300, 5);
  const SelectionParams s = warm_selection();
  auto selected = select_model(data, s);
  REQUIRE(selected.ok());
  ForwardModel broken = selected->model;
  broken.output_bias()(0) = std::numeric_limits<float>::quiet_NaN();
  const auto refused = retrain_model(data, broken, s);
  REQUIRE_FALSE(refused.ok());
  CHECK_THAT(refused.error(), Catch::Contains("without a finite validation error"));
}

TEST_CASE("a warm start keeps its size and improves on a model that has not converged") {
  const Dataset train = warm_teacher_pairs(300, 3);
  const Dataset validation = warm_teacher_pairs(300, 4);
  TrainParams p = warm_training(5, 50);
  const TrainOutcome early = train_network(train, validation, p);
  p.max_iterations = 400;
  const TrainOutcome warm = train_network_from(early.model, train, validation, p);
  CHECK(warm.model.hidden() == 5);
  CHECK(warm.best_iteration > 0);
  CHECK(warm.validation_mse < 0.8 * early.validation_mse);
  // From its weights, not from fresh ones: the same 400 iterations from the
  // seed's random start end elsewhere.
  const TrainOutcome cold = train_network(train, validation, p);
  CHECK(cold.model != warm.model);
}

TEST_CASE("retrain_model: one training at the model's size on select_model's split, refused for other inputs") {
  const Dataset data = warm_teacher_pairs(400, 5);
  const SelectionParams s = warm_selection();
  const auto selected = select_model(data, s);
  REQUIRE(selected.ok());
  const Dataset more = warm_teacher_pairs(600, 6);
  const auto retrained = retrain_model(more, selected->model, s);
  REQUIRE(retrained.ok());
  REQUIRE(retrained->table.size() == 1);
  CHECK(retrained->model.hidden() == selected->model.hidden());
  CHECK(retrained->table[0].hidden == selected->model.hidden());
  CHECK(retrained->train_pairs == 300);
  CHECK(retrained->validation_pairs == 300);
  CHECK(retrained->validation.pairs == 300);

  InputLayout with_changes;
  with_changes.change_inputs = true;
  const auto refused = retrain_model(warm_teacher_pairs(400, 7, with_changes), selected->model, s);
  REQUIRE_FALSE(refused.ok());
  CHECK_THAT(refused.error(), Catch::Contains("reads other inputs"));
  CHECK_THAT(retrain_model(warm_teacher_pairs(10, 8), selected->model, s).error(),
             Catch::Contains("too few usable training pairs: 10"));
}

TEST_CASE("the stable split keeps each pair's side for life: a grown set and another seed move none") {
  // The robot's pairs, a frame every 300 ms; then 600 newer ones.
  auto stamped = [](int n) {
    Dataset d = warm_teacher_pairs(n, 5);
    for (int i = 0; i < n; ++i) d.last_timestamp_ms.push_back(1'700'000'000'000LL + 300LL * i);
    return d;
  };
  const Dataset young = stamped(400), older = stamped(1000);
  SelectionParams s = warm_selection();
  s.stable_split = true;
  auto first = split_pairs(young, s);
  s.seed = 10;  // the daemon's seed moves on with every training
  auto later = split_pairs(older, s);
  REQUIRE(first);
  REQUIRE(later);
  // About half each way, and every pair of the young set on its side still.
  CHECK(first->validation.size() > 160);
  CHECK(first->validation.size() < 240);
  std::vector<bool> validated(1000, false);
  for (const Eigen::Index i : later->validation) validated[static_cast<std::size_t>(i)] = true;
  for (const Eigen::Index i : first->validation) CHECK(validated[static_cast<std::size_t>(i)]);
  for (const Eigen::Index i : first->train) CHECK_FALSE(validated[static_cast<std::size_t>(i)]);
  // The thesis's shuffle, as before: a new seed moves pairs across.
  s.stable_split = false;
  auto shuffled = split_pairs(older, s);
  REQUIRE(shuffled);
  int moved = 0;
  std::vector<bool> shuffled_validation(1000, false);
  for (const Eigen::Index i : shuffled->validation) shuffled_validation[static_cast<std::size_t>(i)] = true;
  for (const Eigen::Index i : first->train) moved += shuffled_validation[static_cast<std::size_t>(i)] ? 1 : 0;
  CHECK(moved > 50);
  // A hand-built set without timestamps is shuffled.
  s.stable_split = true;
  auto unstamped = split_pairs(warm_teacher_pairs(400, 5), s);
  REQUIRE(unstamped);
  CHECK(unstamped->validation.size() == 200);
}

TEST_CASE("the retrain schedule: warm by routine, a full selection by the frame count, a stall or a new model") {
  const RetrainSchedule schedule{400, 10000, 2};
  RetrainHistory h;
  h.model_pairs = 399;
  RetrainChoice c = choose_retrain(schedule, h);
  CHECK_FALSE(c.warm);
  CHECK(c.why == "the model in use was trained on 399 pairs, fewer than 400");
  h.model_pairs = 400;
  CHECK(choose_retrain(schedule, h).warm);
  h.model_layout_matches = false;
  CHECK(choose_retrain(schedule, h).why == "the model in use reads other inputs");
  h.model_layout_matches = true;
  CHECK(choose_retrain(RetrainSchedule{0, 10000, 2}, h).why == "warm starts are off");

  h.frames_since_selection = 9999;
  CHECK(choose_retrain(schedule, h).warm);
  h.frames_since_selection = 10000;
  c = choose_retrain(schedule, h);
  CHECK_FALSE(c.warm);
  CHECK(c.why == "10000 frames since the last full selection");
  CHECK(choose_retrain(RetrainSchedule{400, 0, 2}, h).warm);

  // Two warm candidates lost at the gate; one accepted in between resets.
  h.frames_since_selection = 0;
  h.trained(true, false);
  h.trained(true, true);
  h.trained(true, false);
  CHECK(choose_retrain(schedule, h).warm);
  h.trained(true, false);
  c = choose_retrain(schedule, h);
  CHECK_FALSE(c.warm);
  CHECK(c.why == "2 warm starts rejected in a row");
  CHECK(choose_retrain(RetrainSchedule{400, 10000, 0}, h).warm);
  // A full selection, whatever the gate made of it, starts both counts again.
  h.frames_since_selection = 20000;
  h.trained(false, false);
  CHECK(h.frames_since_selection == 0);
  CHECK(h.warm_rejections_in_row == 0);
  CHECK(choose_retrain(schedule, h).warm);
}
