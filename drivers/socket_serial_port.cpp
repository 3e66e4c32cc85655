#include "corvid/drivers/serial_port.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <cerrno>
#include <chrono>
#include <cstring>

namespace corvid {

SocketSerialPort::SocketSerialPort(std::string path) : path_(std::move(path)) {}

SocketSerialPort::~SocketSerialPort() {
  close();
}

SerialResult SocketSerialPort::open() {
  close();
  const std::string socket_path = path_.substr(std::strlen(kScheme));
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (socket_path.empty() || socket_path.size() >= sizeof addr.sun_path) {
    return {EINVAL, "not a usable socket path"};
  }
  std::memcpy(addr.sun_path, socket_path.c_str(), socket_path.size());
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) return {errno, std::strerror(errno)};
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    ::close(fd);
    return {e, std::string("cannot connect: ") + std::strerror(e)};
  }
  fd_ = fd;
  ++connection_;
  return {};
}

void SocketSerialPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

SerialResult SocketSerialPort::write(const std::uint8_t* data, std::size_t size, int timeout_ms) {
  if (fd_ < 0) return SerialResult::failed(EBADF);
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::send(fd_, data + done, size - done, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      return SerialResult::failed(errno);
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
    pollfd p{fd_, POLLOUT, 0};
    if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) {
      return SerialResult::failed(ETIMEDOUT);
    }
  }
  return {};
}

}  // namespace corvid
