// Which training a robot's retrain is (issue 38): a warm start from the
// model in use, or a full model selection. On the Cortex-A8 the thesis's
// selection (8 sizes x 3 restarts) of one learning phase (5000 frames)
// takes 7-11 minutes and a warm start 25-42 s (docs/performance.md), so the routine
// retrain is the warm start; a full selection still runs now and then, on
// the trainer's idle-priority thread while the old model drives, so that
// the model's size follows the data and a warm start that has stopped
// improving is replaced. Either way the gate decides what drives.
#pragma once

#include <cstdint>
#include <string>

namespace corvid {

struct RetrainSchedule {
  // A model in use trained on at least this many pairs is retrained from
  // its weights; 0 selects anew every time, as the thesis does.
  int warm_start_pairs = 400;
  // A full selection once this many frames were logged since the last one
  // (a restart counts afresh); 0: never by the frame count.
  int full_selection_every_frames = 10000;
  // A full selection after this many warm candidates in a row lost at the
  // gate (the warm start has stalled); 0: never for that.
  int full_selection_after_rejections = 2;
};

// What the schedule knows of the trainings so far.
struct RetrainHistory {
  std::uint64_t frames_since_selection = 0;
  int warm_rejections_in_row = 0;
  // Trained on by the model in use (its file records it), and whether it
  // reads the inputs this training's pairs carry.
  std::uint64_t model_pairs = 0;
  bool model_layout_matches = true;

  // A training's outcome, to keep the history.
  void trained(bool warm, bool accepted);
};

struct RetrainChoice {
  bool warm = false;
  std::string why;  // for the journal and the status, e.g. "2 warm starts rejected in a row"
};

RetrainChoice choose_retrain(const RetrainSchedule& schedule, const RetrainHistory& history);

}  // namespace corvid
