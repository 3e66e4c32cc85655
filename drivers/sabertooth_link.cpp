#include "corvid/drivers/sabertooth_link.hpp"

#include "corvid/clock.hpp"

#include <algorithm>
#include <cstring>

namespace corvid {

SabertoothLink::SabertoothLink(SerialPort& port, const SabertoothConfig& config, ReportSink loop_sink,
                               ReportSink supervisor_sink, LinkBackoff backoff)
    : port_(port),
      tracks_(port, config),
      loop_sink_(std::move(loop_sink)),
      supervisor_sink_(std::move(supervisor_sink)),
      backoff_(backoff),
      deadband_(config.deadband),
      max_power_(config.max_power),
      delay_ms_(backoff.initial_ms) {}

bool SabertoothLink::set_power_limits(float deadband, float max_power) {
  SabertoothConfig next = tracks_.config();
  next.deadband = deadband;
  next.max_power = max_power;
  // validate() builds a message (allocates) only on failure, and the loop
  // hands over values the configuration already checked.
  if (!validate(next).empty()) return false;
  deadband_ = deadband;
  max_power_ = max_power;
  limits_pending_ = true;
  return true;
}

bool SabertoothLink::stands_still(MotorState motors) const {
  // The limits the next drive() hands over; the rest of the configuration
  // (protocol, mixing) never changes, so reading it while the supervisor
  // owns the Sabertooth races with nothing.
  SabertoothConfig next = tracks_.config();
  next.deadband = deadband_;
  next.max_power = max_power_;
  return corvid::stands_still(motors, next);
}

bool SabertoothLink::drive(MotorState motors) {
  if (!up_.load(std::memory_order_acquire)) return false;
  if (limits_pending_) limits_pending_ = !tracks_.set_power_limits(deadband_, max_power_);
  const SerialResult r = tracks_.drive(motors);
  if (r.ok()) {
    // The supervisor says it came back; nothing more to say here.
    write_failed_.clear(ReportSink{}, [](ReportText&) {});
    return true;
  }
  write_errors_.fetch_add(1, std::memory_order_relaxed);
  write_failed_.raise(loop_sink_, Severity::error, [&](ReportText& t) {
    t.append("motor driver on %s: write failed: %s (errno %d); the Sabertooth's serial timeout stops the tracks",
             port_.name().c_str(), std::strerror(r.error), r.error);
  });
  // The supervisor owns the port from here: it closes and reopens it.
  up_.store(false, std::memory_order_release);
  wake_.notify_one();
  return false;
}

bool SabertoothLink::stop() {
  if (!up_.load(std::memory_order_acquire)) return false;
  return tracks_.stop().ok();
}

bool SabertoothLink::supervise(std::int64_t now_ms) {
  if (up_.load(std::memory_order_acquire)) return true;
  if (now_ms < next_attempt_ms_) return false;
  attempts_.fetch_add(1, std::memory_order_relaxed);
  port_.close();
  SerialResult r = port_.open();
  if (r.ok()) r = tracks_.start();
  if (!r.ok()) {
    next_attempt_ms_ = now_ms + delay_ms_;
    open_failed_.raise(supervisor_sink_, Severity::error, [&](ReportText& t) {
      // An open's message is the cause; a write's (the start's packets) is errno.
      t.append("motor driver on %s: %s", port_.name().c_str(),
               r.message.empty() ? std::strerror(r.error) : r.message.c_str());
      t.append("; retrying every %lld ms at most", static_cast<long long>(backoff_.max_ms));
    });
    delay_ms_ = std::min(delay_ms_ * 2, backoff_.max_ms);
    return false;
  }
  delay_ms_ = backoff_.initial_ms;
  next_attempt_ms_ = 0;
  const auto describe = [&](ReportText& t) { t.append("motor driver on %s: connected again", port_.name().c_str()); };
  if (open_failed_.active()) {
    open_failed_.clear(supervisor_sink_, describe);
  } else if (ever_up_ && supervisor_sink_) {
    ReportText t;
    describe(t);
    supervisor_sink_(Severity::info, t.c_str());
  }
  ever_up_ = true;
  connections_.fetch_add(1, std::memory_order_relaxed);
  up_.store(true, std::memory_order_release);
  return true;
}

void SabertoothLink::run_supervisor(const std::atomic<bool>& stopping) {
  const MonotonicClock clock;
  while (!stopping.load(std::memory_order_relaxed)) {
    supervise(clock.now_ms());
    // Up: sleep until the loop hands the link back. Down: until the backoff
    // ends. A notify lost between the check and the wait costs at most the
    // cap.
    const bool was_up = up();
    const std::int64_t wait_ms =
        was_up ? 1000 : std::clamp<std::int64_t>(next_attempt_ms_ - clock.now_ms(), 1, backoff_.max_ms);
    std::unique_lock<std::mutex> lock(wake_mutex_);
    wake_.wait_for(lock, std::chrono::milliseconds(wait_ms),
                   [&] { return stopping.load(std::memory_order_relaxed) || (was_up && !up()); });
  }
}

}  // namespace corvid
