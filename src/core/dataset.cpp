#include "corvid/dataset.hpp"

#include "corvid/encoding.hpp"

#include <stdexcept>
#include <string>

namespace corvid {
namespace {

Eigen::MatrixXf columns_of(const std::vector<float>& values, int rows) {
  const auto cols = static_cast<Eigen::Index>(values.size() / static_cast<std::size_t>(rows));
  return Eigen::Map<const Eigen::MatrixXf>(values.data(), rows, cols);
}

}  // namespace

Dataset Dataset::subset(const std::vector<Eigen::Index>& columns) const {
  Dataset out;
  out.layout = layout;
  const auto n = static_cast<Eigen::Index>(columns.size());
  out.inputs.resize(inputs.rows(), n);
  out.targets.resize(kOutputSize, n);
  out.changes_m.resize(kOutputSize, n);
  const bool with_echoed = has_echoed();
  if (with_echoed) out.echoed.resize(kOutputSize, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index c = columns[static_cast<std::size_t>(i)];
    out.inputs.col(i) = inputs.col(c);
    out.targets.col(i) = targets.col(c);
    out.changes_m.col(i) = changes_m.col(c);
    if (with_echoed) out.echoed.col(i) = echoed.col(c);
  }
  if (static_cast<Eigen::Index>(last_timestamp_ms.size()) == size()) {
    for (Eigen::Index c : columns) out.last_timestamp_ms.push_back(last_timestamp_ms[static_cast<std::size_t>(c)]);
  }
  return out;
}

Dataset Dataset::rows_for(const InputLayout& thinner) const {
  if (!layout.covers(thinner)) {
    throw std::invalid_argument("dataset: pairs of " + std::to_string(layout.input_size()) +
                                " inputs do not carry the " + std::to_string(thinner.input_size()) +
                                " another layout reads");
  }
  Dataset out;
  out.layout = thinner;
  out.targets = targets;
  out.changes_m = changes_m;
  out.echoed = echoed;
  out.last_timestamp_ms = last_timestamp_ms;
  const int prefix = thinner.oldest_offset();
  out.inputs.resize(thinner.input_size(), size());
  out.inputs.topRows(prefix) = inputs.topRows(prefix);
  if (thinner.oldest_frame()) {
    out.inputs.bottomRows(kFrameInputs) = inputs.middleRows(layout.oldest_offset(), kFrameInputs);
  }
  return out;
}

Dataset Dataset::head(Eigen::Index n) const {
  Dataset out;
  out.layout = layout;
  n = std::min(n, size());
  out.inputs = inputs.leftCols(n);
  out.targets = targets.leftCols(n);
  out.changes_m = changes_m.leftCols(n);
  if (has_echoed()) out.echoed = echoed.leftCols(n);
  if (static_cast<Eigen::Index>(last_timestamp_ms.size()) == size()) {
    out.last_timestamp_ms.assign(last_timestamp_ms.begin(), last_timestamp_ms.begin() + n);
  }
  return out;
}

DatasetBuilder::DatasetBuilder(const FilterParams& params) : params_(params) {}

void DatasetBuilder::add(const ExperienceRecord& record) {
  if (params_.drop_evaluation && record.mode == ControlMode::evaluate) {
    ++report_.frames;
    ++report_.evaluation;
    have_previous_ = false;
    close_run();
    return;
  }
  add(record.frame);
}

void DatasetBuilder::add(const Frame& frame) {
  ++report_.frames;
  const bool duplicate = have_previous_ && frame.distances_m == previous_distances_;
  have_previous_ = true;
  previous_distances_ = frame.distances_m;
  if (params_.drop_duplicates && duplicate) {
    // The sonars did not update: the same reading twice is no experience.
    ++report_.duplicates;
    return;
  }
  if (params_.drop_invalid) {
    for (SensorStatus s : frame.status) {
      if (s == SensorStatus::bus_error || s == SensorStatus::stale || s == SensorStatus::failed ||
          s == SensorStatus::stuck || s == SensorStatus::suspect) {
        ++report_.invalid;
        close_run();
        return;
      }
    }
  }
  accept(frame);
}

void DatasetBuilder::accept(const Frame& frame) {
  if (!run_.empty()) {
    const std::int64_t step = frame.timestamp_ms - run_.back().timestamp_ms;
    if (step < params_.min_step_ms || step > params_.max_step_ms) close_run();
  }
  run_.push_back(frame);
}

void DatasetBuilder::close_run() {
  if (run_.empty()) return;
  if (run_.size() < params_.min_run_frames || run_.size() < 3) {
    report_.short_run_frames += run_.size();
    ++report_.short_runs;
    run_.clear();
    return;
  }
  ++report_.runs;
  for (std::size_t i = 2; i < run_.size(); ++i) {
    const Frame& previous = run_[i - 2];
    const Frame& last = run_[i - 1];
    const Frame& next = run_[i];
    // A run's first pair has no frame before `previous`: a layout with
    // three frames sees `previous` twice there, as the control step's
    // first plan does, so every layout gets the same pairs.
    const Frame& oldest = i >= 3 ? run_[i - 3] : previous;
    const LayoutInput input = encode_input(oldest, previous, last, next.motors, params_.layout);
    inputs_.insert(inputs_.end(), input.data(), input.data() + input.size());
    const ModelOutput target = encode_target(last.distances_m, next.distances_m);
    targets_.insert(targets_.end(), target.data(), target.data() + kOutputSize);
    const Distances change = next.distances_m - last.distances_m;
    changes_.insert(changes_.end(), change.data(), change.data() + kOutputSize);
    for (std::size_t s = 0; s < static_cast<std::size_t>(kSensorCount); ++s) {
      echoed_.push_back(last.status[s] != SensorStatus::no_echo && next.status[s] != SensorStatus::no_echo ? 1 : 0);
    }
    timestamps_.push_back(last.timestamp_ms);
    ++report_.pairs;
  }
  run_.clear();
}

void DatasetBuilder::reserve(std::size_t frames) {
  run_.reserve(frames);
  inputs_.reserve(frames * static_cast<std::size_t>(params_.layout.input_size()));
  targets_.reserve(frames * static_cast<std::size_t>(kOutputSize));
  changes_.reserve(frames * static_cast<std::size_t>(kOutputSize));
  echoed_.reserve(frames * static_cast<std::size_t>(kSensorCount));
  timestamps_.reserve(frames);
}

Dataset DatasetBuilder::finish() {
  close_run();
  Dataset out;
  out.layout = params_.layout;
  // Each vector is freed as soon as its matrix is made: clear() keeps the
  // capacity, and corvidd locks every page the heap touches (issue #13).
  out.inputs = columns_of(inputs_, params_.layout.input_size());
  std::vector<float>().swap(inputs_);
  out.targets = columns_of(targets_, kOutputSize);
  std::vector<float>().swap(targets_);
  out.changes_m = columns_of(changes_, kOutputSize);
  std::vector<float>().swap(changes_);
  out.echoed = Eigen::Map<const Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic>>(
      echoed_.data(), kOutputSize, static_cast<Eigen::Index>(echoed_.size() / static_cast<std::size_t>(kSensorCount)));
  std::vector<std::uint8_t>().swap(echoed_);
  out.last_timestamp_ms = std::move(timestamps_);
  timestamps_.clear();
  have_previous_ = false;
  return out;
}

Result<LoadedDataset> load_dataset(const std::string& log_directory, const FilterParams& params,
                                   std::uint64_t newest_records) {
  auto reader = ExperienceLogReader::open(log_directory, newest_records);
  if (!reader) return Error{reader.error()};
  DatasetBuilder builder(params);
  builder.reserve(static_cast<std::size_t>(reader->records_expected()));
  ExperienceRecord record;
  while (reader->next(record)) builder.add(record);
  LoadedDataset loaded{builder.finish(), builder.report(), reader->report()};
  return loaded;
}

}  // namespace corvid
