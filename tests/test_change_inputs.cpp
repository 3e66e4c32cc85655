// The change inputs (issue 23): S(t) - S(t-1) per sonar in the output's
// units, as eight inputs after the thesis's 22. Their encoding, the pairs
// built with them, the trainer and the learner option that use them; the
// planner's use is checked against the reference in test_planner_reference.
#include "corvid/dataset.hpp"
#include "corvid/encoding.hpp"
#include "corvid/metrics.hpp"
#include "corvid/sim/experiment.hpp"
#include "corvid/trainer.hpp"

#include "layout_pairs.hpp"

#include <catch2/catch.hpp>

using namespace corvid;

namespace {

constexpr InputLayout kChange{true, 2};

Frame frame(std::int64_t t_ms, float forward, const Distances& d) {
  Frame f;
  f.timestamp_ms = t_ms;
  f.motors = {forward, 0.0F};
  f.distances_m = d;
  return f;
}

}  // namespace

TEST_CASE("change inputs: the 22 of the thesis, then each sonar's change x10, clamped to [-1, 1]") {
  Distances previous;
  previous << 1.00F, 1.00F, 2.00F, 0.50F, 6.00F, 3.50F, 0.30F, 1.20F;
  Distances last;
  last << 1.01F, 0.95F, 2.30F, 0.38F, 3.00F, 3.60F, 0.30F, 1.19F;
  const Frame a = frame(0, 0.3F, previous);
  const Frame b = frame(300, 0.6F, last);
  const LayoutInput x = encode_input(a, b, {0.9F, 0.0F}, kChange);
  REQUIRE(x.size() == 30);
  const ModelInput thesis = encode_input(a, b, {0.9F, 0.0F});
  for (int i = 0; i < kInputSize; ++i) CHECK(x(i) == thesis(i));
  // 1 cm is 0.1; past 10 cm the change is clamped; a far sonar's change
  // beyond 3 m shows, where its clamped distance input does not move.
  const float expected[kChangeInputs] = {0.1F, -0.5F, 1.0F, -1.0F, -1.0F, 1.0F, 0.0F, -0.1F};
  for (int i = 0; i < kChangeInputs; ++i) {
    INFO("change input " << i);
    CHECK(x(kChangeOffset + i) == Approx(expected[i]).margin(1e-5));
  }
  CHECK(encode_input(a, b, {0.9F, 0.0F}, InputLayout{}).size() == kInputSize);
}

TEST_CASE("change inputs: pairs carry them as 8 more rows, and a thesis model reads the first 22") {
  FilterParams params;
  params.layout = kChange;
  DatasetBuilder with(params);
  DatasetBuilder without{FilterParams{}};
  Distances d = Distances::Constant(1.0F);
  for (int k = 0; k < 12; ++k) {
    d(0) = 1.0F + 0.02F * static_cast<float>(k);  // sonar 0 opens 2 cm a step
    d(1) = 1.0F + 0.001F * static_cast<float>(k * k);
    with.add(frame(300 * k, 0.3F, d));
    without.add(frame(300 * k, 0.3F, d));
  }
  const Dataset rich = with.finish();
  const Dataset plain = without.finish();
  REQUIRE(rich.size() == 10);
  CHECK(rich.layout == kChange);
  CHECK(rich.inputs.rows() == 30);
  CHECK(rich.inputs.topRows(kInputSize) == plain.inputs);
  CHECK(rich.targets == plain.targets);
  for (Eigen::Index c = 0; c < rich.size(); ++c) CHECK(rich.inputs(kChangeOffset, c) == Approx(0.2F));
  // Pair c's change is the one before its target: the same function of k.
  CHECK(rich.inputs(kChangeOffset + 1, 3) == Approx(0.07F).margin(1e-4));
  CHECK(rich.subset({2, 0}).inputs.rows() == 30);
  CHECK(rich.subset({2, 0}).layout == kChange);
  CHECK(rich.head(3).layout == kChange);

  Rng rng(4);
  const ForwardModel thesis = ForwardModel::random(4, rng);
  CHECK(thesis.predict_batch(rich.inputs) == thesis.predict_batch(plain.inputs));
  const ForwardModel change = ForwardModel::random(4, rng, 0.5F, kChange);
  CHECK_THROWS_AS(change.predict_batch(plain.inputs), std::invalid_argument);
  CHECK_THROWS_AS(change.predict(LayoutInput(plain.inputs.col(0))), std::invalid_argument);
  CHECK(change.predict(LayoutInput(rich.inputs.col(1))).isApprox(change.predict_batch(rich.inputs).col(1)));
}

namespace {

// Random change-layout pairs whose targets continue each pair's change (a
// constant velocity): the thesis's inputs show it only as the difference
// of two distances over 3 m, the change inputs as itself.
Dataset constant_velocity_pairs(Eigen::Index n, std::uint64_t seed) {
  return test::pairs_shown_by(kChange, kChangeOffset, n, seed);
}

}  // namespace

TEST_CASE("change inputs: a model trained on such pairs reads them, and learns what only they show") {
  const auto trained = test::train_on_shown(constant_velocity_pairs(400, 9), kChangeOffset, kChangeInputs);
  CHECK(trained.outcome.model.layout() == kChange);
  CHECK(trained.outcome.model.parameter_count() == 8 * 31 + 8 * 9);
  CHECK(trained.outcome.validation_direction_accuracy > 0.9);
  // Zeroing the change inputs' weights leaves the model guessing.
  CHECK(trained.blind_accuracy < 0.7);
}

TEST_CASE("change inputs: the learner option") {
  const auto learner = sim::learner_from_name("change-inputs+ensemble=2");
  REQUIRE(learner);
  CHECK(learner->inputs == kChange);
  CHECK(learner->ensemble == 2);
  CHECK(sim::learner_from_name("thesis")->inputs == InputLayout{});
  CHECK_FALSE(sim::learner_from_name("change-inputs=2"));
  CHECK_THAT(std::string(sim::learner_options_help()), Catch::Contains("change-inputs"));
  // The switched-sensor wiring of every layout beyond the thesis's is
  // checked in test_three_frames.cpp.
}

TEST_CASE("change inputs: pairs gathered once per training give the same network bit for bit as chunk by chunk") {
  // More pairs than a chunk, so the chunked passes gather several times
  // while the resident set (the simulator's) gathers all 30 rows once.
  const Eigen::Index n = 2 * kPassChunkPairs + 301;
  const Dataset d = constant_velocity_pairs(n, 17);
  std::vector<Eigen::Index> train_idx, valid_idx;
  for (Eigen::Index c = 0; c < n; ++c) (c % 5 == 0 ? valid_idx : train_idx).push_back(c);
  TrainParams p;
  p.hidden = 8;
  p.max_iterations = 400;
  const TrainOutcome chunked = train_network(PairView(d, train_idx), PairView(d, valid_idx), p);
  p.resident_pairs = n;
  const TrainOutcome resident = train_network(PairView(d, train_idx), PairView(d, valid_idx), p);
  REQUIRE(resident.model.layout() == kChange);
  CHECK(resident.iterations == chunked.iterations);
  CHECK(resident.validation_error == chunked.validation_error);
  CHECK(resident.model.input_weights() == chunked.model.input_weights());
  CHECK(resident.model.output_weights() == chunked.model.output_weights());
  CHECK(resident.model.hidden_bias() == chunked.model.hidden_bias());
  CHECK(resident.model.output_bias() == chunked.model.output_bias());
  // And the change inputs were read: only they show the targets.
  CHECK(resident.validation_direction_accuracy > 0.9);
}
