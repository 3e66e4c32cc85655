// corvidctl: operate a running corvidd over its control socket.
#include "blocked_reports.hpp"
#include "dashboard.hpp"

#include "corvid/base64.hpp"
#include "corvid/file_io.hpp"
#include "corvid/model_file.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <iostream>
#include <type_traits>
#include <vector>

namespace {

using nlohmann::json;

class Connection {
 public:
  explicit Connection(const std::string& path) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
    if (fd_ < 0 || ::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      error_ = "cannot connect to " + path + ": " + std::strerror(errno) +
               (errno == ENOENT || errno == ECONNREFUSED ? " (is corvidd running?)"
                : errno == EACCES                        ? " (are you in the corvid group?)"
                                                         : "");
    }
  }
  ~Connection() {
    if (fd_ >= 0) ::close(fd_);
  }
  const std::string& error() const { return error_; }
  bool timed_out() const { return timed_out_; }
  bool send(const json& request) {
    const std::string line = request.dump() + "\n";
    return ::send(fd_, line.data(), line.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(line.size());
  }
  // A line, or false when the daemon hung up or (timeout_ms >= 0) did not
  // answer in time; timed_out() tells which.
  bool receive(std::string& line, int timeout_ms = -1) {
    for (;;) {
      const auto nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return true;
      }
      pollfd p{fd_, POLLIN, 0};
      int ready;
      while ((ready = ::poll(&p, 1, timeout_ms)) < 0 && errno == EINTR) {
      }
      if (ready == 0) {
        timed_out_ = true;
        return false;
      }
      char chunk[4096];
      const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
      if (n <= 0) return false;
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

 private:
  int fd_ = -1;
  bool timed_out_ = false;
  std::string error_;
  std::string buffer_;
};

const char* kStatusGlyph(const std::string& status) {
  if (status == "ok") return "";
  if (status == "no_echo") return " (no echo)";
  if (status == "below_minimum") return " (too close)";
  return " (!)";
}

// A live view for a terminal over SSH: plain ANSI, one screen per step.
void draw(const json& s, const json& status) {
  auto d = [&](int i) {
    char text[32];
    std::snprintf(text, sizeof text, "%4.2f%s", s["distances_m"][i].get<double>(),
                  kStatusGlyph(s["status"][i].get<std::string>()));
    return std::string(text);
  };
  std::printf("\x1b[H\x1b[2J");
  std::printf("corvid  step %llu  mode %s  goal %s  %s\n\n", s["step"].get<unsigned long long>(),
              s["mode"].get<std::string>().c_str(), s["goal"].get<std::string>().c_str(),
              s["halted"].get<bool>() ? "HALTED: no usable sonar" : "");
  std::printf("              7:%-18s 0:%s\n", d(7).c_str(), d(0).c_str());
  std::printf("                   +-----------+\n");
  std::printf("  6:%-14s |   front   | 1:%s\n", d(6).c_str(), d(1).c_str());
  std::printf("  5:%-14s |           | 2:%s\n", d(5).c_str(), d(2).c_str());
  std::printf("                   +-----------+\n");
  std::printf("              4:%-18s 3:%s\n\n", d(4).c_str(), d(3).c_str());
  std::printf("motors forward %+.2f turn %+.2f   action %s%s\n", s["motors"][0].get<double>(),
              s["motors"][1].get<double>(), s["action"].get<std::string>().c_str(),
              s["explored"].get<bool>() ? " (exploring)" : "");
  std::printf("reward %.3f   predicted %.3f\n", s["reward"].get<double>(), s["predicted_reward"].get<double>());
  std::printf("predicted next:");
  for (const auto& v : s["predicted_next_m"]) std::printf(" %.2f", v.get<double>());
  std::printf("\n");
  // The governor's obstacle memory (absent from a daemon without one).
  if (const auto m = s.find("memory"); m != s.end() && m->is_object()) {
    const json& limits = m->value("turn_limits", json::array({1.0, 1.0}));
    std::printf("memory: %d points", m->value("count", 0));
    if (m->contains("nearest_m") && (*m)["nearest_m"].is_number())
      std::printf(", nearest %.2f m from the body", (*m)["nearest_m"].get<double>());
    std::printf("   turn allowed left %.2f right %.2f   back %.2f\n", limits[0].get<double>(), limits[1].get<double>(),
                m->value("back_limit", 1.0));
  }
  if (!status.is_null()) {
    const auto& loop = status["loop"];
    std::printf("loop: jitter p50 %lld us p99 %lld us max %lld us, overruns %llu\n",
                loop["jitter_us"]["p50"].get<long long>(), loop["jitter_us"]["p99"].get<long long>(),
                loop["jitter_us"]["max"].get<long long>(), loop["overruns"].get<unsigned long long>());
    std::printf("model: hidden %d x %d (%s)   training: %s\n", status["model"]["hidden"].get<int>(),
                status["model"].value("members", 1), status["model"]["origin"].get<std::string>().c_str(),
                status["training"]["state"].get<std::string>().c_str());
  }
  std::fflush(stdout);
}

// A value at `path` inside `j`, or `fallback` when any part is missing (a
// daemon of another version): the summary never throws on its input.
template <typename T>
T at(const json& j, std::initializer_list<const char*> path, T fallback) {
  const json* node = &j;
  for (const char* key : path) {
    if (!node->is_object() || !node->contains(key)) return fallback;
    node = &(*node)[key];
  }
  if constexpr (std::is_same_v<T, std::string>) {
    return node->is_string() ? node->get<std::string>() : fallback;
  } else if constexpr (std::is_same_v<T, bool>) {
    return node->is_boolean() ? node->get<bool>() : fallback;
  } else {
    return node->is_number() ? node->get<T>() : fallback;
  }
}

std::string us_text(long long us) {
  char text[32];
  if (us >= 10000) {
    std::snprintf(text, sizeof text, "%.1f ms", static_cast<double>(us) / 1000.0);
  } else {
    std::snprintf(text, sizeof text, "%lld us", us);
  }
  return text;
}

std::string quantiles(const json& q) {
  return "p50 " + us_text(at<long long>(q, {"p50"}, 0)) + ", p99 " + us_text(at<long long>(q, {"p99"}, 0)) + ", max " +
         us_text(at<long long>(q, {"max"}, 0));
}

// `corvidctl status` for a person, in the manner of `systemctl status`: one
// headline, then one labelled line per concern, faults last.
void print_status(const json& s, std::ostream& out) {
  const json& devices = s.contains("devices") ? s["devices"] : json::object();
  std::vector<std::string> faults;
  const bool halted = at<bool>(s, {"last_step", "halted"}, false);
  out << (halted ? "x" : "*") << " corvidd: " << (halted ? "halted (tracks stopped)" : "running")
      << (at<bool>(s, {"simulated"}, false) ? " on the simulated robot" : "") << "\n";
  auto line = [&](const char* label, const std::string& text) {
    char head[16];
    std::snprintf(head, sizeof head, *label != '\0' ? "%11s: " : "%11s  ", label);
    out << head << text << "\n";
  };
  char text[160];
  std::snprintf(text, sizeof text, "%s, goal %s, epsilon %.2f", at<std::string>(s, {"mode"}, "?").c_str(),
                at<std::string>(s, {"goal"}, "?").c_str(), at<double>(s, {"epsilon"}, 0.0));
  line("Mode", text);
  // Disarmed, the mode is what it will do once armed: say that first.
  line("Armed", at<bool>(s, {"armed"}, false) ? std::string("yes")
                                              : "no, " + at<std::string>(s, {"disarmed_reason"}, "not armed"));
  // A daemon before ensembles has no member count: it ran one model.
  const int members = at<int>(s, {"model", "members"}, 1);
  line("Model", std::to_string(at<int>(s, {"model", "hidden"}, 0)) + " hidden units, " + std::to_string(members) +
                    (members == 1 ? " member (" : " members (") + at<std::string>(s, {"model", "origin"}, "?") + ")");
  std::snprintf(text, sizeof text, "%llu steps of %d ms, %llu halted, %llu overruns",
                at<unsigned long long>(s, {"steps"}, 0), at<int>(s, {"loop", "period_ms"}, 0),
                at<unsigned long long>(s, {"halted_steps"}, 0), at<unsigned long long>(s, {"loop", "overruns"}, 0));
  line("Loop", text);
  if (at<bool>(s, {"escaping"}, false)) line("Escaping", "moving away by itself (a deadlock or a stall)");
  if (const int stalled = at<int>(s, {"stalled"}, 0); stalled != 0) {
    line("Stalled", stalled > 0 ? "driving forward: forward refused for now" : "backing: backing refused for now");
  }
  if (const double blocked_s = at<double>(s, {"blocked_s"}, 0.0); blocked_s > 0.0) {
    std::snprintf(text, sizeof text,
                  "%.1f s without an advance allowed (corvidctl forget clears the governor's memory)", blocked_s);
    line("Blocked", text);
    if (blocked_s * 1000.0 >= static_cast<double>(corvid::BlockedReports::kBlockedReportMs)) {
      faults.push_back("blocked for " + std::to_string(static_cast<int>(blocked_s)) + " s");
    }
  }
  line("Jitter", quantiles(s.value("loop", json::object()).value("jitter_us", json::object())));
  line("Step time", quantiles(s.value("loop", json::object()).value("duration_us", json::object())));
  line("Real-time", at<std::string>(s, {"loop", "realtime"}, "?"));
  const json sonars = devices.value("sonars", json::array());
  for (const auto& sonar : sonars) {
    // The drivers' status, unless the model's residuals doubt the readings.
    const std::string status =
        at<bool>(sonar, {"suspect"}, false) ? "suspect" : at<std::string>(sonar, {"status"}, "?");
    const std::string fault = at<std::string>(sonar, {"fault"}, "none");
    std::snprintf(text, sizeof text, "%d at 0x%02x: %-13s %5.2f m  %llu readings, %llu errors%s",
                  at<int>(sonar, {"position"}, 0), at<unsigned>(sonar, {"address"}, 0), status.c_str(),
                  at<double>(sonar, {"distance_m"}, 0.0), at<unsigned long long>(sonar, {"readings"}, 0),
                  at<unsigned long long>(sonar, {"errors"}, 0),
                  fault == "none" ? "" : ("  [injected: " + fault + "]").c_str());
    line(&sonar == &sonars.front() ? "Sonars" : "", text);
    if (status != "ok" && status != "no_echo") {
      faults.push_back("sonar " + std::to_string(at<int>(sonar, {"position"}, 0)) + " " + status);
    }
  }
  const bool bus_down = at<bool>(devices, {"bus", "down"}, false);
  line("I2C bus", at<std::string>(devices, {"bus", "name"}, "?") + (bus_down ? ": DOWN" : ": up") + ", " +
                      std::to_string(at<unsigned long long>(devices, {"bus", "reopens"}, 0)) + " reopens");
  if (bus_down) faults.push_back("I2C bus down");
  const bool motor_up = at<bool>(devices, {"motor_driver", "open"}, false);
  std::snprintf(text, sizeof text, "%s: %s, %llu connections, %llu reconnect attempts, %llu write errors",
                at<std::string>(devices, {"motor_driver", "port"}, "?").c_str(),
                motor_up ? "connected" : "NOT CONNECTED",
                at<unsigned long long>(devices, {"motor_driver", "connection"}, 0),
                at<unsigned long long>(devices, {"motor_driver", "reconnect_attempts"}, 0),
                at<unsigned long long>(devices, {"motor_driver", "write_errors"}, 0));
  line("Motors", text);
  if (!motor_up) faults.push_back("motor driver not connected");
  line("Training", at<std::string>(s, {"training", "state"}, "?") + "; " +
                       std::to_string(at<unsigned long long>(s, {"training", "accepted"}, 0)) + " models accepted, " +
                       std::to_string(at<unsigned long long>(s, {"training", "rejected"}, 0)) + " rejected");
  const bool degraded = at<bool>(s, {"experience_log", "degraded"}, false);
  line("Log", std::to_string(at<unsigned long long>(s, {"experience_log", "frames"}, 0)) + " frames, " +
                  std::to_string(at<unsigned long long>(s, {"experience_log", "errors"}, 0)) + " errors" +
                  (degraded ? ", DEGRADED" : ""));
  if (degraded) faults.push_back("experience log degraded");
  for (const char* device : {"bus", "motor_driver"}) {
    const std::string fault = at<std::string>(devices, {device, "fault"}, "none");
    if (fault != "none") faults.push_back(std::string("injected: ") + device + " " + fault);
  }
  std::string all;
  for (const auto& f : faults) all += (all.empty() ? "" : "; ") + f;
  line("Faults", all.empty() ? "none" : all);
}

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
  auto* goal = app.add_subcommand("goal", "set the goal");
  goal->add_option("NAME", name, "hold_distance, maximize_distances or keep_forward_distance")->required();
  auto* mode = app.add_subcommand("mode", "set the mode");
  mode->add_option("NAME", name, "explore, goal, curriculum or paused")->required();
  auto* eps = app.add_subcommand("epsilon", "set the exploration probability");
  eps->add_option("X", epsilon, "0..1")->required();
  auto* pause = app.add_subcommand("pause", "stop the tracks (sonars keep reading)");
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

  json request;
  if (status->parsed()) request = {{"request", "status"}};
  if (goal->parsed()) request = {{"request", "set_goal"}, {"goal", name}};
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
      draw(step, last_status);
    }
    return 0;
  }
  if (status->parsed() && !as_json) {
    print_status(reply, std::cout);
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
