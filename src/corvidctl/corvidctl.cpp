// corvidctl: operate a running corvidd over its control socket.
#include "corvidctl_connection.hpp"
#include "corvidctl_drive.hpp"
#include "corvidctl_views.hpp"
#include "dashboard.hpp"

#include "corvid/base64.hpp"
#include "corvid/file_io.hpp"
#include "corvid/model_file.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <vector>

namespace {

using corvidctl::Connection;
using nlohmann::json;

// The request that hands a model file to the daemon. The file is checked
// here with the daemon's own parser, so a model this build cannot run is
// refused with the reason before it is sent; the daemon checks again.
corvid::Result<json> model_load_request(const std::string& path) {
  auto bytes = corvid::read_whole_file(path, 1U << 20U);
  if (!bytes) return corvid::Error{bytes.error()};
  if (auto parsed = corvid::parse_model(bytes->data(), bytes->size(), path); !parsed) {
    return corvid::Error{"model refused: " + parsed.error()};
  }
  // The base name keeps the request inside the protocol's line limit.
  const std::string name = path.substr(path.find_last_of('/') + 1);
  return json{
      {"request", "model_load"}, {"name", name}, {"model", corvid::base64_encode(bytes->data(), bytes->size())}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"corvidctl: operate a running corvidd"};
  app.name("corvidctl");
  app.require_subcommand(1);
  std::string socket = "/run/corvid/control.sock";
  bool as_json = false;
  app.add_option("--socket,-s", socket, "control socket")->capture_default_str();
  // A daemon whose socket thread is stuck must not hang a script: every
  // request is answered in milliseconds, model load within seconds.
  double timeout_s = 30.0;
  app.add_option("--timeout", timeout_s, "seconds to wait for the daemon's answer")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--json", as_json, "print the daemon's JSON replies (status: the whole status object)");
  std::string name, which = "info";
  double epsilon = 0.0;
  auto* status = app.add_subcommand("status", "mode, goal, loop timing, training and the last step");
  auto* goal = app.add_subcommand(
      "goal", "set the goal; goal teach NAME: teach one where the robot stands; goal list; goal forget NAME");
  std::string taught;
  int teach_frames = 5;
  goal->add_option("NAME", name,
                   "hold_distance, maximize_distances, keep_forward_distance, a taught goal's name, or teach, list "
                   "or forget")
      ->required();
  goal->add_option("TAUGHT", taught, "teach and forget: the taught goal's name");
  goal->add_option("--frames", teach_frames, "teach: frames to take (one a period) while the robot stands")
      ->capture_default_str()
      ->check(CLI::Range(1, 50));
  auto* mode = app.add_subcommand("mode", "set the mode");
  mode->add_option("NAME", name, "explore, goal, curriculum, manual (driven by `corvidctl drive`) or paused")
      ->required();
  auto* eps = app.add_subcommand("epsilon", "set the exploration probability");
  eps->add_option("X", epsilon, "0..1")->required();
  auto* pause = app.add_subcommand("pause", "stop the tracks (sonars keep reading)");
  float drive_speed = 0.5F;
  auto* drive = app.add_subcommand(
      "drive", "drive by hand from the keyboard (manual mode; the governor still rules; leaving pauses)");
  drive->add_option("--speed", drive_speed, "the speed w, s, a and d start at")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 1.0));
  std::string drive_keys;
  drive->add_option("--keys", drive_keys,
                    "act on these keys, one a beat (0.15 s), instead of the keyboard; '.' holds a beat");
  auto* resume = app.add_subcommand("resume", "leave pause (a disarmed robot stays disarmed)");
  auto* forget = app.add_subcommand(
      "forget", "clear what the safety governor remembers of the room, for a robot held by echoes it cannot clear");
  auto* arm = app.add_subcommand("arm", "let the tracks move: every start is disarmed until this");
  auto* disarm = app.add_subcommand("disarm", "stop the tracks until the next arm (sonars keep reading)");
  auto* train = app.add_subcommand("train", "train now instead of waiting for enough new frames");
  std::string model_file;
  auto* model = app.add_subcommand("model", "the forward model in use, roll back to the previous one, or offer one");
  model->add_option("WHAT", which, "info, rollback or load")->check(CLI::IsMember({"info", "rollback", "load"}));
  model->add_option("FILE", model_file, "load: the model file the daemon verifies and takes only if it passes")
      ->check(CLI::ExistingFile);
  auto* reload = app.add_subcommand("reload", "read the configuration file again (as systemctl reload corvid)");
  auto* watch = app.add_subcommand("watch", "live view of the robot (Ctrl-C to leave)");
  std::string device, fault_kind;
  int position = 0, amount = 0;
  auto* fault = app.add_subcommand("fault", "simulated robot only: inject a fault (none clears it)");
  fault->add_option("DEVICE", device, "sonar, bus, motor_driver, loop, trainer or socket")->required();
  fault->add_option("FAULT", fault_kind, "none, nack, no_echo, stuck, unplugged, stall or crash")->required();
  fault->add_option("--position", position, "sonar position 0..7");
  fault->add_option("--cm", amount, "what a stuck sonar reports");
  fault->add_option("--ms", amount, "how long the loop or the socket thread stalls");
  corvid::dashboard::Options dashboard_options;
  auto* dashboard = corvid::dashboard::add_subcommand(app, dashboard_options);
  CLI11_PARSE(app, argc, argv);
  if (dashboard->parsed()) {
    dashboard_options.socket = socket;
    return corvid::dashboard::run(dashboard_options);
  }

  if (drive->parsed()) return corvidctl::drive(socket, timeout_s, drive_speed, drive_keys);
  json request;
  if (status->parsed()) request = {{"request", "status"}};
  const bool goal_words = name == "teach" || name == "forget" || name == "list";
  if (goal->parsed()) {
    if (goal_words && name != "list" && taught.empty()) {
      std::cerr << "corvidctl: goal " << name << " needs the taught goal's name\n";
      return 2;
    }
    if ((!goal_words || name == "list") && !taught.empty()) {
      std::cerr << "corvidctl: goal " << name << " takes no second name\n";
      return 2;
    }
    if (name == "teach") {
      request = {{"request", "teach_goal"}, {"name", taught}, {"frames", teach_frames}};
    } else if (name == "forget") {
      request = {{"request", "forget_goal"}, {"name", taught}};
    } else if (name == "list") {
      request = {{"request", "list_goals"}};
    } else {
      request = {{"request", "set_goal"}, {"goal", name}};
    }
  }
  if (mode->parsed()) request = {{"request", "set_mode"}, {"mode", name}};
  if (eps->parsed()) request = {{"request", "set_epsilon"}, {"epsilon", epsilon}};
  if (pause->parsed()) request = {{"request", "pause"}};
  if (resume->parsed()) request = {{"request", "resume"}};
  if (forget->parsed()) request = {{"request", "forget"}};
  if (arm->parsed()) request = {{"request", "arm"}};
  if (disarm->parsed()) request = {{"request", "disarm"}};
  if (train->parsed()) request = {{"request", "train_now"}};
  if (model->parsed() && which == "load") {
    auto offered = model_load_request(model_file);
    if (!offered) {
      std::cerr << "corvidctl: " << offered.error() << "\n";
      return 1;
    }
    request = *offered;
  } else if (model->parsed()) {
    if (!model_file.empty()) {
      std::cerr << "corvidctl: model " << which << " takes no FILE\n";
      return 2;
    }
    request = {{"request", which == "rollback" ? "model_rollback" : "model_info"}};
  }
  if (watch->parsed()) request = {{"request", "subscribe"}};
  if (reload->parsed()) request = {{"request", "reload"}};
  if (fault->parsed()) {
    request = {{"request", "fault"}, {"device", device}, {"fault", fault_kind}, {"position", position}};
    request[fault_kind == "stall" ? "ms" : "cm"] = amount;
  }

  Connection c(socket);
  if (!c.error().empty()) {
    std::cerr << "corvidctl: " << c.error() << "\n";
    return 1;
  }
  std::string line;
  if (!c.send(request) || !c.receive(line, static_cast<int>(timeout_s * 1000.0))) {
    std::cerr << "corvidctl: ";
    if (c.timed_out()) {
      std::cerr << "corvidd did not answer within " << timeout_s
                << " s (--timeout); is it stuck? journalctl -u corvid says more\n";
    } else {
      std::cerr << "the daemon closed the connection\n";
    }
    return 1;
  }
  const json reply = json::parse(line, nullptr, false);
  if (reload->parsed() && !reply.is_discarded() && !as_json) {
    // Each changed key, applied or refused: the reply lists both.
    for (const auto& k : reply.value("applied", json::array())) {
      std::cout << "applied " << k.value("key", "?") << " (" << k.value("when", "?") << ")\n";
    }
    for (const auto& k : reply.value("refused", json::array())) {
      std::cout << "refused " << k.value("key", "?") << " (" << k.value("reason", "?") << ")\n";
    }
  }
  if (model->parsed() && which == "load" && !as_json && !reply.is_discarded() && reply.contains("accepted")) {
    // The verdict and its figures, accepted or not; refused exits 1.
    const bool accepted = reply.value("accepted", false);
    (accepted ? std::cout : std::cerr) << model_file << ": " << (accepted ? "accepted: " : "refused: ")
                                       << reply.value("reason", "") << "\n";
    return accepted ? 0 : 1;
  }
  if (reply.is_discarded() || !reply.value("ok", false)) {
    std::cerr << "corvidctl: " << (reply.is_discarded() ? line : reply.value("error", line)) << "\n";
    return 1;
  }
  if (watch->parsed()) {
    json last_status;
    int n = 0;
    while (c.receive(line)) {
      const json step = json::parse(line, nullptr, false);
      if (step.is_discarded()) continue;
      if (as_json) {
        std::cout << line << "\n" << std::flush;
        continue;
      }
      if (n++ % 5 == 0) {
        // A connection for each: one kept between them would be closed as
        // idle (control.idle_timeout_s) at a long period.
        Connection side(socket);
        std::string s;
        if (side.error().empty() && side.send({{"request", "status"}}) &&
            side.receive(s, static_cast<int>(timeout_s * 1000.0))) {
          last_status = json::parse(s, nullptr, false);
        }
      }
      corvidctl::draw(step, last_status);
    }
    return 0;
  }
  if (status->parsed() && !as_json) {
    corvidctl::print_status(reply, std::cout);
  } else if (goal->parsed() && goal_words && !as_json) {
    corvidctl::print_taught(reply, std::cout);
  } else if (as_json || model->parsed()) {
    std::cout << (as_json ? reply.dump() : reply.dump(2)) << "\n";
  } else if (reload->parsed()) {
    if (reply.value("applied", json::array()).empty()) std::cout << "nothing changed\n";
  } else if (reply.contains("note")) {
    std::cout << "ok; " << reply.value("note", "") << "\n";
  } else {
    std::cout << "ok\n";
  }
  return 0;
}
