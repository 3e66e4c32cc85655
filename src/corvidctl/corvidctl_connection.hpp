// corvidctl's line-oriented connection to corvidd's control socket.
#pragma once

#include <nlohmann/json.hpp>

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <cerrno>
#include <cstring>
#include <string>

namespace corvidctl {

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

}  // namespace corvidctl
