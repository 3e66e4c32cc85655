#include "corvid/retrain_schedule.hpp"

namespace corvid {

void RetrainHistory::trained(bool warm, bool accepted) {
  if (!warm) {
    // Done, whatever the gate said: the next one waits its turn again.
    frames_since_selection = 0;
    warm_rejections_in_row = 0;
  } else if (accepted) {
    warm_rejections_in_row = 0;
  } else {
    ++warm_rejections_in_row;
  }
}

RetrainChoice choose_retrain(const RetrainSchedule& schedule, const RetrainHistory& history) {
  if (schedule.warm_start_pairs <= 0) return {false, "warm starts are off"};
  if (history.model_pairs < static_cast<std::uint64_t>(schedule.warm_start_pairs)) {
    return {false, "the model in use was trained on " + std::to_string(history.model_pairs) + " pairs, fewer than " +
                       std::to_string(schedule.warm_start_pairs)};
  }
  if (!history.model_layout_matches) return {false, "the model in use reads other inputs"};
  if (schedule.full_selection_every_frames > 0 &&
      history.frames_since_selection >= static_cast<std::uint64_t>(schedule.full_selection_every_frames)) {
    return {false, std::to_string(history.frames_since_selection) + " frames since the last full selection"};
  }
  if (schedule.full_selection_after_rejections > 0 &&
      history.warm_rejections_in_row >= schedule.full_selection_after_rejections) {
    return {false, std::to_string(history.warm_rejections_in_row) + " warm starts rejected in a row"};
  }
  return {true, "a warm start"};
}

}  // namespace corvid
