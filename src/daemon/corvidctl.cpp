// corvidctl: operate a running corvidd over its control socket.
#include "dashboard.hpp"

#include "corvid/base64.hpp"
#include "corvid/file_io.hpp"
#include "corvid/model_file.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>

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
  bool send(const json& request) {
    const std::string line = request.dump() + "\n";
    return ::send(fd_, line.data(), line.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(line.size());
  }
  bool receive(std::string& line) {
    for (;;) {
      const auto nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return true;
      }
      char chunk[4096];
      const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
      if (n <= 0) return false;
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

 private:
  int fd_ = -1;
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
  if (!status.is_null()) {
    const auto& loop = status["loop"];
    std::printf("loop: jitter p50 %lld us p99 %lld us max %lld us, overruns %llu\n",
                loop["jitter_us"]["p50"].get<long long>(), loop["jitter_us"]["p99"].get<long long>(),
                loop["jitter_us"]["max"].get<long long>(), loop["overruns"].get<unsigned long long>());
    std::printf("model: hidden %d (%s)   training: %s\n", status["model"]["hidden"].get<int>(),
                status["model"]["origin"].get<std::string>().c_str(),
                status["training"]["state"].get<std::string>().c_str());
  }
  std::fflush(stdout);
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
  app.add_flag("--json", as_json, "print the daemon's JSON replies");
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
  auto* resume = app.add_subcommand("resume", "leave pause");
  auto* train = app.add_subcommand("train", "train now instead of waiting for enough new frames");
  std::string model_file;
  auto* model = app.add_subcommand("model", "the forward model in use, roll back to the previous one, or offer one");
  model->add_option("WHAT", which, "info, rollback or load")->check(CLI::IsMember({"info", "rollback", "load"}));
  model->add_option("FILE", model_file, "load: the model file the daemon verifies and takes only if it passes")
      ->check(CLI::ExistingFile);
  auto* watch = app.add_subcommand("watch", "live view of the robot (Ctrl-C to leave)");
  std::string device, fault_kind;
  int position = 0, amount = 0;
  auto* fault = app.add_subcommand("fault", "simulated robot only: inject a fault (none clears it)");
  fault->add_option("DEVICE", device, "sonar, bus, motor_driver, loop or trainer")->required();
  fault->add_option("FAULT", fault_kind, "none, nack, no_echo, stuck, unplugged, stall or crash")->required();
  fault->add_option("--position", position, "sonar position 0..7");
  fault->add_option("--cm", amount, "what a stuck sonar reports");
  fault->add_option("--ms", amount, "how long the loop stalls");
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
  if (!c.send(request) || !c.receive(line)) {
    std::cerr << "corvidctl: the daemon closed the connection\n";
    return 1;
  }
  const json reply = json::parse(line, nullptr, false);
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
    Connection side(socket);
    json last_status;
    int n = 0;
    while (c.receive(line)) {
      const json step = json::parse(line, nullptr, false);
      if (step.is_discarded()) continue;
      if (as_json) {
        std::cout << line << "\n" << std::flush;
        continue;
      }
      if (n++ % 5 == 0 && side.error().empty() && side.send({{"request", "status"}})) {
        std::string s;
        if (side.receive(s)) last_status = json::parse(s, nullptr, false);
      }
      draw(step, last_status);
    }
    return 0;
  }
  if (as_json || status->parsed() || model->parsed()) {
    std::cout << (as_json ? reply.dump() : reply.dump(2)) << "\n";
  } else {
    std::cout << "ok\n";
  }
  return 0;
}
