// The true yardstick on the test log: what a perfect sensor would have read
// next, against what the model predicted.
#include "corvid/sim/experiment.hpp"

#include <cmath>
#include <unordered_map>
#include <vector>

namespace corvid::sim {

namespace {

struct PairFrames {
  std::size_t last = 0, next = 0;  // indices into log.frames and log.truth
};

// Where each pair of `log.data` came from.
std::vector<PairFrames> pair_frames(const ExplorationLog& log) {
  std::unordered_map<std::int64_t, std::size_t> index;
  for (std::size_t i = 0; i < log.frames.size(); ++i) index[log.frames[i].frame.timestamp_ms] = i;
  std::vector<PairFrames> out;
  out.reserve(static_cast<std::size_t>(log.data.size()));
  for (Eigen::Index k = 0; k < log.data.size(); ++k) {
    const std::size_t i = index.at(log.data.last_timestamp_ms[static_cast<std::size_t>(k)]);
    const Distances& last = log.frames[i].frame.distances_m;
    // The pair's next frame is the next one the filter kept: it skips
    // exact repeats of the last reading.
    std::size_t next = i + 1;
    while (next + 1 < log.frames.size() && log.frames[next].frame.distances_m == last) ++next;
    out.push_back({i, next});
  }
  return out;
}

}  // namespace

Eigen::MatrixXf noise_free_outputs(const ExplorationLog& log) {
  const auto pairs = pair_frames(log);
  Eigen::MatrixXf out(kOutputSize, log.data.size());
  for (Eigen::Index k = 0; k < log.data.size(); ++k) {
    const PairFrames& p = pairs[static_cast<std::size_t>(k)];
    out.col(k) = encode_target(log.frames[p.last].frame.distances_m, log.truth[p.next]);
  }
  return out;
}

Eigen::MatrixXf true_changes_m(const ExplorationLog& log) {
  const auto pairs = pair_frames(log);
  Eigen::MatrixXf out(kOutputSize, log.data.size());
  for (Eigen::Index k = 0; k < log.data.size(); ++k) {
    const PairFrames& p = pairs[static_cast<std::size_t>(k)];
    out.col(k) = log.truth[p.next] - log.truth[p.last];
  }
  return out;
}

void measure_yardstick(const ExplorationLog& test_log, SeedResult& result) {
  const Dataset& data = test_log.data;
  if (data.size() == 0) return;
  const Eigen::MatrixXf ceiling = noise_free_outputs(test_log);
  const Eigen::MatrixXf change_m = true_changes_m(test_log);
  Eigen::MatrixXf true_change(change_m.rows(), change_m.cols());
  for (Eigen::Index k = 0; k < change_m.cols(); ++k) {
    true_change.col(k) = encode_target(Distances::Zero(), change_m.col(k));
  }
  result.oracle_test_log = evaluate_predictions(ceiling, data);
  result.ceiling_test_log = evaluate_predictions(ceiling, data, ZeroPrediction::counts_half);
  result.true_change_test_log = evaluate_predictions(true_change, data, ZeroPrediction::counts_half);
  const Eigen::MatrixXf none = Eigen::MatrixXf::Zero(data.targets.rows(), data.size());
  result.naive_by_change = direction_accuracy_by_change(none, data.targets, change_m, ZeroPrediction::counts_half);
  result.ceiling_by_change = direction_accuracy_by_change(ceiling, data.targets, change_m, ZeroPrediction::counts_half);
}

}  // namespace corvid::sim
