// corvidd as a child process and the sockets it talks to, for the daemon
// and fault tests.
#pragma once

#include "test_paths.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

extern char** environ;

namespace corvid::test {

namespace fs = std::filesystem;
using nlohmann::json;

inline std::string shipped_config() {
  std::ifstream in(std::string(corvid::test::source_dir()) + "/config/corvid.toml");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

inline int line_of(const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
}

// corvidd as a child process, through the cross-build's emulator when the
// test itself runs under one.
class Child {
 public:
  // stderr goes to `output`, stdout to `out` (default: nowhere).
  Child(const std::vector<std::string>& args, const std::vector<std::string>& env, const fs::path& output,
        const fs::path& out = "/dev/null") {
    std::vector<std::string> argv;
    if (const char* emulator = std::getenv("CORVID_EMULATOR"); emulator != nullptr && *emulator != '\0') {
      std::stringstream words(emulator);
      for (std::string w; std::getline(words, w, ';');) {
        // ctest may hand the list separators over still escaped.
        if (!w.empty() && w.back() == '\\') w.pop_back();
        if (!w.empty()) argv.push_back(w);
      }
    }
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    std::vector<std::string> envs = env;
    for (char** e = environ; *e != nullptr; ++e) envs.emplace_back(*e);
    std::vector<char*> cenv;
    for (auto& e : envs) cenv.push_back(e.data());
    cenv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 2, output.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    REQUIRE(posix_spawnp(&pid_, cargv[0], &actions, nullptr, cargv.data(), cenv.data()) == 0);
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Child() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  void signal(int s) const { ::kill(pid_, s); }
  pid_t pid() const { return pid_; }
  // Exit status, or -1 if it did not exit within `timeout`.
  int wait(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
};

inline sockaddr_un unix_address(const fs::path& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
  return addr;
}

// A UNIX socket of `type` bound to `path`, a stale file there removed first.
inline int bound_socket(int type, const fs::path& path) {
  const int fd = ::socket(AF_UNIX, type | SOCK_CLOEXEC, 0);
  const sockaddr_un addr = unix_address(path);
  ::unlink(path.c_str());
  REQUIRE(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0);
  return fd;
}

// A datagram socket standing in for systemd's NOTIFY_SOCKET.
class NotifySocket {
 public:
  explicit NotifySocket(const fs::path& path) : path_(path), fd_(bound_socket(SOCK_DGRAM, path)) {}
  ~NotifySocket() {
    ::close(fd_);
    ::unlink(path_.c_str());
  }
  // Waits for a message containing `what`.
  bool wait_for(const std::string& what, std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) > 0) {
        char buffer[4096];
        const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
        if (n > 0) {
          messages.push_back({std::chrono::steady_clock::now(), std::string(buffer, static_cast<std::size_t>(n))});
          received += messages.back().text + "\n";
          if (received.find(what) != std::string::npos) return true;
        }
      }
    }
    return false;
  }
  struct Message {
    std::chrono::steady_clock::time_point at;
    std::string text;
  };
  // Receives until `done(messages)` holds or `timeout` passes; says which.
  template <typename Predicate>
  bool wait_until(Predicate done, std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (!done(messages)) {
      if (std::chrono::steady_clock::now() >= until) return false;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      char buffer[4096];
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n <= 0) continue;
      messages.push_back({std::chrono::steady_clock::now(), std::string(buffer, static_cast<std::size_t>(n))});
      received += messages.back().text + "\n";
    }
    return true;
  }
  std::vector<Message> messages;
  std::string received;

 private:
  fs::path path_;
  int fd_;
};

// The tests' one client of the control socket: lines out, lines back with
// a deadline, an answer told from the daemon hanging up.
class Client {
 public:
  // `reconnect`: one that the daemon has closed as idle (control.idle_timeout_s,
  // a long wait in a slow emulated run) connects again before asking.
  // `receive_buffer`: SO_RCVBUF in bytes, for a client that reads slowly
  // (0: the system's).
  explicit Client(const fs::path& path, bool reconnect = false, int receive_buffer = 0)
      : path_(path), reconnect_(reconnect), receive_buffer_(receive_buffer) {
    connect();
  }
  ~Client() { ::close(fd_); }
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;
  bool connected() const { return connected_; }
  bool closed() const { return closed_; }
  // All of `text`, or false.
  bool send(const std::string& text) {
    return ::send(fd_, text.data(), text.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(text.size());
  }
  // Something (a line or the hang-up) is there to read within `timeout`.
  bool readable(std::chrono::milliseconds timeout) {
    if (buffer_.find('\n') != std::string::npos || closed_) return true;
    pollfd p{fd_, POLLIN, 0};
    return ::poll(&p, 1, static_cast<int>(timeout.count())) > 0;
  }
  // The next line, or "" when the daemon hung up or `timeout` passed.
  std::string line(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (buffer_.find('\n') == std::string::npos && !closed_) {
      if (!receive(until)) return {};
    }
    const auto newline = buffer_.find('\n');
    if (newline == std::string::npos) return {};
    std::string l = buffer_.substr(0, newline);
    buffer_.erase(0, newline + 1);
    return l;
  }
  json ask(const std::string& request, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    return ask_pipelined(request, 1, timeout).front();
  }
  // Several requests in one write (`lines`, newline-separated), and the
  // `replies` lines they are answered with, in order, each within
  // `timeout`; a missing one is discarded JSON.
  std::vector<json> ask_pipelined(const std::string& lines, int replies,
                                  std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    pollfd ready{fd_, POLLIN, 0};
    if (reconnect_ && buffer_.empty() && ::poll(&ready, 1, 0) > 0) {
      // Nothing was asked: what is there is the idle timeout's line and the hang-up.
      ::close(fd_);
      connect();
    }
    send(lines + "\n");
    std::vector<json> answers;
    for (int i = 0; i < replies; ++i) answers.push_back(json::parse(line(timeout), nullptr, false));
    return answers;
  }
  // The daemon hung up within `timeout` (whatever lines it sent first).
  bool closed_within(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (!closed_) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      const std::string l = line(left);
      if (!l.empty()) said += l + "\n";
      if (l.empty() && !closed_) break;  // the deadline passed
    }
    return closed_;
  }
  // Every byte the daemon sends until it hangs up or `timeout` passes.
  std::string received_until_closed(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (!closed_ && receive(until)) {
    }
    return std::exchange(buffer_, std::string());
  }
  std::string said;  // what closed_within read on the way, for the checks

 private:
  void connect() {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (receive_buffer_ > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer_, sizeof receive_buffer_);
    const sockaddr_un addr = unix_address(path_);
    connected_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
    closed_ = false;
    buffer_.clear();
  }
  // One read into the buffer before `until`; false when nothing came.
  bool receive(std::chrono::steady_clock::time_point until) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
    pollfd p{fd_, POLLIN, 0};
    if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
    char chunk[65536];
    const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
    if (n <= 0) closed_ = true;
    if (n > 0) buffer_.append(chunk, static_cast<std::size_t>(n));
    return n > 0;
  }
  fs::path path_;
  bool reconnect_;
  int receive_buffer_;
  int fd_ = -1;
  bool connected_ = false;
  bool closed_ = false;
  std::string buffer_;
};

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A program's standard output, with its standard error too when asked,
// and its exit status (-1 if it did not exit); through the emulator of a
// cross build.
inline std::pair<std::string, int> run_program(const std::vector<std::string>& args, bool with_stderr = false) {
  std::string command;
  if (const char* emulator = std::getenv("CORVID_EMULATOR"); emulator != nullptr && *emulator != '\0') {
    std::stringstream words(emulator);
    for (std::string w; std::getline(words, w, ';');) {
      if (!w.empty() && w.back() == '\\') w.pop_back();
      if (!w.empty()) command += "'" + w + "' ";
    }
  }
  for (const auto& a : args) command += "'" + a + "' ";
  if (with_stderr) command += "2>&1";
  std::string out;
  int status = -1;
  if (std::FILE* p = ::popen(command.c_str(), "r"); p != nullptr) {
    char buffer[4096];
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, p)) > 0;) out.append(buffer, n);
    const int rc = ::pclose(p);
    if (rc != -1 && WIFEXITED(rc)) status = WEXITSTATUS(rc);
  }
  return {out, status};
}

inline std::string output_of(const std::vector<std::string>& args) {
  return run_program(args).first;
}

inline bool under_emulator() {
  const char* emulator = std::getenv("CORVID_EMULATOR");
  return emulator != nullptr && *emulator != '\0';
}

// corvidd on the simulated robot in `dir` (configuration, state, socket and
// its log all there), started and READY; in the thesis arena unless `world`
// names another world file. Armed at start (--arm) unless `arm` is false:
// most tests are about a robot that drives.
class SimDaemon {
 public:
  SimDaemon(const fs::path& dir, const std::string& config_text, std::vector<std::string> extra_args = {},
            std::vector<std::string> env = {}, const std::string& time_scale = "10", const fs::path& world = {},
            bool arm = true)
      : dir_(dir), notify(dir / "notify") {
    { std::ofstream(dir / "corvid.toml") << config_text; }
    std::vector<std::string> args{
        corvid::test::corvidd_path(),
        "--config",
        (dir / "corvid.toml").string(),
        "--sim",
        world.empty() ? std::string(corvid::test::source_dir()) + "/worlds/thesis-arena.toml" : world.string(),
        "--time-scale",
        time_scale,
        "--state-dir",
        (dir / "state").string(),
        "--socket",
        (dir / "control.sock").string()};
    if (arm) args.emplace_back("--arm");
    args.insert(args.end(), extra_args.begin(), extra_args.end());
    env.push_back("NOTIFY_SOCKET=" + (dir / "notify").string());
    child = std::make_unique<Child>(args, env, dir / "corvidd.log");
    REQUIRE(notify.wait_for("READY=1", std::chrono::seconds(30)));
    client = std::make_unique<Client>(dir / "control.sock", true);
    REQUIRE(client->connected());
  }
  json ask(const std::string& line) { return client->ask(line); }
  json status() { return client->ask(R"({"request":"status"})"); }
  // Polls the status until `done` holds (returns that status) or `timeout`
  // passes (returns the last one, for the failing check to show).
  template <typename Predicate>
  json status_when(Predicate done, std::chrono::milliseconds timeout = std::chrono::seconds(20)) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    json s = status();
    while (!done(s) && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      s = status();
    }
    return s;
  }
  std::string log() const { return slurp(dir_ / "corvidd.log"); }
  // Whether corvidd's log says `needle` within `timeout` (polled, 10 ms).
  bool log_shows(const std::string& needle, std::chrono::milliseconds timeout = std::chrono::seconds(10)) const {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (log().find(needle) == std::string::npos) {
      if (std::chrono::steady_clock::now() >= until) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return true;
  }
  // SIGTERM and the exit code.
  int stop() {
    child->signal(SIGTERM);
    return child->wait(std::chrono::seconds(20));
  }

 private:
  fs::path dir_;

 public:
  NotifySocket notify;
  std::unique_ptr<Child> child;
  std::unique_ptr<Client> client;
};

}  // namespace corvid::test
