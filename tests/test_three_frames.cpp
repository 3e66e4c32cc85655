// A third frame of history (issue 23): S(t-2) and M(t-2) as ten inputs
// after the thesis's 22 and the change inputs. Their encoding, the pairs
// built with them (the same pairs as every other layout's), a richer set's
// rows for a thinner layout, the trainer and the learner option, and the
// control step that hands the planner its three frames; the planner's use
// is checked against the reference in test_planner_reference, the file
// format in test_model_file_layout, corvidd's key in
// test_daemon_change_inputs.
#include "layout_pairs.hpp"
#include "step_rig.hpp"

#include "corvid/dataset.hpp"
#include "corvid/encoding.hpp"
#include "corvid/metrics.hpp"
#include "corvid/sim/experiment.hpp"
#include "corvid/trainer.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <vector>

using namespace corvid;

namespace {

constexpr InputLayout kThree{false, 3};
constexpr InputLayout kThreeAndChange{true, 3};

Frame history_frame(std::int64_t t_ms, float forward, float turn, const Distances& d) {
  Frame f;
  f.timestamp_ms = t_ms;
  f.motors = {forward, turn};
  f.distances_m = d;
  return f;
}

// A run whose every frame differs from the one before (the filter drops
// exact repeats): sonar 0 accelerates, the motors count the frames.
std::vector<Frame> accelerating_run(int frames, std::int64_t start_ms) {
  std::vector<Frame> out;
  Distances d = Distances::Constant(1.0F);
  for (int k = 0; k < frames; ++k) {
    d(0) = 1.0F + 0.002F * static_cast<float>(k * k);
    d(3) = 2.0F - 0.01F * static_cast<float>(k);
    out.push_back(history_frame(start_ms + 300 * k, 0.1F * static_cast<float>(k % 10), 0.0F, d));
  }
  return out;
}

}  // namespace

TEST_CASE("three frames: the 22 of the thesis, the change inputs if any, then the oldest frame as the others are") {
  Distances oldest_m;
  oldest_m << 0.30F, 3.60F, 1.50F, 0.90F, 6.00F, 2.40F, 0.12F, 3.00F;
  Distances previous_m = Distances::Constant(1.0F);
  Distances last_m = Distances::Constant(1.1F);
  const Frame oldest = history_frame(0, -0.3F, 0.6F, oldest_m);
  const Frame previous = history_frame(300, 0.3F, 0.0F, previous_m);
  const Frame last = history_frame(600, 0.6F, 0.0F, last_m);
  const ModelInput thesis = encode_input(previous, last, {0.9F, 0.0F});
  // Hand-computed: motors as they are, distances over 3 m, clamped to 1.
  const float expected_oldest[kFrameInputs] = {-0.3F, 0.6F, 0.1F, 1.0F, 0.5F, 0.3F, 1.0F, 0.8F, 0.04F, 1.0F};

  const LayoutInput x = encode_input(oldest, previous, last, {0.9F, 0.0F}, kThree);
  REQUIRE(x.size() == 32);
  CHECK(kThree.oldest_offset() == 22);
  for (int i = 0; i < kInputSize; ++i) CHECK(x(i) == thesis(i));
  for (int i = 0; i < kFrameInputs; ++i) {
    INFO("oldest input " << i);
    CHECK(x(22 + i) == Approx(expected_oldest[i]).margin(1e-6));
  }

  const LayoutInput y = encode_input(oldest, previous, last, {0.9F, 0.0F}, kThreeAndChange);
  REQUIRE(y.size() == 40);
  CHECK(kThreeAndChange.oldest_offset() == 30);
  for (int i = 0; i < kChangeInputs; ++i) CHECK(y(kChangeOffset + i) == Approx(1.0F));  // 10 cm each, x10
  for (int i = 0; i < kFrameInputs; ++i) CHECK(y(30 + i) == x(22 + i));

  // The two-frame form gives such a layout `previous` as its oldest.
  const LayoutInput z = encode_input(previous, last, {0.9F, 0.0F}, kThree);
  CHECK(z.head(kInputSize) == x.head(kInputSize));
  CHECK(z.segment(22, kFrameInputs) == z.segment(0, kFrameInputs));
  // The thesis's and the change layout's encodings do not move.
  CHECK(encode_input(oldest, previous, last, {0.9F, 0.0F}, InputLayout{}) == LayoutInput(thesis));
  // The fixed-size buffers (LayoutInput, the forward model's weights) hold
  // the widest valid layout exactly: no layout overflows them, none is wasted.
  int widest = 0;
  for (const bool change : {false, true}) {
    for (int frames = 1; frames <= kMaxHistoryFrames + 1; ++frames) {
      const InputLayout layout{change, frames};
      if (layout.valid()) widest = std::max(widest, layout.input_size());
    }
  }
  CHECK(widest == kMaxInputSize);
  CHECK(LayoutInput::MaxRowsAtCompileTime == kMaxInputSize);
  CHECK(InputLayout{true, 3}.covers(InputLayout{false, 3}));
  CHECK(InputLayout{true, 3}.covers(InputLayout{true, 2}));
  CHECK_FALSE(InputLayout{true, 2}.covers(InputLayout{false, 3}));
  CHECK_FALSE(InputLayout{false, 3}.covers(InputLayout{true, 2}));
  CHECK_FALSE(InputLayout{false, 4}.valid());
}

TEST_CASE("three frames: every layout gets the same pairs; a run's first sees its previous frame twice") {
  FilterParams three;
  three.layout = kThree;
  FilterParams richest;
  richest.layout = kThreeAndChange;
  DatasetBuilder a{FilterParams{}};
  DatasetBuilder b(three);
  DatasetBuilder c(richest);
  // Two runs of 12 frames, a gap between them.
  std::vector<Frame> frames = accelerating_run(12, 0);
  const std::vector<Frame> second = accelerating_run(12, 100000);
  frames.insert(frames.end(), second.begin(), second.end());
  for (const Frame& f : frames) {
    a.add(f);
    b.add(f);
    c.add(f);
  }
  const Dataset thesis = a.finish();
  const Dataset with_three = b.finish();
  const Dataset with_all = c.finish();
  REQUIRE(thesis.size() == 20);
  REQUIRE(with_three.size() == 20);
  REQUIRE(with_all.size() == 20);
  CHECK(with_three.layout == kThree);
  CHECK(with_three.inputs.rows() == 32);
  CHECK(with_three.inputs.topRows(kInputSize) == thesis.inputs);
  CHECK(with_three.targets == thesis.targets);
  CHECK(with_three.last_timestamp_ms == thesis.last_timestamp_ms);
  for (Eigen::Index k = 0; k < with_three.size(); ++k) {
    INFO("pair " << k);
    const bool first_of_run = k == 0 || k == 10;
    // Pair k of a run reads frames k, k+1 as history, k+2 as its next:
    // its oldest is frame k-1, or frame k again where the run starts.
    const Eigen::Index run_k = k % 10;
    const Frame& oldest = frames[static_cast<std::size_t>((k / 10) * 12 + (first_of_run ? run_k : run_k - 1))];
    CHECK(with_three.inputs(22, k) == Approx(oldest.motors.forward));
    CHECK(with_three.inputs(22 + 2, k) == Approx(oldest.distances_m(0) / 3.0F));
    if (first_of_run) CHECK(with_three.inputs.col(k).segment(22, 10) == with_three.inputs.col(k).head(10));
    if (!first_of_run) CHECK(with_three.inputs.col(k).segment(22, 10) == with_three.inputs.col(k - 1).head(10));
  }

  // The richest set's rows for each thinner layout are that layout's pairs.
  CHECK(with_all.rows_for(kThree).inputs == with_three.inputs);
  CHECK(with_all.rows_for(kThree).layout == kThree);
  CHECK(with_all.rows_for(InputLayout{}).inputs == thesis.inputs);
  CHECK(with_all.rows_for(InputLayout{true, 2}).inputs == with_all.inputs.topRows(30));
  CHECK(with_all.rows_for(kThreeAndChange).inputs == with_all.inputs);
  CHECK_THROWS_AS(with_three.rows_for(InputLayout{true, 2}), std::invalid_argument);

  // A model reads its own rows from pairs of any layout that covers it.
  Rng rng(8);
  const ForwardModel m = ForwardModel::random(6, rng, 0.5F, kThree);
  const Eigen::MatrixXf own = m.predict_batch(with_three.inputs);
  CHECK(m.predict_batch(with_all.inputs, with_all.layout).isApprox(own));
  CHECK(m.predict(LayoutInput(with_three.inputs.col(5))).isApprox(own.col(5)));
  CHECK_THROWS_AS(m.predict_batch(thesis.inputs, thesis.layout), std::invalid_argument);
  CHECK_THROWS_AS(m.predict_batch(with_all.inputs.topRows(30), InputLayout{true, 2}), std::invalid_argument);
  CHECK(evaluate_model(m, with_all).direction_accuracy == evaluate_model(m, with_three).direction_accuracy);
}

TEST_CASE("three frames: a model trained on such pairs reads the oldest frame, and learns what only it shows") {
  // The targets follow the oldest frame's distances, which no other input
  // shows; zeroing its weights leaves the model guessing.
  const auto trained = test::train_on_shown(test::pairs_shown_by(kThree, 22 + 2, 400, 5), 22, kFrameInputs);
  CHECK(trained.outcome.model.layout() == kThree);
  CHECK(trained.outcome.model.parameter_count() == 8 * 33 + 8 * 9);
  CHECK(trained.outcome.validation_direction_accuracy > 0.9);
  CHECK(trained.blind_accuracy < 0.7);
}

TEST_CASE("three frames: the learner option, and the switched-sensor wiring moves every layout's sonar inputs") {
  const auto learner = sim::learner_from_name("three-frames+change-inputs");
  REQUIRE(learner);
  CHECK(learner->inputs == kThreeAndChange);
  CHECK(sim::learner_from_name("three-frames")->inputs == kThree);
  CHECK_FALSE(sim::learner_from_name("three-frames=2"));
  CHECK_THAT(std::string(sim::learner_options_help()), Catch::Contains("three-frames"));

  Rng rng(3);
  for (const InputLayout layout : {InputLayout{true, 2}, kThree, kThreeAndChange}) {
    INFO("inputs " << layout.input_size());
    Dataset d;
    d.layout = layout;
    d.inputs.resize(layout.input_size(), 2);
    for (Eigen::Index c = 0; c < 2; ++c)
      for (int r = 0; r < layout.input_size(); ++r) d.inputs(r, c) = rng.uniform(-1.0F, 1.0F);
    d.targets = Eigen::MatrixXf::Zero(kOutputSize, 2);
    d.changes_m = d.targets;
    const std::array<int, kSensorCount> w{5, 2, 7, 4, 1, 6, 3, 0};
    const Dataset p = sim::wired(d, w);
    const int oldest = layout.oldest_offset();
    for (int i = 0; i < kSensorCount; ++i) {
      const int from = w[static_cast<std::size_t>(i)];
      if (layout.change_inputs) CHECK(p.inputs(kChangeOffset + i, 1) == d.inputs(kChangeOffset + from, 1));
      if (layout.oldest_frame()) CHECK(p.inputs(oldest + 2 + i, 1) == d.inputs(oldest + 2 + from, 1));
    }
    if (layout.oldest_frame()) CHECK(p.inputs.row(oldest) == d.inputs.row(oldest));  // the motors stay
    // A network on the wired pairs, read back, is the same function.
    const ForwardModel m = ForwardModel::random(3, rng, 0.5F, layout);
    const ForwardModel back = sim::unwired(m, w);
    const Eigen::MatrixXf y = m.predict_batch(p.inputs);
    const Eigen::MatrixXf z = back.predict_batch(d.inputs);
    for (int i = 0; i < kSensorCount; ++i) CHECK(z.row(w[static_cast<std::size_t>(i)]).isApprox(y.row(i)));
  }
}

namespace {

// Plans as the model would and remembers the frames each plan was given.
class HistoryWitness final : public PlanSource {
 public:
  explicit HistoryWitness(const ForwardModel& model) : model_(model) {}
  Plan plan(const Planner& planner, const History& history, const Clearance& room, Goal goal, float epsilon,
            Rng& rng) const override {
    given.push_back({history.before.timestamp_ms, history.previous.timestamp_ms, history.last.timestamp_ms});
    return planner.plan(model_, history, room, goal, epsilon, rng);
  }
  mutable std::vector<std::array<std::int64_t, 3>> given;

 private:
  const ForwardModel& model_;
};

}  // namespace

TEST_CASE("three frames: the control step plans from the two frames before the step's, the first twice at first") {
  test::StepRig rig;
  Rng rng(12);
  const ForwardModel model = ForwardModel::random(8, rng, 0.5F, kThreeAndChange);
  HistoryWitness witness(model);
  rig.source = &witness;
  std::vector<std::int64_t> recorded;
  for (int k = 0; k < 5; ++k) recorded.push_back(rig.run(ControlMode::goal).record.frame.timestamp_ms);
  REQUIRE(witness.given.size() == 5);
  using Times = std::array<std::int64_t, 3>;
  CHECK(witness.given[0] == Times{recorded[0], recorded[0], recorded[0]});
  CHECK(witness.given[1] == Times{recorded[0], recorded[0], recorded[1]});
  for (std::size_t k = 2; k < 5; ++k) {
    INFO("step " << k);
    CHECK(witness.given[k] == Times{recorded[k - 2], recorded[k - 1], recorded[k]});
  }
  // After a reset the history starts again from the next frame.
  rig.step.reset();
  const std::int64_t after = rig.run(ControlMode::goal).record.frame.timestamp_ms;
  CHECK(witness.given.back() == Times{after, after, after});
}
