// The control socket's protocol: one JSON object per line each way.
//   -> {"request": "status"}            <- {"ok": true, ...}
//   -> {"request": "set_goal", "goal": "maximize_distances"}
//   -> {"request": "set_mode", "mode": "explore"}
//   -> {"request": "set_epsilon", "epsilon": 0.1}
//   -> {"request": "pause"} / "resume" / "train_now" / "model_info" / "model_rollback" / "subscribe"
// Errors: {"ok": false, "error": "..."}.
#pragma once

#include "corvid/experience_log.hpp"
#include "corvid/result.hpp"
#include "corvid/reward.hpp"

#include <cstddef>
#include <string>
#include <string_view>

namespace corvid {

inline constexpr std::size_t kMaxRequestBytes = 4096;

enum class RequestKind {
  status,
  set_goal,
  set_mode,
  set_epsilon,
  pause,
  resume,
  train_now,
  model_info,
  model_rollback,
  subscribe
};

struct Request {
  RequestKind kind = RequestKind::status;
  Goal goal = Goal::hold_distance;
  ControlMode mode = ControlMode::paused;
  float epsilon = 0.0F;
};

// Never throws; every malformed line gets a message for the error reply.
Result<Request> parse_request(std::string_view line);
std::string error_reply(const std::string& message);

}  // namespace corvid
