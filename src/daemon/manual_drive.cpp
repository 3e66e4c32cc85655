// Manual mode: a person drives the robot (corvidctl drive), each request
// good for kDeadman_ms; the governor still has the last word over it in
// the control step, as over any plan.
#include "daemon.hpp"

#include <chrono>

namespace corvid {

namespace {

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

std::string Daemon::drive(const Request& r) {
  if (static_cast<ControlMode>(mode_.load()) != ControlMode::manual) {
    return error_reply("drive needs manual mode (corvidctl mode manual; corvidctl drive sets it)");
  }
  manual_forward_ = r.drive.forward;
  manual_turn_ = r.drive.turn;
  manual_at_ns_ = steady_ns();
  if (!armed_.load()) return nlohmann::json{{"ok", true}, {"armed", false}, {"note", disarmed_note()}}.dump();
  return nlohmann::json{{"ok", true}}.dump();
}

MotorState Daemon::manual_motors() const {
  const std::int64_t at = manual_at_ns_.load(std::memory_order_acquire);
  if (at == 0 || steady_ns() - at > kDeadman_ms * 1'000'000) return {};
  return {manual_forward_.load(std::memory_order_relaxed), manual_turn_.load(std::memory_order_relaxed)};
}

nlohmann::json Daemon::manual_json() const {
  const MotorState m = manual_motors();
  const std::int64_t at = manual_at_ns_.load();
  return {{"forward", m.forward},
          {"turn", m.turn},
          // Stopped by the dead-man: a drive request came, and none since.
          {"deadman_stopped", at != 0 && m.forward == 0.0F && m.turn == 0.0F &&
                                  (manual_forward_.load() != 0.0F || manual_turn_.load() != 0.0F)},
          {"deadman_ms", kDeadman_ms}};
}

}  // namespace corvid
