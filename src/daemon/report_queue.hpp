// Driver reports from the control loop, carried to a thread that may block
// on the log: the loop copies the text into a preallocated slot and never
// waits or allocates; a full queue drops the report and counts it (PX4 and
// ArduPilot count in the loop and report from elsewhere).
#pragma once

#include "spsc_queue.hpp"

#include "corvid/drivers/report.hpp"

#include <cstring>

namespace corvid {

class ReportQueue {
 public:
  struct Item {
    Severity severity = Severity::info;
    char text[ReportText::kCapacity] = {};
  };

  // The producer: one thread only (the one that runs the drivers).
  void push(Severity severity, const char* text) {
    Item item;
    item.severity = severity;
    std::strncpy(item.text, text, sizeof item.text - 1);
    queue_.push(item);
  }
  ReportSink sink() {
    return [this](Severity severity, const char* text) { push(severity, text); };
  }
  // The consumer: `use(const Item&)` for each report, oldest first.
  template <typename Use>
  void drain(Use&& use) {
    Item item;
    while (queue_.pop(item)) use(item);
  }
  std::uint64_t dropped() const { return queue_.dropped(); }

 private:
  // Reports come on transitions only; 64 covers all eight sonars and the
  // bus and motor driver changing state within one writer wake-up.
  SpscQueue<Item, 64> queue_;
};

}  // namespace corvid
