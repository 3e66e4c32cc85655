#include "control_protocol.hpp"

#include "config.hpp"

#include "corvid/base64.hpp"
#include "corvid/taught_goal.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <initializer_list>
#include <optional>

namespace corvid {

const char* to_string(FaultDevice device) {
  switch (device) {
    case FaultDevice::sonar: return "sonar";
    case FaultDevice::bus: return "bus";
    case FaultDevice::motor_driver: return "motor_driver";
    case FaultDevice::loop: return "loop";
    case FaultDevice::trainer: return "trainer";
    case FaultDevice::socket: return "socket";
  }
  return "unknown";
}

const char* to_string(FaultKind kind) {
  switch (kind) {
    case FaultKind::none: return "none";
    case FaultKind::nack: return "nack";
    case FaultKind::no_echo: return "no_echo";
    case FaultKind::stuck: return "stuck";
    case FaultKind::unplugged: return "unplugged";
    case FaultKind::stall: return "stall";
    case FaultKind::crash: return "crash";
  }
  return "unknown";
}

namespace {

// Which faults make sense for which device.
bool applies(FaultDevice device, FaultKind kind) {
  switch (device) {
    case FaultDevice::sonar: return kind != FaultKind::stall && kind != FaultKind::crash;
    case FaultDevice::bus: return kind == FaultKind::none || kind == FaultKind::stuck;
    case FaultDevice::motor_driver:
      return kind == FaultKind::none || kind == FaultKind::unplugged || kind == FaultKind::stall;
    case FaultDevice::loop: return kind == FaultKind::stall;
    case FaultDevice::trainer: return kind == FaultKind::crash || kind == FaultKind::stall;
    case FaultDevice::socket: return kind == FaultKind::stall;
  }
  return false;
}

// The string at `key`, or "" when it is missing or not a string.
std::string string_field(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

// The value among `candidates` whose to_string() is `text`.
template <typename Enum>
std::optional<Enum> named(const std::string& text, std::initializer_list<Enum> candidates) {
  for (Enum candidate : candidates) {
    if (text == to_string(candidate)) return candidate;
  }
  return std::nullopt;
}

Result<FaultSpec> parse_fault(const nlohmann::json& j) {
  FaultSpec f;
  const std::string device = string_field(j, "device");
  const auto known_device = named(device, {FaultDevice::sonar, FaultDevice::bus, FaultDevice::motor_driver,
                                           FaultDevice::loop, FaultDevice::trainer, FaultDevice::socket});
  if (!known_device) return Error{"fault needs \"device\": sonar, bus, motor_driver, loop, trainer or socket"};
  f.device = *known_device;
  const std::string kind = string_field(j, "fault");
  const auto known = named(kind, {FaultKind::none, FaultKind::nack, FaultKind::no_echo, FaultKind::stuck,
                                  FaultKind::unplugged, FaultKind::stall, FaultKind::crash});
  if (known) f.kind = *known;
  if (!known || !applies(f.device, f.kind)) {
    return Error{
        "\"" + kind + "\" is not a fault of the " + device +
        " (sonar: none, nack, no_echo, stuck, unplugged; bus: none, stuck; motor_driver: none, unplugged, stall; "
        "loop: stall; trainer: crash, stall; socket: stall)"};
  }
  auto integer = [&](const char* key, int lo, int hi, int& out) -> std::string {
    const auto v = j.find(key);
    if (v == j.end() || !v->is_number_integer() || v->get<std::int64_t>() < lo || v->get<std::int64_t>() > hi) {
      return std::string("fault needs \"") + key + "\": an integer in [" + std::to_string(lo) + ", " +
             std::to_string(hi) + "]";
    }
    out = static_cast<int>(v->get<std::int64_t>());
    return {};
  };
  std::string problem;
  if (f.device == FaultDevice::sonar) problem = integer("position", 0, kSensorCount - 1, f.position);
  if (problem.empty() && f.device == FaultDevice::sonar && f.kind == FaultKind::stuck) {
    problem = integer("cm", 0, 65535, f.value);
  }
  if (problem.empty() && f.kind == FaultKind::stall && f.device != FaultDevice::motor_driver) {
    problem = integer("ms", 1, 60000, f.value);
  }
  if (!problem.empty()) return Error{problem};
  return f;
}

}  // namespace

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
    const std::string wanted = string_field(j, "goal");
    const auto goal = goal_from_string(wanted);
    if (goal) {
      r.goal = *goal;
    } else if (TaughtGoal::name_error(wanted) == nullptr) {
      r.goal = Goal::taught;
      r.goal_name = wanted;
    } else {
      return Error{
          "set_goal needs \"goal\": hold_distance, maximize_distances, keep_forward_distance or a taught "
          "goal's name"};
    }
  } else if (name == "teach_goal" || name == "forget_goal") {
    r.kind = name == "teach_goal" ? RequestKind::teach_goal : RequestKind::forget_goal;
    r.goal_name = string_field(j, "name");
    if (const char* why = TaughtGoal::name_error(r.goal_name)) return Error{name + ": " + why};
    if (const auto f = j.find("frames"); r.kind == RequestKind::teach_goal && f != j.end()) {
      if (!f->is_number_integer() || f->get<long long>() < 1 || f->get<long long>() > kMaxTeachFrames) {
        return Error{"teach_goal's \"frames\" is a whole number in [1, " + std::to_string(kMaxTeachFrames) + "]"};
      }
      r.frames = f->get<int>();
    }
  } else if (name == "list_goals") {
    r.kind = RequestKind::list_goals;
  } else if (name == "set_mode") {
    r.kind = RequestKind::set_mode;
    const std::string wanted = string_field(j, "mode");
    // Manual is asked for, never configured: no file starts a robot in a
    // person's hands.
    const auto mode = wanted == "manual" ? std::optional<ControlMode>(ControlMode::manual) : mode_from_string(wanted);
    if (!mode) return Error{"set_mode needs \"mode\": explore, goal, curriculum, paused or manual"};
    r.mode = *mode;
  } else if (name == "drive") {
    r.kind = RequestKind::drive;
    float* into[2] = {&r.drive.forward, &r.drive.turn};
    const char* keys[2] = {"forward", "turn"};
    for (int k = 0; k < 2; ++k) {
      const auto v = j.find(keys[k]);
      if (v == j.end() || !v->is_number() || !(std::fabs(v->get<double>()) <= 1.0)) {
        return Error{std::string("drive needs \"") + keys[k] + "\": a number in [-1, 1]"};
      }
      *into[k] = static_cast<float>(v->get<double>());
    }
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
  } else if (name == "forget") {
    r.kind = RequestKind::forget;
  } else if (name == "arm") {
    r.kind = RequestKind::arm;
  } else if (name == "disarm") {
    r.kind = RequestKind::disarm;
  } else if (name == "train_now") {
    r.kind = RequestKind::train_now;
  } else if (name == "model_info") {
    r.kind = RequestKind::model_info;
  } else if (name == "model_rollback") {
    r.kind = RequestKind::model_rollback;
  } else if (name == "reload") {
    r.kind = RequestKind::reload;
  } else if (name == "subscribe") {
    r.kind = RequestKind::subscribe;
  } else if (name == "fault") {
    r.kind = RequestKind::fault;
    auto fault = parse_fault(j);
    if (!fault) return Error{fault.error()};
    r.fault = *fault;
  } else if (name == "model_load") {
    r.kind = RequestKind::model_load;
    auto bytes = base64_decode(string_field(j, "model"));
    if (!bytes || bytes->empty()) {
      return Error{"model_load needs \"model\": the model file in base64" +
                   (bytes ? std::string() : " (" + bytes.error() + ")")};
    }
    r.model_file = std::move(*bytes);
    r.model_name = string_field(j, "name").substr(0, 200);
    if (r.model_name.empty()) r.model_name = "the loaded model";
  } else {
    return Error{"unknown request \"" + name + "\""};
  }
  return r;
}

}  // namespace corvid
