// The control socket's protocol: one JSON object per line each way.
//   -> {"request": "status"}            <- {"ok": true, ...}
//   -> {"request": "set_goal", "goal": "maximize_distances"}   (or a taught goal's name)
//   -> {"request": "teach_goal", "name": "dock", "frames": 5} / "list_goals" / {"request": "forget_goal", "name":
//   "dock"}
//   -> {"request": "set_mode", "mode": "explore"}   (or "manual": then drive it)
//   -> {"request": "drive", "forward": 0.5, "turn": 0.0}   (manual mode; again within kDeadman_ms, or it stops)
//   -> {"request": "set_epsilon", "epsilon": 0.1}
//   -> {"request": "arm"} / "disarm" / "pause" / "resume" / "train_now" / "model_info" / "model_rollback" / "subscribe"
//   -> {"request": "reload"}  <- {"ok": ..., "applied": [{"key", "when"}], "refused": [{"key", "reason"}]}
//   -> {"request": "fault", "device": "sonar", "position": 3, "fault": "nack"}   (simulated robot only)
//   -> {"request": "model_load", "name": "model.bin", "model": "<the file, base64>"}
//      <- {"ok": true|false, "accepted": ..., "reason": ..., "error": reason when refused, figures}
// Errors: {"ok": false, "error": "..."}.
#pragma once

#include "corvid/base64.hpp"
#include "corvid/experience_log.hpp"
#include "corvid/model_file.hpp"
#include "corvid/result.hpp"
#include "corvid/reward.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace corvid {

// Every request but model_load fits in this, a model_load's name included.
inline constexpr std::size_t kMaxRequestEnvelopeBytes = 4096;
// A model_load line carries the largest model file this build loads in
// base64 (16244 bytes: 8 members of 16 hidden units) and its envelope:
// 25 756 bytes in all.
inline constexpr std::size_t kMaxRequestBytes = base64_encoded_size(kMaxModelFileBytes) + kMaxRequestEnvelopeBytes;

// A teaching takes this many frames unless asked otherwise (1.5 s at the
// thesis's period), at most kMaxTeachFrames.
inline constexpr int kTeachFrames = 5;
inline constexpr int kMaxTeachFrames = 50;
// Manual mode's dead-man: with no drive request for this long (wall
// clock) the loop commands a stop, whatever was asked last. corvidctl
// drive repeats its command well inside it.
inline constexpr std::int64_t kDeadman_ms = 500;

enum class RequestKind {
  status,
  set_goal,
  set_mode,
  set_epsilon,
  pause,
  resume,
  forget,
  arm,
  disarm,
  train_now,
  model_info,
  model_rollback,
  subscribe,
  fault,
  reload,
  model_load,
  teach_goal,
  list_goals,
  forget_goal,
  drive
};

// Faults the simulated robot can be given, to try the daemon's failure
// handling without breaking hardware.
// `trainer` is the training thread: a fault there tries the daemon's
// handling of an exception escaping a thread.
// `socket` is the control socket's thread: a stall there tries the watchdog's
// second condition (the loop feeds it only while that thread beats).
enum class FaultDevice : std::uint8_t { sonar, bus, motor_driver, loop, trainer, socket };
enum class FaultKind : std::uint8_t {
  none,       // clear the device's faults
  nack,       // sonar: NACKs every transfer
  no_echo,    // sonar: hears nothing
  stuck,      // sonar: reports `value` cm whatever it sees; bus: SDA held low
  unplugged,  // sonar or motor driver: gone from its bus or port
  stall,      // loop: one step takes `value` ms longer (a hung driver call); trainer: holds the model gate
              // `value` ms (a slow verification or fsync); socket: its thread sleeps `value` ms; motor
              // driver: the tracks run and the body does not move (a stalled drive, simulated robot)
  crash       // trainer: throws an exception it does not catch
};
struct FaultSpec {
  FaultDevice device = FaultDevice::sonar;
  FaultKind kind = FaultKind::none;
  int position = 0;  // sonar position 0..7
  int value = 0;     // cm for a stuck sonar, ms for a stall
};
const char* to_string(FaultDevice device);
const char* to_string(FaultKind kind);

struct Request {
  RequestKind kind = RequestKind::status;
  Goal goal = Goal::hold_distance;
  // set_goal of a taught goal (goal is Goal::taught), teach_goal, forget_goal.
  std::string goal_name;
  int frames = kTeachFrames;  // teach_goal: frames to take
  ControlMode mode = ControlMode::paused;
  float epsilon = 0.0F;
  MotorState drive;  // each in [-1, 1]
  FaultSpec fault;
  // model_load: the model file's bytes and the name it is reported under.
  std::vector<std::uint8_t> model_file;
  std::string model_name;
  // Not parsed: the socket thread fills it from the peer's credentials
  // (SO_PEERCRED), for the journal line of whatever moves the robot.
  std::string asked_by = "unknown peer";
};

// Never throws; every malformed line gets a message for the error reply.
Result<Request> parse_request(std::string_view line);
std::string error_reply(const std::string& message);

}  // namespace corvid
