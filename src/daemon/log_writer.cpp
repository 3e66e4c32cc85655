#include "daemon.hpp"

#include <systemd/sd-daemon.h>

#include <chrono>
#include <thread>

namespace corvid {

void Daemon::open_experience_log() {
  auto writer = ExperienceLogWriter::open(log_directory(), log_options_);
  if (!writer) {
    if (!log_degraded_.exchange(true)) {
      // Control does not depend on the log: run, degraded, and say so.
      log_->error("experience log unavailable, frames will not be recorded until it is: {}", writer.error());
    }
    return;
  }
  log_writer_ = std::move(*writer);
  log_degraded_ = false;
  const LogRecovery& rec = log_writer_->recovery();
  log_->info("experience log {}: {} segments; {} records in the newest", log_directory(), rec.segments, rec.records);
  if (rec.dropped_tail_bytes > 0) {
    log_->warn("experience log: cut {} bytes of a torn record off the newest segment", rec.dropped_tail_bytes);
  }
  for (const auto& q : rec.quarantined) log_->warn("experience log: set aside {}", q);
}

void Daemon::log_reports() {
  reports_.drain([this](const ReportQueue::Item& item) {
    if (item.severity == Severity::error) {
      log_->error("{}", item.text);
    } else if (item.severity == Severity::warning) {
      log_->warn("{}", item.text);
    } else {
      log_->info("{}", item.text);
    }
  });
}

void Daemon::writer_thread() {
  StepResult r;
  auto last_sync = std::chrono::steady_clock::now();
  std::uint64_t lost_at_degrade = 0;
  auto last_open_attempt = std::chrono::steady_clock::now();
  while (true) {
    if (!log_writer_ && std::chrono::steady_clock::now() - last_open_attempt > std::chrono::seconds(5)) {
      // The state directory may come back (a remount, space freed).
      last_open_attempt = std::chrono::steady_clock::now();
      open_experience_log();
    }
    log_reports();
    bool any = false;
    while (queue_.pop(r)) {
      any = true;
      if (log_writer_) {
        if (auto s = log_writer_->append(r.record); !s) {
          const std::uint64_t lost = log_errors_.fetch_add(1) + 1;
          if (!log_degraded_.exchange(true)) {
            lost_at_degrade = lost - 1;
            log_->error("experience log degraded, frames are being lost: {}", s.error());
            notify("STATUS=running; experience log degraded: " + s.error());
          } else if (lost % 1000 == 0) {
            log_->error("experience log still degraded ({} frames lost so far): {}", lost, s.error());
          }
        } else {
          if (log_degraded_.exchange(false)) {
            log_->info("experience log recovered: appending again after {} lost frames",
                       log_errors_.load() - lost_at_degrade);
            notify("STATUS=running; experience log recovered");
          }
          logged_.fetch_add(1, std::memory_order_relaxed);
          if (frames_since_training_.fetch_add(1) + 1 >=
              static_cast<std::uint64_t>(train_every_frames_.load(std::memory_order_relaxed))) {
            train_cv_.notify_one();
          }
        }
      } else {
        log_errors_.fetch_add(1, std::memory_order_relaxed);
      }
      {
        std::lock_guard<std::mutex> lock(latest_mutex_);
        latest_ = r;
      }
      latest_seq_.fetch_add(1, std::memory_order_release);
    }
    // At most 15 s of frames are only in the page cache when the power
    // goes; by the clock, not a frame count, so a simulation at full speed
    // does not sync hundreds of times a second.
    if (log_writer_ && std::chrono::steady_clock::now() - last_sync > std::chrono::seconds(15)) {
      log_writer_->sync();
      last_sync = std::chrono::steady_clock::now();
    }
    if (!any) {
      if (stopping_.load()) break;
      // 20 ms holds 1/15 of a real period; a simulation at full speed fills
      // the queue in a few milliseconds.
      std::this_thread::sleep_for(std::chrono::milliseconds(options_.time_scale > 0.0 ? 20 : 1));
    }
  }
  if (log_writer_) log_writer_->sync();
  log_reports();
}

}  // namespace corvid
