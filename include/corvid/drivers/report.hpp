// How drivers tell a person about trouble without flooding the log: each
// distinct condition is reported once when it starts and once when it ends,
// with the number of times it repeated in between.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace corvid {

enum class Severity : std::uint8_t { info, warning, error };

// Where driver messages go (the daemon plugs in its logger; tests collect).
using ReportSink = std::function<void(Severity, const std::string&)>;

// One condition that is either present or not (a sensor failing, a bus
// down). Formatting happens only on transitions, so the loop pays nothing
// while a condition persists.
class Condition {
 public:
  // Returns true when this call started the condition (and reported it).
  template <typename Describe>
  bool raise(const ReportSink& sink, Severity severity, Describe&& describe) {
    ++repeats_;
    if (active_) return false;
    active_ = true;
    repeats_ = 1;
    if (sink) sink(severity, describe());
    return true;
  }
  template <typename Describe>
  bool clear(const ReportSink& sink, Describe&& describe) {
    if (!active_) return false;
    active_ = false;
    if (sink) sink(Severity::info, describe() + " (after " + std::to_string(repeats_) + " occurrences)");
    return true;
  }
  bool active() const { return active_; }
  std::uint64_t repeats() const { return repeats_; }

 private:
  bool active_ = false;
  std::uint64_t repeats_ = 0;
};

}  // namespace corvid
