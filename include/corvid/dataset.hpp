// The thesis's data filter (5.5, SensorModel): frames are split into runs
// wherever the time step is off, duplicate readings are dropped, short runs
// are dropped, and each run of n frames yields n - 2 training pairs (two
// frames of history and the next frame; a layout with a third frame gets
// the same pairs, its first with `previous` as the oldest).
#pragma once

#include "corvid/experience_log.hpp"
#include "corvid/types.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace corvid {

struct FilterParams {
  // The thesis's text says 250-350 ms; the original code used 300 +/- 150.
  std::int64_t min_step_ms = 250;
  std::int64_t max_step_ms = 350;
  std::size_t min_run_frames = 10;
  bool drop_duplicates = true;
  // Frames with a sonar that is not ok (bus error, stale, failed) carry no
  // distance worth learning; no echo and below-minimum are real readings.
  bool drop_invalid = true;
  // Evaluation frames are measurements of the learner, not experience.
  bool drop_evaluation = true;
  // The inputs each pair is encoded with (the models to be trained on them).
  InputLayout layout;
};

struct FilterReport {
  std::uint64_t frames = 0;
  std::uint64_t duplicates = 0;
  std::uint64_t invalid = 0;
  std::uint64_t evaluation = 0;
  std::uint64_t short_run_frames = 0;  // frames in runs shorter than the minimum
  std::uint64_t runs = 0;              // runs kept
  std::uint64_t short_runs = 0;
  std::uint64_t pairs = 0;
  std::uint64_t kept_frames() const { return frames - duplicates - invalid - evaluation - short_run_frames; }
};

// Training pairs as matrix columns, ready for full-batch training.
struct Dataset {
  InputLayout layout;         // how `inputs` are encoded
  Eigen::MatrixXf inputs;     // layout.input_size() x N
  Eigen::MatrixXf targets;    // 8 x N, encoded changes in [-1, 1]
  Eigen::MatrixXf changes_m;  // 8 x N, the measured change in metres (unclamped)
  // 8 x N: 1 where sonar i heard an echo in both the last and the next
  // frame, 0 where either says no echo (the change is then to or from the
  // maximum range, not a distance that moved): what Loss::skip_no_echo
  // leaves out. Empty in hand-built sets: every change counts.
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic> echoed;
  // Timestamp of each pair's last frame (the one the change starts from),
  // to find a pair's frames again; may be empty in hand-built sets.
  std::vector<std::int64_t> last_timestamp_ms;
  Eigen::Index size() const { return inputs.cols(); }
  // Whether `echoed` marks every pair.
  bool has_echoed() const { return echoed.cols() == size(); }
  // The columns listed, in that order.
  Dataset subset(const std::vector<Eigen::Index>& columns) const;
  // The same pairs with the inputs `thinner` reads, in its order
  // (std::invalid_argument unless this layout covers it).
  Dataset rows_for(const InputLayout& thinner) const;
  Dataset head(Eigen::Index n) const;
};

// Streaming: feed frames in time order, then finish().
class DatasetBuilder {
 public:
  explicit DatasetBuilder(const FilterParams& params = {});
  void add(const ExperienceRecord& record);
  void add(const Frame& frame);
  // Room for the pairs of about `frames` frames at once: grown by doubling
  // instead, each vector holds up to twice what it needs, and corvidd locks
  // all of it (2.2 MiB of the trainer's peak at 20000 frames, 3.5 with 40 inputs).
  void reserve(std::size_t frames);
  // Closes the last run and returns the pairs; the builder is then empty.
  Dataset finish();
  const FilterReport& report() const { return report_; }

 private:
  void close_run();
  void accept(const Frame& frame);

  FilterParams params_;
  FilterReport report_;
  std::vector<Frame> run_;
  bool have_previous_ = false;
  Distances previous_distances_;
  std::vector<float> inputs_, targets_, changes_;
  std::vector<std::uint8_t> echoed_;
  std::vector<std::int64_t> timestamps_;
};

// All pairs of a log directory (helper for tools and tests).
struct LoadedDataset {
  Dataset data;
  FilterReport filter;
  LogReadReport log;
};
// `newest_records` > 0: only (about, by whole segments) the newest records.
Result<LoadedDataset> load_dataset(const std::string& log_directory, const FilterParams& params,
                                   std::uint64_t newest_records = 0);

}  // namespace corvid
