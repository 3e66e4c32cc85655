#include "corvid/metrics.hpp"

#include <cmath>
#include <numeric>

namespace corvid {
namespace {

double agreement(float predicted, float target) {
  if (target == 0.0F) return 0.5;
  return (predicted > 0.0F) == (target > 0.0F) && predicted != 0.0F ? 1.0 : 0.0;
}

}  // namespace

double direction_accuracy(const Eigen::MatrixXf& predicted, const Eigen::MatrixXf& target,
                          const std::vector<int>& rows) {
  if (target.cols() == 0 || rows.empty()) return 0.0;
  double right = 0.0;
  for (Eigen::Index c = 0; c < target.cols(); ++c) {
    for (int r : rows) right += agreement(predicted(r, c), target(r, c));
  }
  return right / (static_cast<double>(target.cols()) * static_cast<double>(rows.size()));
}

double direction_accuracy(const Eigen::MatrixXf& predicted, const Eigen::MatrixXf& target) {
  std::vector<int> rows(static_cast<std::size_t>(target.rows()));
  std::iota(rows.begin(), rows.end(), 0);
  return direction_accuracy(predicted, target, rows);
}

PredictionMetrics evaluate_model(const ForwardModel& model, const Dataset& data) {
  PredictionMetrics m;
  m.pairs = data.size();
  if (m.pairs == 0) return m;
  const Eigen::MatrixXf predicted = model.predict_batch(data.inputs);
  m.direction_accuracy = direction_accuracy(predicted, data.targets);
  m.direction_accuracy_front_back =
      direction_accuracy(predicted, data.targets, {kFrontBackSensors.begin(), kFrontBackSensors.end()});
  m.direction_accuracy_side = direction_accuracy(predicted, data.targets, {kSideSensors.begin(), kSideSensors.end()});
  const double count = static_cast<double>(predicted.size());
  // Outputs and targets are in units of 10 cm. Changes beyond +-10 cm
  // (mostly an echo appearing or vanishing, a jump of metres) count as
  // +-10 cm: no predictor of this output range can do better, and a few such
  // jumps would otherwise swamp every other error.
  const Eigen::ArrayXXd predicted_cm = predicted.cast<double>().array() * 10.0;
  const Eigen::ArrayXXd measured_cm = data.targets.cast<double>().array() * 10.0;
  m.rmse_cm = std::sqrt((predicted_cm - measured_cm).square().sum() / count);
  m.naive_rmse_cm = std::sqrt(measured_cm.square().sum() / count);
  m.mse = (predicted - data.targets).cast<double>().array().square().sum() / count;
  return m;
}

RewardSummary summarize(const std::vector<double>& values) {
  RewardSummary s;
  s.n = values.size();
  if (s.n == 0) return s;
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(s.n);
  if (s.n >= kMinSamplesForInterval) {
    double ss = 0.0;
    for (double v : values) ss += (v - s.mean) * (v - s.mean);
    const double sd = std::sqrt(ss / static_cast<double>(s.n - 1));
    s.ci95 = 2.0 * sd / std::sqrt(static_cast<double>(s.n));
    s.has_ci = true;
  }
  return s;
}

}  // namespace corvid
