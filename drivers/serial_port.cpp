// LibSerialPort: a thin adapter over libserialport 0.1.1. Note that it
// cannot open a pseudo-terminal (it wants a sysfs entry and TIOCMGET), so
// it is tested on real error paths only; protocol logic lives elsewhere.
#include "corvid/drivers/serial_port.hpp"

#include <libserialport.h>

#include <sys/stat.h>
#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <cstring>

namespace corvid {
namespace {

SerialResult failure(const std::string& what) {
  // libserialport keeps errno for SP_ERR_FAIL; sp_last_error_message() has
  // the OS text.
  const int err = errno != 0 ? errno : EIO;
  char* text = sp_last_error_message();
  std::string message = what + ": " + (text != nullptr ? text : std::strerror(err));
  if (text != nullptr) sp_free_error_message(text);
  return {err, message};
}

}  // namespace

LibSerialPort::LibSerialPort(SerialConfig config) : config_(std::move(config)) {}

LibSerialPort::~LibSerialPort() {
  close();
}

SerialResult LibSerialPort::open() {
  close();
  // Checked first for clear messages: libserialport's own for these cases
  // are generic.
  struct stat st {};
  if (::stat(config_.path.c_str(), &st) != 0) {
    const int err = errno;
    return {err, std::string(std::strerror(err)) +
                     (err == ENOENT ? " (no such serial port: check the wiring and the device name)" : "")};
  }
  if (!S_ISCHR(st.st_mode)) return {ENOTTY, "not a serial device (not a character device)"};
  if (::access(config_.path.c_str(), R_OK | W_OK) != 0) {
    const int err = errno;
    return {err, std::string(std::strerror(err)) + " (add the user to the group that owns the port, usually dialout)"};
  }
  sp_port* port = nullptr;
  errno = 0;
  if (sp_get_port_by_name(config_.path.c_str(), &port) != SP_OK) return failure("cannot look up port");
  if (sp_open(port, SP_MODE_WRITE) != SP_OK) {
    SerialResult r = failure("cannot open");
    sp_free_port(port);
    return r;
  }
  const bool configured = sp_set_baudrate(port, config_.baud) == SP_OK && sp_set_bits(port, 8) == SP_OK &&
                          sp_set_parity(port, SP_PARITY_NONE) == SP_OK && sp_set_stopbits(port, 1) == SP_OK &&
                          sp_set_flowcontrol(port, SP_FLOWCONTROL_NONE) == SP_OK;
  if (!configured) {
    SerialResult r = failure("cannot configure 8N1 at " + std::to_string(config_.baud) + " baud");
    sp_close(port);
    sp_free_port(port);
    return r;
  }
  port_ = port;
  ++connection_;
  return {};
}

void LibSerialPort::close() {
  if (port_ != nullptr) {
    sp_close(port_);
    sp_free_port(port_);
    port_ = nullptr;
  }
}

SerialResult LibSerialPort::write(const std::uint8_t* data, std::size_t size, int timeout_ms) {
  if (port_ == nullptr) return SerialResult::failed(EBADF);
  errno = 0;
  const sp_return n = sp_blocking_write(port_, data, size, static_cast<unsigned>(std::max(timeout_ms, 1)));
  // libserialport keeps errno for SP_ERR_FAIL; its message text would
  // allocate.
  if (n < 0) return SerialResult::failed(errno != 0 ? errno : EIO);
  if (static_cast<std::size_t>(n) != size) return SerialResult::failed(ETIMEDOUT);
  return {};
}

SerialResult LibSerialPort::drain(int /*timeout_ms*/) {
  if (port_ == nullptr) return SerialResult::failed(EBADF);
  // sp_drain has no timeout; the writes before it were already bounded.
  if (sp_drain(port_) != SP_OK) return SerialResult::failed(errno != 0 ? errno : EIO);
  return {};
}

}  // namespace corvid
