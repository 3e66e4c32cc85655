#include "control_protocol.hpp"

#include "config.hpp"

#include <nlohmann/json.hpp>

#include <cmath>

namespace corvid {

std::string error_reply(const std::string& message) {
  return nlohmann::json{{"ok", false}, {"error", message}}.dump();
}

Result<Request> parse_request(std::string_view line) {
  if (line.size() > kMaxRequestBytes)
    return Error{"request longer than " + std::to_string(kMaxRequestBytes) + " bytes"};
  const nlohmann::json j = nlohmann::json::parse(line.begin(), line.end(), nullptr, false);
  if (j.is_discarded()) return Error{"not a JSON object"};
  if (!j.is_object()) return Error{"a request must be a JSON object"};
  const auto it = j.find("request");
  if (it == j.end() || !it->is_string()) return Error{"missing \"request\": \"<name>\""};
  const std::string name = it->get<std::string>();
  Request r;
  if (name == "status") {
    r.kind = RequestKind::status;
  } else if (name == "set_goal") {
    r.kind = RequestKind::set_goal;
    const auto g = j.find("goal");
    const auto goal = g != j.end() && g->is_string() ? goal_from_string(g->get<std::string>()) : std::nullopt;
    if (!goal) return Error{"set_goal needs \"goal\": hold_distance, maximize_distances or keep_forward_distance"};
    r.goal = *goal;
  } else if (name == "set_mode") {
    r.kind = RequestKind::set_mode;
    const auto m = j.find("mode");
    const auto mode = m != j.end() && m->is_string() ? mode_from_string(m->get<std::string>()) : std::nullopt;
    if (!mode) return Error{"set_mode needs \"mode\": explore, goal, curriculum or paused"};
    r.mode = *mode;
  } else if (name == "set_epsilon") {
    r.kind = RequestKind::set_epsilon;
    const auto e = j.find("epsilon");
    if (e == j.end() || !e->is_number()) return Error{"set_epsilon needs \"epsilon\": a number in [0, 1]"};
    const double v = e->get<double>();
    if (!(v >= 0.0 && v <= 1.0)) return Error{"epsilon must be in [0, 1]"};
    r.epsilon = static_cast<float>(v);
  } else if (name == "pause") {
    r.kind = RequestKind::pause;
  } else if (name == "resume") {
    r.kind = RequestKind::resume;
  } else if (name == "train_now") {
    r.kind = RequestKind::train_now;
  } else if (name == "model_info") {
    r.kind = RequestKind::model_info;
  } else if (name == "model_rollback") {
    r.kind = RequestKind::model_rollback;
  } else if (name == "subscribe") {
    r.kind = RequestKind::subscribe;
  } else {
    return Error{"unknown request \"" + name + "\""};
  }
  return r;
}

}  // namespace corvid
