// The standstill detector (StepResult::blocked_steps) told as the drivers
// tell their faults (drivers/report.hpp): once when the robot has stood
// blocked for kBlockedReportMs, with what frees it, and once when it moves
// again, with how long it stood; and each escape and stall the step
// starts, counted. Runs on the loop's thread after each step; it formats
// only on a transition, on the stack, so it never allocates.
#pragma once

#include "corvid/drivers/report.hpp"
#include "corvid/stall_detector.hpp"

#include <cstdint>
#include <utility>

namespace corvid {

class BlockedReports {
 public:
  // Long past any pause the planner makes on its own (a turn on the spot
  // takes a few steps), short enough that someone is told while near.
  static constexpr std::uint64_t kBlockedReportMs = 10'000;

  explicit BlockedReports(ReportSink sink) : sink_(std::move(sink)) {}

  // `escaping`: the step backs out over the driven trail by itself
  // (SafetyParams::escape_after_s), told once as it starts, with how long
  // the robot had stood.
  // `stalled`: StepResult::stalled, told as it starts.
  void update(std::uint64_t blocked_ms, bool escaping, int stalled) {
    if (stalled != 0) {
      const bool started = stall_.raise(sink_, Severity::warning, [&](ReportText& t) {
        t.append(
            "stalled %s: the tracks were driven %.2f m and no sonar saw the room move; that way is refused until "
            "the robot has moved %.2f m the other way or turned, and it pulls away by itself",
            stalled > 0 ? "driving forward" : "backing", static_cast<double>(StallDetector::kTravel_m),
            static_cast<double>(StallDetector::kPullAway_m));
      });
      if (started) ++stalls_;
    } else {
      stall_.clear(ReportSink{}, [](ReportText&) {});
    }
    if (escaping) {
      const bool started = escape_.raise(sink_, Severity::info, [&](ReportText& t) {
        t.append("blocked for %.1f s: backing out over the ground it came by (safety.escape_after_s)",
                 static_cast<double>(last_blocked_ms_) / 1000.0);
      });
      if (started) ++escapes_;
    } else {
      escape_.clear(ReportSink{}, [](ReportText&) {});
    }
    last_blocked_ms_ = blocked_ms;
    if (blocked_ms >= kBlockedReportMs) {
      condition_.raise(sink_, Severity::warning, [&](ReportText& t) {
        t.append(
            "blocked for %llu s: asked to drive, the governor allows no advance from here and the robot "
            "has not advanced; corvidctl forget (or a pause) clears what the governor remembers of the room",
            static_cast<unsigned long long>(blocked_ms / 1000));
      });
      stood_ms_ = blocked_ms;
    } else if (blocked_ms == 0) {
      condition_.clear(sink_, [&](ReportText& t) {
        t.append("no longer blocked: advancing again after %.1f s", static_cast<double>(stood_ms_) / 1000.0);
      });
    }
  }
  // Escapes and stalls started since the start.
  std::uint64_t escapes() const { return escapes_; }
  std::uint64_t stalls() const { return stalls_; }

 private:
  ReportSink sink_;
  Condition condition_;
  Condition escape_;
  Condition stall_;
  std::uint64_t stood_ms_ = 0;
  std::uint64_t last_blocked_ms_ = 0;
  std::uint64_t escapes_ = 0;
  std::uint64_t stalls_ = 0;
};

}  // namespace corvid
