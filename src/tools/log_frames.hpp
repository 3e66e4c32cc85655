// A robot's experience log frame by frame, as the workstation tools show
// it: each record with its index in the log (the step), the reward of its
// goal, and, given the model the robot ran, what that model predicted the
// next distances to be under the action chosen (an ensemble: its members'
// mean, what the planner planned on). The log keeps no
// predictions, so they are recomputed: with the model given, which may be
// newer than the one in force when the frame was recorded.
#pragma once

#include "corvid/ensemble.hpp"
#include "corvid/experience_log.hpp"
#include "corvid/result.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

namespace corvid {

struct FrameRow {
  std::uint64_t step = 0;  // index of the record in the log, from 0
  ExperienceRecord record;
  float reward = 0.0F;
  // Only with a model and a previous frame in the same run.
  bool predicted = false;
  Distances predicted_next_m = Distances::Zero();
  float predicted_reward = 0.0F;
};

class FrameRows {
 public:
  // `model` may be null: no predictions.
  static Result<FrameRows> open(const std::string& log_directory, std::shared_ptr<const ForwardEnsemble> model);
  bool next(FrameRow& row);
  const LogReadReport& report() const { return reader_.report(); }

 private:
  FrameRows(ExperienceLogReader reader, std::shared_ptr<const ForwardEnsemble> model);
  ExperienceLogReader reader_;
  std::shared_ptr<const ForwardEnsemble> model_;
  std::optional<Frame> previous_;
  std::optional<Frame> before_;  // the frame before previous_, when it is a step before it
  std::uint64_t step_ = 0;
};

// The model a log was pulled with (`scripts/pull-log` copies the robot's
// model.bin next to the segments), or the one named; null when neither.
Result<std::shared_ptr<const ForwardEnsemble>> model_for_log(const std::string& log_directory,
                                                             const std::string& model_path);

// The CSV of `corvid-log export --csv`: one row per frame, units in the
// header. Returns the number of rows.
Result<std::uint64_t> write_frames_csv(FrameRows& rows, std::ostream& csv);

}  // namespace corvid
