#include "daemon.hpp"

#include <nlohmann/json.hpp>

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>

namespace corvid {

namespace {

using nlohmann::json;

json distances_json(const Distances& d) {
  json a = json::array();
  for (int i = 0; i < kSensorCount; ++i) a.push_back(std::round(static_cast<double>(d(i)) * 1000.0) / 1000.0);
  return a;
}

json step_json(const StepResult& r, std::uint64_t step) {
  json status = json::array();
  for (SensorStatus s : r.record.frame.status) status.push_back(to_string(s));
  return json{{"event", "step"},
              {"step", step},
              {"timestamp_ms", r.record.frame.timestamp_ms},
              {"mode", to_string(r.record.mode)},
              {"goal", to_string(r.record.goal)},
              {"action", to_string(r.record.action)},
              {"explored", r.record.explored},
              {"halted", r.halted},
              {"motors", {r.plan.motors.forward, r.plan.motors.turn}},
              {"distances_m", distances_json(r.record.frame.distances_m)},
              {"status", status},
              {"predicted_next_m", distances_json(r.plan.predicted_next_m)},
              {"predicted_reward", r.plan.predicted_reward},
              {"reward", r.reward}};
}

}  // namespace

std::string Daemon::model_json() {
  const ModelStore::Entry m = models_.current();
  return json{{"ok", true},
              {"hidden", m.model->hidden()},
              {"origin", m.origin},
              {"sample_count", m.metadata.sample_count},
              {"validation_direction_accuracy", m.metadata.validation_direction_accuracy},
              {"created_unix_s", m.metadata.created_unix_s},
              {"accepted", models_accepted_.load()},
              {"rejected", models_rejected_.load()}}
      .dump();
}

json Daemon::devices_json() {
  DeviceSnapshot d;
  {
    std::lock_guard<std::mutex> lock(devices_mutex_);
    d = devices_;
  }
  std::array<FaultKind, kSensorCount> sonar_faults{};
  FaultKind bus_fault = FaultKind::none, motor_driver_fault = FaultKind::none;
  {
    std::lock_guard<std::mutex> lock(faults_mutex_);
    sonar_faults = sonar_faults_;
    bus_fault = bus_fault_;
    motor_driver_fault = motor_driver_fault_;
  }
  json sonars = json::array();
  for (int i = 0; i < kSensorCount; ++i) {
    const SonarReading& s = d.sonars[static_cast<std::size_t>(i)];
    json one{{"position", i},
             {"address", config_.sonars.addresses[static_cast<std::size_t>(i)]},
             {"status", to_string(s.status)},
             {"distance_m", std::round(static_cast<double>(s.distance_m) * 1000.0) / 1000.0},
             {"consecutive_failures", s.consecutive_failures},
             {"readings", s.readings},
             {"errors", s.errors}};
    if (sim_) one["fault"] = to_string(sonar_faults[static_cast<std::size_t>(i)]);
    sonars.push_back(one);
  }
  json j{{"sonars", sonars},
         {"bus", {{"name", config_.i2c_bus}, {"down", d.bus_down}, {"reopens", d.bus_reopens}}},
         {"motor_driver",
          {{"port", serial_ ? serial_->name() : config_.serial.path},
           {"open", d.motor_driver_open},
           {"connection", d.motor_driver_connection},
           {"reconnect_attempts", d.motor_driver_reconnects},
           {"write_errors", d.motor_driver_write_errors}}}};
  if (sim_) {
    j["bus"]["fault"] = to_string(bus_fault);
    j["motor_driver"]["fault"] = to_string(motor_driver_fault);
    j["simulated_robot"] = {{"pose", {d.x_m, d.y_m, d.heading_rad}},
                            {"motor_outputs", {d.sim_motor1, d.sim_motor2}},
                            {"serial_timed_out", d.sim_timed_out},
                            {"collisions", d.sim_collisions}};
  }
  return j;
}

std::string Daemon::status_json() {
  json j;
  j["ok"] = true;
  j["mode"] = to_string(static_cast<ControlMode>(mode_.load()));
  j["goal"] = to_string(static_cast<Goal>(goal_.load()));
  j["epsilon"] = epsilon_.load();
  j["steps"] = steps_.load();
  j["halted_steps"] = halted_steps_.load();
  j["simulated"] = !options_.sim_world.empty();
  j["loop"] = {
      {"period_ms", config_.period_ms},
      {"overruns", overruns_.load()},
      {"jitter_us", {{"p50", jitter_.quantile_us(0.5)}, {"p99", jitter_.quantile_us(0.99)}, {"max", jitter_.max_us()}}},
      {"duration_us",
       {{"p50", duration_.quantile_us(0.5)}, {"p99", duration_.quantile_us(0.99)}, {"max", duration_.max_us()}}},
      {"realtime", realtime_noted_.load(std::memory_order_acquire) ? realtime_note_ : std::string("starting")},
      {"reports_dropped", reports_.dropped()}};
  j["experience_log"] = {{"frames", logged_.load()},
                         {"errors", log_errors_.load()},
                         {"degraded", log_degraded_.load()},
                         {"queue_dropped", queue_.dropped()}};
  j["devices"] = devices_json();
  j["control"] = {{"clients_cut_off", clients_cut_off_.load(std::memory_order_relaxed)}};
  {
    std::lock_guard<std::mutex> lock(train_status_mutex_);
    j["training"] = {{"active", training_.load()},
                     {"state", train_status_},
                     {"accepted", models_accepted_.load()},
                     {"rejected", models_rejected_.load()}};
  }
  const ModelStore::Entry m = models_.current();
  j["model"] = {{"hidden", m.model->hidden()}, {"origin", m.origin}};
  if (latest_seq_.load() > 0) {
    std::lock_guard<std::mutex> lock(latest_mutex_);
    j["last_step"] = step_json(latest_, steps_.load());
  }
  return j.dump();
}

std::string Daemon::handle(const Request& r, bool& subscribe) {
  const json ok{{"ok", true}};
  switch (r.kind) {
    case RequestKind::status: return status_json();
    case RequestKind::set_goal:
      goal_ = static_cast<int>(r.goal);
      log_->info("goal set to {}", to_string(r.goal));
      return ok.dump();
    case RequestKind::set_mode:
      mode_ = static_cast<int>(r.mode);
      log_->info("mode set to {}", to_string(r.mode));
      return ok.dump();
    case RequestKind::set_epsilon: epsilon_ = r.epsilon; return ok.dump();
    case RequestKind::pause: mode_ = static_cast<int>(ControlMode::paused); return ok.dump();
    case RequestKind::resume:
      if (mode_ == static_cast<int>(ControlMode::paused))
        mode_ = static_cast<int>(config_.mode == ControlMode::paused ? ControlMode::goal : config_.mode);
      return ok.dump();
    case RequestKind::train_now: {
      std::lock_guard<std::mutex> lock(train_mutex_);
      train_requested_ = true;
      train_cv_.notify_one();
      return ok.dump();
    }
    case RequestKind::model_info: return model_json();
    case RequestKind::model_rollback: {
      if (auto s = models_.rollback(); !s) return error_reply(s.error());
      log_->info("rolled back to the previous model");
      return ok.dump();
    }
    case RequestKind::model_load: return load_model(r);
    case RequestKind::subscribe: subscribe = true; return ok.dump();
    case RequestKind::fault: {
      if (!sim_ || options_.real_motor_driver) {
        return error_reply("faults can only be injected into a fully simulated robot (corvidd --sim)");
      }
      std::lock_guard<std::mutex> lock(faults_mutex_);
      if (pending_faults_.size() >= 64) return error_reply("too many faults pending");
      pending_faults_.push_back(r.fault);
      log_->warn("injecting fault: {} {}{}", to_string(r.fault.device), to_string(r.fault.kind),
                 r.fault.device == FaultDevice::sonar ? " at position " + std::to_string(r.fault.position) : "");
      return ok.dump();
    }
  }
  return error_reply("unhandled request");
}

void Daemon::reload() {
  auto next = load_config(config_.source);
  if (!next) {
    log_->error("reload refused, running configuration kept: {}", next.error());
    return;
  }
  const auto keys = restart_required(config_, *next);
  if (!keys.empty()) {
    std::string list;
    for (const auto& k : keys) list += (list.empty() ? "" : ", ") + k;
    log_->error("reload refused, running configuration kept: changing {} needs a restart", list);
    return;
  }
  mode_ = static_cast<int>(next->mode);
  goal_ = static_cast<int>(next->goal);
  epsilon_ = next->epsilon;
  log_->set_level(spdlog::level::from_str(next->log_level));
  config_.learning.train_every_frames = next->learning.train_every_frames;
  config_.mode = next->mode;
  config_.goal = next->goal;
  config_.epsilon = next->epsilon;
  config_.log_level = next->log_level;
  log_->info("configuration reloaded from {}", config_.source);
}

void Daemon::socket_thread() {
  struct Client {
    int fd;
    std::string in;
    std::string out;  // whole lines not yet taken by the client
    bool subscribed = false;
    bool closing = false;  // sends what it has of a line, then is closed
    std::chrono::steady_clock::time_point closing_since{};
  };
  std::vector<Client> clients;
  constexpr std::size_t kMaxClients = 32;
  // A subscriber more than this behind is dropped: 64 KiB is some 100 step
  // lines, half a minute at the real period.
  constexpr std::size_t kMaxBacklogBytes = 64 * 1024;
  // What a closing client has left of a line; after this it is cut off.
  constexpr auto kClosingGrace = std::chrono::seconds(2);
  std::uint64_t sent_seq = latest_seq_.load();
  auto close_client = [](Client& c) {
    ::close(c.fd);
    c.fd = -1;
  };
  auto flush = [&](Client& c) {
    while (!c.out.empty()) {
      const ssize_t n = ::send(c.fd, c.out.data(), c.out.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n < 0) {
        if (errno != EAGAIN && errno != EWOULDBLOCK) close_client(c);
        return;
      }
      c.out.erase(0, static_cast<std::size_t>(n));
    }
    if (c.closing) close_client(c);
  };
  // Only whole lines are queued; a client that cannot keep up gets the rest
  // of the line it is in the middle of, then is closed.
  auto send_line = [&](Client& c, const std::string& line) {
    if (c.closing) return;
    if (c.out.size() + line.size() + 1 > kMaxBacklogBytes) {
      c.out.resize(c.out.find('\n') + 1);
      c.closing = true;
      c.closing_since = std::chrono::steady_clock::now();
      clients_cut_off_.fetch_add(1, std::memory_order_relaxed);
    } else {
      c.out += line;
      c.out += '\n';
    }
    flush(c);
  };
  while (!stopping_.load()) {
    if (g_reload_signal.exchange(false)) reload();
    std::vector<pollfd> fds;
    fds.push_back({listen_fd_, POLLIN, 0});
    for (const auto& c : clients) {
      fds.push_back({c.fd, static_cast<short>(POLLIN | (c.out.empty() ? 0 : POLLOUT)), 0});
    }
    ::poll(fds.data(), fds.size(), 50);
    if ((fds[0].revents & POLLIN) != 0) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd >= 0) {
        if (clients.size() >= kMaxClients) {
          const std::string busy = error_reply("too many clients") + "\n";
          ::send(fd, busy.data(), busy.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
          ::close(fd);
        } else {
          clients.push_back({fd, {}, {}, false, false, {}});
        }
      }
    }
    const auto now = std::chrono::steady_clock::now();
    for (std::size_t i = 1; i < fds.size(); ++i) {
      Client& c = clients[i - 1];
      if (c.fd >= 0 && (fds[i].revents & POLLOUT) != 0) flush(c);
      if (c.fd >= 0 && c.closing && now - c.closing_since > kClosingGrace) close_client(c);
      if (c.fd < 0 || (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      char buffer[1024];
      const ssize_t n = ::recv(c.fd, buffer, sizeof buffer, MSG_DONTWAIT);
      if (n <= 0) {
        if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK)) close_client(c);
        continue;
      }
      c.in.append(buffer, static_cast<std::size_t>(n));
      std::size_t newline;
      while (c.fd >= 0 && !c.closing && (newline = c.in.find('\n')) != std::string::npos) {
        const std::string line = c.in.substr(0, newline);
        c.in.erase(0, newline + 1);
        auto request = parse_request(line);
        bool subscribe = false;
        const std::string reply = request ? handle(*request, subscribe) : error_reply(request.error());
        if (subscribe) c.subscribed = true;
        send_line(c, reply);
      }
      if (c.fd >= 0 && !c.closing && c.in.size() > kMaxRequestBytes) {
        // An endless line: answer once and hang up, memory stays bounded.
        send_line(c, error_reply("request longer than " + std::to_string(kMaxRequestBytes) + " bytes"));
        if (c.fd >= 0 && !c.closing) {
          c.closing = true;
          c.closing_since = now;
          flush(c);
        }
      }
    }
    const std::uint64_t seq = latest_seq_.load(std::memory_order_acquire);
    if (seq != sent_seq) {
      sent_seq = seq;
      std::string line;
      for (auto& c : clients) {
        if (c.fd < 0 || !c.subscribed) continue;
        if (line.empty()) {
          std::lock_guard<std::mutex> lock(latest_mutex_);
          line = step_json(latest_, steps_.load()).dump();
        }
        send_line(c, line);
      }
    }
    clients.erase(std::remove_if(clients.begin(), clients.end(), [](const Client& c) { return c.fd < 0; }),
                  clients.end());
  }
  for (auto& c : clients) ::close(c.fd);
}

}  // namespace corvid
