// How drivers tell a person about trouble without flooding the log: each
// distinct condition is reported once when it starts and once when it ends,
// with the number of times it repeated in between.
#pragma once

#include <algorithm>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <functional>

namespace corvid {

enum class Severity : std::uint8_t { info, warning, error };

// Where driver messages go (the daemon plugs in a queue the loop never
// waits on; tests collect). The text lives only for the call.
using ReportSink = std::function<void(Severity, const char* message)>;

// A report's text, built on the stack: drivers report from the control
// loop, which must not touch the heap even when a fault starts or ends.
class ReportText {
 public:
  static constexpr std::size_t kCapacity = 240;
  // printf-style; a longer message is cut short, never allocated.
  __attribute__((format(printf, 2, 3))) void append(const char* format, ...) {
    if (size_ + 1 >= kCapacity) return;
    va_list args;
    va_start(args, format);
    const int n = std::vsnprintf(text_ + size_, kCapacity - size_, format, args);
    va_end(args);
    if (n > 0) size_ = std::min(size_ + static_cast<std::size_t>(n), kCapacity - 1);
  }
  const char* c_str() const { return text_; }

 private:
  char text_[kCapacity] = {};
  std::size_t size_ = 0;
};

// One condition that is either present or not (a sensor failing, a bus
// down). Formatting happens only on transitions, so the loop pays nothing
// while a condition persists. `describe` appends to a ReportText.
class Condition {
 public:
  // Returns true when this call started the condition (and reported it).
  template <typename Describe>
  bool raise(const ReportSink& sink, Severity severity, Describe&& describe) {
    ++repeats_;
    if (active_) return false;
    active_ = true;
    repeats_ = 1;
    if (sink) {
      ReportText text;
      describe(text);
      sink(severity, text.c_str());
    }
    return true;
  }
  template <typename Describe>
  bool clear(const ReportSink& sink, Describe&& describe) {
    if (!active_) return false;
    active_ = false;
    if (sink) {
      ReportText text;
      describe(text);
      text.append(" (after %llu occurrences)", static_cast<unsigned long long>(repeats_));
      sink(Severity::info, text.c_str());
    }
    return true;
  }
  bool active() const { return active_; }
  std::uint64_t repeats() const { return repeats_; }

 private:
  bool active_ = false;
  std::uint64_t repeats_ = 0;
};

}  // namespace corvid
