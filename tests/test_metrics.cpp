#include "corvid/metrics.hpp"
#include "corvid/statistics.hpp"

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

TEST_CASE("RMSE against the raw and the clamped change, for all, front/back and side sensors") {
  ForwardModel model(2);  // zero weights: predicts no change, like the naive predictor
  Dataset d;
  d.inputs = Eigen::MatrixXf::Zero(kInputSize, 2);
  d.changes_m = Eigen::MatrixXf::Zero(kOutputSize, 2);
  // Sensor 0 (front) sees an echo vanish: +3 m, clamped to +10 cm. Sensor 1
  // (side) moves 2 cm. Everything else stands still.
  d.changes_m(0, 0) = 3.0F;
  d.changes_m(1, 1) = 0.02F;
  d.targets = (d.changes_m * 10.0F).cwiseMax(-1.0F).cwiseMin(1.0F);
  const PredictionMetrics m = evaluate_model(model, d);
  // Clamped: 10 cm and 2 cm among 16 outputs; front/back 10 cm among 8; side 2 cm among 8.
  CHECK(m.clamped_cm.all.naive == Approx(std::sqrt((100.0 + 4.0) / 16.0)).epsilon(1e-5));
  CHECK(m.clamped_cm.front_back.naive == Approx(std::sqrt(100.0 / 8.0)).epsilon(1e-5));
  CHECK(m.clamped_cm.side.naive == Approx(std::sqrt(4.0 / 8.0)).epsilon(1e-5));
  // Raw: 300 cm counts as it is.
  CHECK(m.raw_cm.all.naive == Approx(std::sqrt((90000.0 + 4.0) / 16.0)).epsilon(1e-5));
  CHECK(m.raw_cm.front_back.naive == Approx(std::sqrt(90000.0 / 8.0)).epsilon(1e-5));
  CHECK(m.raw_cm.side.model == Approx(std::sqrt(4.0 / 8.0)).epsilon(1e-4));
  // A zero model is the naive predictor.
  CHECK(m.clamped_cm.all.model == Approx(m.clamped_cm.all.naive));
  CHECK(m.rmse_cm == m.clamped_cm.all.model);
  CHECK(m.naive_rmse_cm == m.clamped_cm.all.naive);
}

TEST_CASE("over seeds: Student's t with n - 1 degrees of freedom") {
  CHECK(student_t_975(1) == Approx(12.706));
  CHECK(student_t_975(9) == Approx(2.262));
  CHECK(student_t_975(30) == Approx(2.042));
  CHECK(student_t_975(40) == Approx(2.021).margin(5e-4));
  CHECK(student_t_975(120) == Approx(1.980).margin(5e-4));
  CHECK(student_t_975(100000) == Approx(1.960).margin(5e-4));
  const SeedSummary s = summarize_seeds({1.0, 2.0, 3.0, 4.0});
  CHECK(s.n == 4);
  CHECK(s.mean == Approx(2.5));
  CHECK(s.sd == Approx(std::sqrt(5.0 / 3.0)));
  CHECK(s.ci95 == Approx(3.182 * std::sqrt(5.0 / 3.0) / 2.0));
  // One seed has no spread to speak of.
  const SeedSummary one = summarize_seeds({7.0});
  CHECK(one.mean == 7.0);
  CHECK(one.ci95 == 0.0);
}

TEST_CASE("Student's t two-sided p against the tables; Holm's step-down; a bootstrap that repeats") {
  // t(0.975, df) from the tables gives p = 0.05 at every df.
  CHECK(student_t_two_sided_p(12.706205, 1) == Approx(0.05).epsilon(1e-5));
  CHECK(student_t_two_sided_p(2.262157, 9) == Approx(0.05).epsilon(1e-5));
  CHECK(student_t_two_sided_p(-2.093024, 19) == Approx(0.05).epsilon(1e-5));
  CHECK(student_t_two_sided_p(1.959964, 1000000) == Approx(0.05).epsilon(1e-4));
  CHECK(student_t_two_sided_p(3.0, 5) == Approx(0.030099).epsilon(1e-4));
  CHECK(student_t_two_sided_p(2.0, 10) == Approx(0.073388).epsilon(1e-4));
  CHECK(student_t_two_sided_p(0.0, 4) == Approx(1.0));
  CHECK(std::isnan(student_t_two_sided_p(1.0, 0)));

  // Sorted 0.01, 0.03, 0.04: times 3, 2, 1, never below the one before.
  const auto holm = holm_adjust({0.01, 0.04, 0.03});
  REQUIRE(holm.size() == 3);
  CHECK(holm[0] == Approx(0.03));
  CHECK(holm[1] == Approx(0.06));
  CHECK(holm[2] == Approx(0.06));
  CHECK(holm_adjust({0.5, 0.9}) == std::vector<double>{1.0, 1.0});
  CHECK(holm_adjust({}).empty());

  const std::vector<double> x{1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  const auto mean = [&](const std::vector<std::size_t>& pick) {
    double s = 0.0;
    for (std::size_t i : pick) s += x[i];
    return s / static_cast<double>(pick.size());
  };
  const auto [lo, hi] = bootstrap_interval(x.size(), mean);
  CHECK(lo < 5.5);
  CHECK(hi > 5.5);
  CHECK(lo > 3.0);  // the mean's spread, not the values': sd 3.03 / sqrt(10) = 0.96
  CHECK(hi < 8.0);
  const auto again = bootstrap_interval(x.size(), mean);
  CHECK(again.first == lo);
  CHECK(again.second == hi);
  const auto constant = bootstrap_interval(5, [](const std::vector<std::size_t>&) { return 2.0; });
  CHECK(constant.first == 2.0);
  CHECK(constant.second == 2.0);
}
