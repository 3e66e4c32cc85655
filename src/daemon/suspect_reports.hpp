// The sonars the residual monitor suspects (safety.fault_detection), told as
// the drivers tell their faults (drivers/report.hpp): once when each
// suspicion starts, once when it ends with the steps it lasted, nothing in
// between. Runs on the loop's thread after each step; it formats only on a
// transition, into a ReportText on the stack, so it never allocates.
#pragma once

#include "corvid/drivers/report.hpp"
#include "corvid/fault_detection.hpp"

#include <array>
#include <cstdint>
#include <utility>

namespace corvid {

class SuspectReports {
 public:
  explicit SuspectReports(ReportSink sink) : sink_(std::move(sink)) {}

  void update(const ResidualMonitor& monitor) {
    std::uint32_t mask = 0;
    for (int i = 0; i < kSensorCount; ++i) {
      Condition& c = conditions_[static_cast<std::size_t>(i)];
      if (monitor.suspect(i)) {
        mask |= 1U << static_cast<unsigned>(i);
        c.raise(sink_, Severity::warning, [&](ReportText& t) {
          t.append(
              "sonar %d suspect: its readings keep missing the model's predictions (score %.1f, direction "
              "agreement %.2f); treated as failed",
              i, static_cast<double>(monitor.score(i)), static_cast<double>(monitor.agreement(i)));
        });
      } else {
        // Cleared by the monitor, or forgotten with its baselines when the
        // model changed: either way no longer treated as failed.
        c.clear(sink_, [&](ReportText& t) { t.append("sonar %d no longer suspect", i); });
      }
    }
    mask_ = mask;
  }
  // Bit i: sonar i is suspect now.
  std::uint32_t mask() const { return mask_; }

 private:
  ReportSink sink_;
  std::array<Condition, kSensorCount> conditions_{};
  std::uint32_t mask_ = 0;
};

}  // namespace corvid
