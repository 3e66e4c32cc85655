#include "corvid/metrics.hpp"

#include <catch2/catch.hpp>

using namespace corvid;

TEST_CASE("direction accuracy on literal vectors; a zero target counts half") {
  Eigen::MatrixXf predicted(2, 3);
  Eigen::MatrixXf target(2, 3);
  predicted << 0.5F, -0.2F, 0.1F,  //
      -0.3F, 0.4F, 0.0F;
  target << 1.0F, 0.3F, 0.0F,  //
      -0.1F, 0.0F, 0.2F;
  // right, wrong, half / right, half, wrong (a zero prediction has no sign)
  CHECK(direction_accuracy(predicted, target) == Approx((1 + 0 + 0.5 + 1 + 0.5 + 0) / 6.0));
  CHECK(direction_accuracy(predicted, target, {0}) == Approx(1.5 / 3.0));
  CHECK(direction_accuracy(predicted, target, {1}) == Approx(1.5 / 3.0));
}

TEST_CASE("front/back and side accuracies use sensors {0,7,3,4} and {1,2,5,6}") {
  ForwardModel model(2);
  // Output biases: +1 on front/back sensors, -1 on side sensors.
  for (int s : kFrontBackSensors) model.output_bias()(s) = 5.0F;
  for (int s : kSideSensors) model.output_bias()(s) = -5.0F;
  Dataset d;
  d.inputs = Eigen::MatrixXf::Zero(kInputSize, 4);
  d.targets = Eigen::MatrixXf::Constant(kOutputSize, 4, 0.5F);
  d.changes_m = Eigen::MatrixXf::Constant(kOutputSize, 4, 0.05F);
  const PredictionMetrics m = evaluate_model(model, d);
  CHECK(m.pairs == 4);
  CHECK(m.direction_accuracy_front_back == Approx(1.0));
  CHECK(m.direction_accuracy_side == Approx(0.0));
  CHECK(m.direction_accuracy == Approx(0.5));
  // Naive: every change is 5 cm. Model: tanh(+-5) ~ +-1 -> +-10 cm.
  CHECK(m.naive_rmse_cm == Approx(5.0));
  CHECK(m.rmse_cm == Approx(std::sqrt((25.0 + 225.0) / 2.0)).epsilon(1e-3));
}

TEST_CASE("average reward with the thesis's 95 % interval, only from n = 60") {
  std::vector<double> values;
  for (int i = 0; i < 59; ++i) values.push_back(i % 2 == 0 ? 1.0 : 3.0);
  RewardSummary s = summarize(values);
  CHECK(s.n == 59);
  CHECK_FALSE(s.has_ci);
  values.push_back(3.0);  // 30 ones and 30 threes
  s = summarize(values);
  CHECK(s.mean == Approx(2.0));
  REQUIRE(s.has_ci);
  // Sample variance: 60 * 1 / 59; ci = 2 * sqrt(60/59) / sqrt(60).
  CHECK(s.ci95 == Approx(2.0 * std::sqrt(60.0 / 59.0) / std::sqrt(60.0)));
  CHECK(summarize({}).n == 0);
}
