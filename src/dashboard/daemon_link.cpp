#include "daemon_link.hpp"

#include <nlohmann/json.hpp>

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace corvid::dashboard {

namespace {

using nlohmann::json;
using std::chrono::milliseconds;

// 2000 steps of 0.3 s: the last ten minutes of a real robot's rewards.
constexpr std::size_t kHistorySteps = 2000;
// A path long enough to see where the robot has been, short enough to read.
constexpr std::size_t kPathPoses = 600;
// Status carries the loop's jitter, training and the simulated pose; at
// 4 Hz it keeps up with the real 0.3 s loop, and the daemon answers it from
// its socket thread, never from the loop.
constexpr milliseconds kStatusEvery{250};
constexpr milliseconds kReconnectAfter{1000};
constexpr milliseconds kReplyTimeout{2000};

}  // namespace

Result<LineSocket> LineSocket::connect(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.size() >= sizeof addr.sun_path) return Error{"control socket path too long: " + path};
  std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return Error{std::string("socket: ") + std::strerror(errno)};
  LineSocket s(fd);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    return Error{"cannot connect to " + path + ": " + std::strerror(e) +
                 (e == ENOENT || e == ECONNREFUSED ? " (is corvidd running?)"
                  : e == EACCES                    ? " (are you in the corvid group?)"
                                                   : "")};
  }
  return s;
}

LineSocket::LineSocket(LineSocket&& other) noexcept : fd_(other.fd_), buffer_(std::move(other.buffer_)) {
  other.fd_ = -1;
}

LineSocket::~LineSocket() {
  if (fd_ >= 0) ::close(fd_);
}

bool LineSocket::send_line(const std::string& line) {
  const std::string data = line + "\n";
  return ::send(fd_, data.data(), data.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(data.size());
}

LineSocket::Read LineSocket::read_line(std::string& line, milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto nl = buffer_.find('\n');
    if (nl != std::string::npos) {
      line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      return Read::line;
    }
    const auto left = std::chrono::duration_cast<milliseconds>(until - std::chrono::steady_clock::now());
    if (left.count() <= 0) return Read::timeout;
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(left.count()));
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) return Read::timeout;
    char chunk[8192];
    const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
    if (n <= 0) return Read::closed;
    buffer_.append(chunk, static_cast<std::size_t>(n));
  }
}

Result<std::string> exchange(const std::string& socket, const std::string& request, milliseconds timeout) {
  auto s = LineSocket::connect(socket);
  if (!s) return Error{s.error()};
  std::string reply;
  if (!s->send_line(request)) return Error{"corvidd closed the connection before the request was sent"};
  switch (s->read_line(reply, timeout)) {
    case LineSocket::Read::line: return reply;
    case LineSocket::Read::timeout:
      return Error{"corvidd did not answer within " + std::to_string(timeout.count()) + " ms"};
    case LineSocket::Read::closed: break;
  }
  return Error{"corvidd closed the connection without answering"};
}

DaemonLink::DaemonLink(std::string socket) : socket_(std::move(socket)) {
  now_.link_seq = 1;
  now_.link_error = "connecting";
  thread_ = std::thread([this] { run(); });
}

DaemonLink::~DaemonLink() {
  stop();
  thread_.join();
}

void DaemonLink::stop() {
  std::lock_guard<std::mutex> lock(mutex_);
  stop_ = true;
  changed_.notify_all();
}

bool DaemonLink::stopping() {
  std::lock_guard<std::mutex> lock(mutex_);
  return stop_;
}

Snapshot DaemonLink::wait_newer(const Snapshot& seen, milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait_for(lock, timeout, [&] {
    return stop_ || now_.step_seq != seen.step_seq || now_.status_seq != seen.status_seq ||
           now_.link_seq != seen.link_seq;
  });
  return now_;
}

std::string DaemonLink::history_json() {
  json rewards = json::array(), path = json::array();
  std::lock_guard<std::mutex> lock(mutex_);
  for (const Sample& s : rewards_) rewards.push_back({s.t_s, s.reward, s.predicted});
  for (const Place& p : path_) path.push_back({p.x, p.y, p.heading});
  return json{{"rewards", rewards}, {"path", path}}.dump();
}

void DaemonLink::set_link(bool connected, const std::string& error) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (now_.connected == connected && now_.link_error == error) return;
  now_.connected = connected;
  now_.link_error = error;
  ++now_.link_seq;
  changed_.notify_all();
}

void DaemonLink::set_step(const std::string& line) {
  const json step = json::parse(line, nullptr, false);
  std::lock_guard<std::mutex> lock(mutex_);
  if (step.is_object() && step.value("event", "") == "step") {
    rewards_.push_back(
        {step.value("timestamp_ms", 0.0) / 1000.0, step.value("reward", 0.0), step.value("predicted_reward", 0.0)});
    if (rewards_.size() > kHistorySteps) rewards_.pop_front();
  }
  now_.step = line;
  ++now_.step_seq;
  changed_.notify_all();
}

void DaemonLink::set_status(const std::string& line) {
  const json status = json::parse(line, nullptr, false);
  std::lock_guard<std::mutex> lock(mutex_);
  if (status.is_object()) {
    const json pose = status.value("/devices/simulated_robot/pose"_json_pointer, json());
    if (pose.is_array() && pose.size() == 3) {
      const Place p{pose[0].get<double>(), pose[1].get<double>(), pose[2].get<double>()};
      if (path_.empty() || path_.back().x != p.x || path_.back().y != p.y || path_.back().heading != p.heading) {
        path_.push_back(p);
        if (path_.size() > kPathPoses) path_.pop_front();
      }
    }
  }
  now_.status = line;
  ++now_.status_seq;
  changed_.notify_all();
}

void DaemonLink::follow(LineSocket& steps, LineSocket& side) {
  auto last_status = std::chrono::steady_clock::now() - kStatusEvery;
  std::string line;
  while (!stopping()) {
    const auto got = steps.read_line(line, kStatusEvery);
    if (got == LineSocket::Read::closed) {
      set_link(false, "corvidd closed the connection; reconnecting");
      return;
    }
    if (got == LineSocket::Read::line) set_step(line);
    if (std::chrono::steady_clock::now() - last_status < kStatusEvery) continue;
    last_status = std::chrono::steady_clock::now();
    if (!side.send_line(R"({"request":"status"})") || side.read_line(line, kReplyTimeout) != LineSocket::Read::line) {
      set_link(false, "corvidd stopped answering status requests; reconnecting");
      return;
    }
    set_status(line);
  }
}

void DaemonLink::run() {
  while (!stopping()) {
    auto steps = LineSocket::connect(socket_);
    auto side = LineSocket::connect(socket_);
    std::string reply;
    if (!steps || !side) {
      set_link(false, steps ? side.error() : steps.error());
    } else if (!steps->send_line(R"({"request":"subscribe"})") ||
               steps->read_line(reply, kReplyTimeout) != LineSocket::Read::line) {
      set_link(false, "corvidd did not answer the subscription");
    } else if (const json r = json::parse(reply, nullptr, false); !r.is_object() || !r.value("ok", false)) {
      set_link(false, "corvidd refused the subscription: " + reply);
    } else {
      set_link(true, "");
      follow(*steps, *side);
    }
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait_for(lock, kReconnectAfter, [this] { return stop_; });
  }
}

}  // namespace corvid::dashboard
