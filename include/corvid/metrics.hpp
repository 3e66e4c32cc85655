// The thesis's measures (7.5 and the original Evaluation object), shared by
// training, the experiment runner and the daemon.
#pragma once

#include "corvid/dataset.hpp"
#include "corvid/forward_model.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace corvid {

// Share of outputs whose sign matches the target's; a target of exactly 0
// counts as half right (the original implementation's rule).
double direction_accuracy(const Eigen::MatrixXf& predicted, const Eigen::MatrixXf& target);
// The same over the listed output rows only.
double direction_accuracy(const Eigen::MatrixXf& predicted, const Eigen::MatrixXf& target,
                          const std::vector<int>& rows);

struct PredictionMetrics {
  Eigen::Index pairs = 0;
  double direction_accuracy = 0.0;
  double direction_accuracy_front_back = 0.0;  // sensors 0, 7, 3, 4
  double direction_accuracy_side = 0.0;        // sensors 1, 2, 5, 6
  double rmse_cm = 0.0;                        // predicted vs measured change
  double naive_rmse_cm = 0.0;                  // "no change" vs measured change
  double mse = 0.0;                            // on the encoded targets, as trained
};

PredictionMetrics evaluate_model(const ForwardModel& model, const Dataset& data);

// Average reward with the thesis's 95 % interval: 2 sigma / sqrt(n), sample
// variance (n - 1), reported only for n >= 60.
struct RewardSummary {
  std::size_t n = 0;
  double mean = 0.0;
  double ci95 = 0.0;
  bool has_ci = false;
};
inline constexpr std::size_t kMinSamplesForInterval = 60;
RewardSummary summarize(const std::vector<double>& values);

}  // namespace corvid
