// The thesis's measures (7.5 and the original Evaluation object), shared by
// training, the experiment runner and the daemon.
#pragma once

#include "corvid/dataset.hpp"
#include "corvid/forward_model.hpp"
#include "corvid/result.hpp"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <vector>

namespace corvid {

// How a prediction of exactly 0, which names no direction, is scored.
enum class ZeroPrediction {
  scores_nothing,  // the thesis's: wrong unless the target is 0 too
  // Half right, what either sign scores on average when the target's noise
  // is symmetric: a predictor cannot lose by saying "no change" where it
  // has no reason to prefer a sign (the ceiling's and the naive rule).
  counts_half,
};

// Share of outputs whose sign matches the target's; a target of exactly 0
// counts as half right (the original implementation's rule).
double direction_accuracy(const Eigen::MatrixXf& predicted, const Eigen::MatrixXf& target);
// The number of outputs right by that rule (halves for zero targets): a
// sum, so the trainer can add it up over a set read in chunks.
double direction_agreements(const Eigen::Ref<const Eigen::MatrixXf>& predicted,
                            const Eigen::Ref<const Eigen::MatrixXf>& target);
// The same over the listed output rows only.
double direction_accuracy(const Eigen::MatrixXf& predicted, const Eigen::MatrixXf& target, const std::vector<int>& rows,
                          ZeroPrediction zero = ZeroPrediction::scores_nothing);

// Direction accuracy split by the size of the true (noise-free) change of
// each reading, |truth[next] - truth[last]|: below 1 cm, 1 to 3 cm, above
// 3 cm. Where the change is below the noise no predictor can do much; the
// split shows where learning is still possible.
inline constexpr int kChangeBins = 3;
inline constexpr std::array<double, kChangeBins - 1> kChangeBinEdges_cm{1.0, 3.0};
inline constexpr std::array<const char*, kChangeBins> kChangeBinNames{"below_1_cm", "1_to_3_cm", "above_3_cm"};
// The bin of a true change (metres, either sign). Truths are whole
// centimetres held as float metres: the edges are widened by 0.01 cm so
// that 1 cm and 3 cm land in the middle bin whatever the rounding.
int change_bin(float change_m);
struct DirectionByChange {
  std::array<double, kChangeBins> accuracy{};       // NaN where a bin is empty
  std::array<Eigen::Index, kChangeBins> outputs{};  // readings (pairs x sonars) in each bin
};
// `true_change_m`: 8 x N, each reading's noise-free change in metres.
DirectionByChange direction_accuracy_by_change(const Eigen::MatrixXf& predicted, const Eigen::MatrixXf& target,
                                               const Eigen::MatrixXf& true_change_m, ZeroPrediction zero);

// Root mean squared error of the predicted change in centimetres, and the
// same for the naive predictor that always says "no change".
struct RmseCm {
  double model = 0.0;
  double naive = 0.0;
};
struct RmseBySensors {
  RmseCm all, front_back, side;
};

struct PredictionMetrics {
  Eigen::Index pairs = 0;
  double direction_accuracy = 0.0;
  double direction_accuracy_front_back = 0.0;  // sensors 0, 7, 3, 4
  double direction_accuracy_side = 0.0;        // sensors 1, 2, 5, 6
  // Against the measured change clamped to the model's output range
  // (+-10 cm), as the model is trained: a jump of metres when an echo
  // appears or vanishes counts as 10 cm. `rmse_cm`/`naive_rmse_cm` are its
  // `all` row.
  RmseBySensors clamped_cm;
  // Against the raw measured change: what a user of the prediction sees.
  RmseBySensors raw_cm;
  double rmse_cm = 0.0;        // clamped_cm.all.model
  double naive_rmse_cm = 0.0;  // clamped_cm.all.naive
  double mse = 0.0;            // on the encoded targets, as trained
};

PredictionMetrics evaluate_model(const ForwardModel& model, const Dataset& data);
// The same for any predictor's outputs (8 x N, encoded as the model's).
// `zero` scores the direction of exact-zero outputs (the RMSE does not care).
PredictionMetrics evaluate_predictions(const Eigen::MatrixXf& predicted, const Dataset& data,
                                       ZeroPrediction zero = ZeroPrediction::scores_nothing);

// Two kinds of 95 % interval, used for different things:
// - within one run (the rewards of n >= 60 steps of one evaluation), the
//   thesis's 2 sd / sqrt(n) (summarize());
// - across seeds (a handful of independent runs), Student's t with n - 1
//   degrees of freedom: t(0.975, n - 1) sd / sqrt(n) (summarize_seeds()).
double student_t_975(int degrees_of_freedom);

struct SeedSummary {
  std::size_t n = 0;
  double mean = 0.0;
  double sd = 0.0;    // sample standard deviation (n - 1); 0 for n < 2
  double ci95 = 0.0;  // Student's t half-width; 0 for n < 2
};
SeedSummary summarize_seeds(const std::vector<double>& values);

// Two learners run on the same seeds and start poses: their per-seed
// differences (option - baseline, seed by seed) with Student's t interval
// on the differences. Comparing two separate intervals would throw away
// the pairing and call most real differences "overlapping".
enum class PairedVerdict { better, worse, not_significant };
const char* to_string(PairedVerdict verdict);
struct PairedDifference {
  SeedSummary difference;  // mean, sd and t half-width of option - baseline
  // The two-sided p of the same paired t test the interval is (Holm's
  // correction works on these); 1 with fewer than two seeds.
  double p = 1.0;
  // better: the interval lies wholly above 0; worse: wholly below; else
  // (or fewer than two seeds) not significant.
  PairedVerdict verdict = PairedVerdict::not_significant;
};
// Seed i of `option` pairs with seed i of `baseline`. Unequal lengths or
// no seeds at all are an error: no pairs is not a measured zero.
Result<PairedDifference> paired_difference(const std::vector<double>& option, const std::vector<double>& baseline);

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
