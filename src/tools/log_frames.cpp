#include "log_frames.hpp"

#include "corvid/actions.hpp"
#include "corvid/dataset.hpp"
#include "corvid/encoding.hpp"
#include "corvid/model_file.hpp"
#include "corvid/reward.hpp"

#include <filesystem>
#include <iomanip>

namespace corvid {

FrameRows::FrameRows(ExperienceLogReader reader, std::shared_ptr<const ForwardEnsemble> model)
    : reader_(std::move(reader)), model_(std::move(model)) {}

Result<FrameRows> FrameRows::open(const std::string& log_directory, std::shared_ptr<const ForwardEnsemble> model) {
  auto reader = ExperienceLogReader::open(log_directory);
  if (!reader) return Error{reader.error()};
  return FrameRows(std::move(*reader), std::move(model));
}

bool FrameRows::next(FrameRow& row) {
  if (!reader_.next(row.record)) return false;
  const Frame& frame = row.record.frame;
  row.step = step_++;
  row.reward = reward(row.record.goal, frame.distances_m, RewardParams{});
  // Two frames of history, as the robot's planner had them: the previous
  // one must be a step before (the training filter's gap), else a run
  // starts here and there is nothing to predict from.
  // A model with three frames sees the previous one twice where the run
  // starts, as the filter and the planner give it.
  const FilterParams gap;
  const bool history = previous_ && frame.timestamp_ms - previous_->timestamp_ms >= gap.min_step_ms &&
                       frame.timestamp_ms - previous_->timestamp_ms <= gap.max_step_ms;
  row.predicted = model_ != nullptr && history;
  if (row.predicted) {
    const MotorState next_motors = apply_action(frame.motors, row.record.action, ActionParams{});
    const Frame& oldest = before_ ? *before_ : *previous_;
    const ModelOutput out = model_->predict(encode_input(oldest, *previous_, frame, next_motors, model_->layout()));
    row.predicted_next_m = decode_prediction(frame.distances_m, out);
    row.predicted_reward = reward(row.record.goal, row.predicted_next_m, RewardParams{});
  } else {
    row.predicted_next_m.setZero();
    row.predicted_reward = 0.0F;
  }
  if (history) {
    before_ = previous_;
  } else {
    before_.reset();
  }
  previous_ = frame;
  return true;
}

Result<std::shared_ptr<const ForwardEnsemble>> model_for_log(const std::string& log_directory,
                                                             const std::string& model_path) {
  std::string path = model_path;
  if (path.empty()) {
    const std::string pulled = log_directory + "/model.bin";
    if (!std::filesystem::exists(pulled)) return std::shared_ptr<const ForwardEnsemble>();
    path = pulled;
  }
  auto loaded = load_model(path);
  if (!loaded) return Error{loaded.error()};
  return std::shared_ptr<const ForwardEnsemble>(std::make_shared<ForwardEnsemble>(loaded->ensemble));
}

Result<std::uint64_t> write_frames_csv(FrameRows& rows, std::ostream& csv) {
  // Time first and numeric, as PlotJuggler's CSV loader wants its x axis.
  csv << "time_s,timestamp_ms,step,mode,goal,action,explored,forward,turn";
  for (int i = 0; i < kSensorCount; ++i) csv << ",d" << i << "_m,status" << i;
  csv << ",reward,predicted_reward";
  for (int i = 0; i < kSensorCount; ++i) csv << ",predicted_d" << i << "_m";
  csv << '\n';
  std::uint64_t n = 0;
  FrameRow row;
  csv << std::setprecision(6);
  while (rows.next(row)) {
    const ExperienceRecord& r = row.record;
    csv << std::fixed << std::setprecision(3) << static_cast<double>(r.frame.timestamp_ms) / 1000.0;
    csv.unsetf(std::ios::floatfield);
    csv << std::setprecision(6) << ',' << r.frame.timestamp_ms << ',' << row.step << ',' << to_string(r.mode) << ','
        << to_string(r.goal) << ',' << to_string(r.action) << ',' << (r.explored ? 1 : 0) << ','
        << r.frame.motors.forward << ',' << r.frame.motors.turn;
    for (int i = 0; i < kSensorCount; ++i) {
      csv << ',' << r.frame.distances_m(i) << ',' << to_string(r.frame.status[static_cast<std::size_t>(i)]);
    }
    csv << ',' << row.reward << ',';
    // No prediction: empty cells, which pandas reads as NaN.
    if (row.predicted) csv << row.predicted_reward;
    for (int i = 0; i < kSensorCount; ++i) {
      csv << ',';
      if (row.predicted) csv << row.predicted_next_m(i);
    }
    csv << '\n';
    ++n;
  }
  return n;
}

}  // namespace corvid
