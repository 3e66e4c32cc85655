#include "corvid/forward_model.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>
#include <type_traits>

using namespace corvid;

namespace {
// Two hidden units with hand-set weights; the expected outputs were computed
// with Python's math.tanh:
//   h0 = tanh(1.0 * x0 + 0.1) = tanh(0.6)   = 0.5370495669980353
//   h1 = tanh(2.0 * x1)       = tanh(-0.5)  = -0.46211715726000974
//   y0 = tanh(h0 - 0.5 h1 + 0.2)            = 0.7478717486603362
//   y1 = tanh(h1)                           = -0.4318081805950961
//   y7 = tanh(0.3) (bias only)              = 0.2913126124515909
ForwardModel hand_set() {
  ForwardModel m(2);
  m.input_weights()(0, 0) = 1.0F;
  m.hidden_bias()(0) = 0.1F;
  m.input_weights()(1, 1) = 2.0F;
  m.output_weights()(0, 0) = 1.0F;
  m.output_weights()(0, 1) = -0.5F;
  m.output_bias()(0) = 0.2F;
  m.output_weights()(1, 1) = 1.0F;
  m.output_bias()(7) = 0.3F;
  return m;
}
ModelInput input() {
  ModelInput x = ModelInput::Zero();
  x(0) = 0.5F;
  x(1) = -0.25F;
  return x;
}
}  // namespace

TEST_CASE("forward pass of a hand-set 22-2-8 network") {
  const ModelOutput y = hand_set().predict(input());
  CHECK(y(0) == Approx(0.7478717486603362).epsilon(1e-5));
  CHECK(y(1) == Approx(-0.4318081805950961).epsilon(1e-5));
  for (int i = 2; i < 7; ++i) CHECK(y(i) == Approx(0.0).margin(1e-7));
  CHECK(y(7) == Approx(0.2913126124515909).epsilon(1e-5));
}

TEST_CASE("batch forward pass matches the single-sample pass column by column") {
  Rng rng(7);
  const ForwardModel m = ForwardModel::random(8, rng);
  Eigen::MatrixXf batch(kInputSize, 5);
  for (int c = 0; c < 5; ++c)
    for (int r = 0; r < kInputSize; ++r) batch(r, c) = rng.uniform(-1.0F, 1.0F);
  const Eigen::MatrixXf out = m.predict_batch(batch);
  REQUIRE(out.rows() == kOutputSize);
  REQUIRE(out.cols() == 5);
  for (int c = 0; c < 5; ++c) {
    const ModelOutput single = m.predict(batch.col(c));
    for (int r = 0; r < kOutputSize; ++r) CHECK(out(r, c) == Approx(single(r)).margin(1e-5));
  }
}

TEST_CASE("every hidden size runs and unused units stay zero") {
  for (int h = kMinHidden; h <= kMaxHidden; ++h) {
    Rng rng(static_cast<std::uint64_t>(h));
    const ForwardModel m = ForwardModel::random(h, rng);
    CHECK(m.hidden() == h);
    CHECK(m.input_weights().bottomRows(kMaxHidden - h).isZero());
    CHECK(m.output_weights().rightCols(kMaxHidden - h).isZero());
    const ModelOutput y = m.predict(ModelInput::Constant(0.5F));
    CHECK(y.allFinite());
    CHECK((y.array().abs() <= 1.0F).all());
    CHECK(m.parameter_count() == h * 23 + 8 * (h + 1));
  }
}

TEST_CASE("a zero network predicts no change") {
  CHECK(ForwardModel(8).predict(ModelInput::Constant(0.7F)).isZero());
}

TEST_CASE("hidden sizes outside 1..32 are refused") {
  CHECK_THROWS_AS(ForwardModel(0), std::invalid_argument);
  CHECK(ForwardModel(32).hidden() == 32);
  CHECK_THROWS_AS(ForwardModel(33), std::invalid_argument);
}

TEST_CASE("non-finite weights are detected") {
  ForwardModel m = hand_set();
  CHECK(m.finite());
  m.output_bias()(3) = std::numeric_limits<float>::quiet_NaN();
  CHECK_FALSE(m.finite());
}

TEST_CASE("the same seed gives the same random network") {
  Rng a(42);
  Rng b(42);
  CHECK(ForwardModel::random(6, a) == ForwardModel::random(6, b));
  Rng c(43);
  Rng d(42);
  CHECK(ForwardModel::random(6, c) != ForwardModel::random(6, d));
}

TEST_CASE("the split pass at the padded size (older frame, newer frame, then each candidate) equals the full pass") {
  for (int h : {1, 3, 4, 5, 8, 13, 16}) {
    Rng rng(static_cast<std::uint64_t>(20 + h));
    const ForwardModel m = ForwardModel::random(h, rng);
    ModelInput x;
    for (int i = 0; i < kInputSize; ++i) x(i) = rng.uniform(-1.0F, 1.0F);
    // The full pass computed by hand over the model's own h units.
    ModelOutput full;
    for (int o = 0; o < kOutputSize; ++o) {
      double out = static_cast<double>(m.output_bias()(o));
      for (int j = 0; j < h; ++j) {
        double a = static_cast<double>(m.hidden_bias()(j));
        for (int i = 0; i < kInputSize; ++i) a += static_cast<double>(m.input_weights()(j, i) * x(i));
        out += static_cast<double>(m.output_weights()(o, j)) * std::tanh(a);
      }
      full(o) = static_cast<float>(std::tanh(out));
    }
    const ModelOutput split = with_fixed(m, [&](const auto& fixed) {
      CHECK(fixed.kHidden == (h + 3) / 4 * 4);
      const typename std::decay_t<decltype(fixed)>::Hidden history =
          fixed.older(x.head<kFrameInputs>()) + fixed.newer(x.segment<kFrameInputs>(kFrameInputs));
      return fixed.predict_from(history, {x(kInputSize - 2), x(kInputSize - 1)});
    });
    const ModelOutput predicted = m.predict(x);
    for (int i = 0; i < kOutputSize; ++i) {
      CHECK(split(i) == Approx(full(i)).margin(1e-5));
      CHECK(predicted(i) == split(i));
    }
  }
}
