#include "corvid/metrics.hpp"

#include "corvid/statistics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

namespace corvid {
namespace {

double agreement(float predicted, float target, ZeroPrediction zero = ZeroPrediction::scores_nothing) {
  if (target == 0.0F) return 0.5;
  if (predicted == 0.0F) return zero == ZeroPrediction::counts_half ? 0.5 : 0.0;
  return (predicted > 0.0F) == (target > 0.0F) ? 1.0 : 0.0;
}

}  // namespace

double direction_agreements(const Eigen::Ref<const Eigen::MatrixXf>& predicted,
                            const Eigen::Ref<const Eigen::MatrixXf>& target) {
  double right = 0.0;
  for (Eigen::Index c = 0; c < target.cols(); ++c) {
    for (Eigen::Index r = 0; r < target.rows(); ++r) right += agreement(predicted(r, c), target(r, c));
  }
  return right;
}

double direction_accuracy(const Eigen::MatrixXf& predicted, const Eigen::MatrixXf& target, const std::vector<int>& rows,
                          ZeroPrediction zero) {
  if (target.cols() == 0 || rows.empty()) return 0.0;
  double right = 0.0;
  for (Eigen::Index c = 0; c < target.cols(); ++c) {
    for (int r : rows) right += agreement(predicted(r, c), target(r, c), zero);
  }
  return right / (static_cast<double>(target.cols()) * static_cast<double>(rows.size()));
}

double direction_accuracy(const Eigen::MatrixXf& predicted, const Eigen::MatrixXf& target) {
  std::vector<int> rows(static_cast<std::size_t>(target.rows()));
  std::iota(rows.begin(), rows.end(), 0);
  return direction_accuracy(predicted, target, rows);
}

static_assert(kChangeBins == 3, "change_bin knows three bins");
int change_bin(float change_m) {
  constexpr double kSlack_cm = 0.01;
  const double cm = std::fabs(static_cast<double>(change_m)) * 100.0;
  if (cm < kChangeBinEdges_cm[0] - kSlack_cm) return 0;
  if (cm <= kChangeBinEdges_cm[1] + kSlack_cm) return 1;
  return 2;
}

DirectionByChange direction_accuracy_by_change(const Eigen::MatrixXf& predicted, const Eigen::MatrixXf& target,
                                               const Eigen::MatrixXf& true_change_m, ZeroPrediction zero) {
  std::array<double, kChangeBins> right{};
  DirectionByChange out;
  for (Eigen::Index c = 0; c < target.cols(); ++c) {
    for (Eigen::Index r = 0; r < target.rows(); ++r) {
      const auto bin = static_cast<std::size_t>(change_bin(true_change_m(r, c)));
      right[bin] += agreement(predicted(r, c), target(r, c), zero);
      ++out.outputs[bin];
    }
  }
  for (std::size_t b = 0; b < right.size(); ++b) {
    out.accuracy[b] =
        out.outputs[b] == 0 ? std::numeric_limits<double>::quiet_NaN() : right[b] / static_cast<double>(out.outputs[b]);
  }
  return out;
}

namespace {

RmseCm rmse_of(const Eigen::ArrayXXd& predicted_cm, const Eigen::ArrayXXd& measured_cm,
               const std::array<int, 4>* rows) {
  double model = 0.0, naive = 0.0;
  Eigen::Index count = 0;
  for (Eigen::Index r = 0; r < measured_cm.rows(); ++r) {
    if (rows != nullptr && std::find(rows->begin(), rows->end(), static_cast<int>(r)) == rows->end()) continue;
    model += (predicted_cm.row(r) - measured_cm.row(r)).square().sum();
    naive += measured_cm.row(r).square().sum();
    count += measured_cm.cols();
  }
  if (count == 0) return {};
  return {std::sqrt(model / static_cast<double>(count)), std::sqrt(naive / static_cast<double>(count))};
}

RmseBySensors rmse_by_sensors(const Eigen::ArrayXXd& predicted_cm, const Eigen::ArrayXXd& measured_cm) {
  return {rmse_of(predicted_cm, measured_cm, nullptr), rmse_of(predicted_cm, measured_cm, &kFrontBackSensors),
          rmse_of(predicted_cm, measured_cm, &kSideSensors)};
}

}  // namespace

PredictionMetrics evaluate_model(const ForwardModel& model, const Dataset& data) {
  if (data.size() == 0) return {};
  return evaluate_predictions(model.predict_batch(data.inputs, data.layout), data);
}

PredictionMetrics evaluate_predictions(const Eigen::MatrixXf& predicted, const Dataset& data, ZeroPrediction zero) {
  PredictionMetrics m;
  m.pairs = data.size();
  if (m.pairs == 0) return m;
  std::vector<int> all(static_cast<std::size_t>(data.targets.rows()));
  std::iota(all.begin(), all.end(), 0);
  m.direction_accuracy = direction_accuracy(predicted, data.targets, all, zero);
  m.direction_accuracy_front_back =
      direction_accuracy(predicted, data.targets, {kFrontBackSensors.begin(), kFrontBackSensors.end()}, zero);
  m.direction_accuracy_side =
      direction_accuracy(predicted, data.targets, {kSideSensors.begin(), kSideSensors.end()}, zero);
  // Outputs and targets are in units of 10 cm.
  const Eigen::ArrayXXd predicted_cm = predicted.cast<double>().array() * 10.0;
  m.clamped_cm = rmse_by_sensors(predicted_cm, data.targets.cast<double>().array() * 10.0);
  m.raw_cm = rmse_by_sensors(predicted_cm, data.changes_m.cast<double>().array() * 100.0);
  m.rmse_cm = m.clamped_cm.all.model;
  m.naive_rmse_cm = m.clamped_cm.all.naive;
  m.mse = (predicted - data.targets).cast<double>().array().square().sum() / static_cast<double>(predicted.size());
  return m;
}

double student_t_975(int df) {
  // t(0.975, df) for df = 1..30 (standard tables, 3 decimals).
  static constexpr double kTable[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                      2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                                      2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (df < 1) return std::numeric_limits<double>::quiet_NaN();
  if (df <= 30) return kTable[df - 1];
  // Beyond the table, the Cornish-Fisher expansion around the normal
  // quantile (error < 1e-4 from df = 30 on).
  const double z = 1.959963984540054, n = df;
  const double z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z;
  return z + (z3 + z) / (4 * n) + (5 * z5 + 16 * z3 + 3 * z) / (96 * n * n) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * n * n * n);
}

SeedSummary summarize_seeds(const std::vector<double>& values) {
  SeedSummary s;
  s.n = values.size();
  if (s.n == 0) return s;
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(s.n);
  if (s.n < 2) return s;
  double ss = 0.0;
  for (double v : values) ss += (v - s.mean) * (v - s.mean);
  s.sd = std::sqrt(ss / static_cast<double>(s.n - 1));
  s.ci95 = student_t_975(static_cast<int>(s.n) - 1) * s.sd / std::sqrt(static_cast<double>(s.n));
  return s;
}

const char* to_string(PairedVerdict verdict) {
  switch (verdict) {
    case PairedVerdict::better: return "better";
    case PairedVerdict::worse: return "worse";
    case PairedVerdict::not_significant: return "n.s.";
  }
  return "n.s.";
}

Result<PairedDifference> paired_difference(const std::vector<double>& option, const std::vector<double>& baseline) {
  if (option.size() != baseline.size()) {
    return Error{"no pairs: " + std::to_string(option.size()) + " seeds' values against " +
                 std::to_string(baseline.size())};
  }
  if (option.empty()) return Error{"no pairs: no seeds' values"};
  PairedDifference p;
  std::vector<double> difference(option.size());
  for (std::size_t i = 0; i < option.size(); ++i) difference[i] = option[i] - baseline[i];
  p.difference = summarize_seeds(difference);
  if (p.difference.n >= 2) {
    if (p.difference.mean - p.difference.ci95 > 0.0) p.verdict = PairedVerdict::better;
    if (p.difference.mean + p.difference.ci95 < 0.0) p.verdict = PairedVerdict::worse;
    const double se = p.difference.sd / std::sqrt(static_cast<double>(p.difference.n));
    // Seeds that all differ by the same amount: certain, unless by none.
    p.p = se > 0.0 ? student_t_two_sided_p(p.difference.mean / se, static_cast<int>(p.difference.n) - 1)
                   : (p.difference.mean == 0.0 ? 1.0 : 0.0);
  }
  return p;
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
