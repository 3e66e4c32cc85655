// LinuxI2cBus: i2c-dev with libi2c (i2c-tools) for the SMBus byte write the
// SRF02 command is, and I2C_RDWR for the register read, which needs a
// repeated start between the register pointer write and the read. An
// adapter that speaks only SMBus gets that read as an SMBus I2C-block read:
// on the wire the same start, pointer, repeated start and bytes.
#include "corvid/drivers/i2c_bus.hpp"

#include "corvid/drivers/device_lock.hpp"

extern "C" {
#include <i2c/smbus.h>
}
#include <linux/i2c-dev.h>
#include <linux/i2c.h>

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>

namespace corvid {

std::string describe_i2c_error(const std::string& bus, std::uint8_t address, int error) {
  char addr[8];
  std::snprintf(addr, sizeof addr, "0x%02x", address);
  return bus + ": address " + addr + ": " + std::strerror(error) + " (errno " + std::to_string(error) + ")";
}

LinuxI2cBus::LinuxI2cBus(std::string path, int timeout_ms) : path_(std::move(path)), timeout_ms_(timeout_ms) {}

LinuxI2cBus::~LinuxI2cBus() {
  if (fd_ >= 0) ::close(fd_);
}

int LinuxI2cBus::open_device(const char** failed_call) {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  selected_ = -1;
  auto fail = [&](const char* call, int err, int fd) {
    if (fd >= 0) ::close(fd);
    if (failed_call != nullptr) *failed_call = call;
    return err;
  };
  const int fd = ::open(path_.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) return fail("open", errno, -1);
  // Before any transfer: a second program's would interleave with ours.
  // Without naming the holder: reopen() runs in the loop, which neither
  // allocates nor reads files; open() names it.
  if (!try_lock_device(fd)) return fail("lock", EBUSY, fd);
  unsigned long funcs = 0;
  if (::ioctl(fd, I2C_FUNCS, &funcs) != 0) return fail("I2C_FUNCS", errno, fd);
  constexpr unsigned long kSmbus = I2C_FUNC_SMBUS_WRITE_BYTE_DATA | I2C_FUNC_SMBUS_READ_I2C_BLOCK;
  const bool smbus_only = (funcs & I2C_FUNC_I2C) == 0;
  if (smbus_only && (funcs & kSmbus) != kSmbus) return fail("I2C_FUNC_I2C", EOPNOTSUPP, fd);
  const unsigned long units = static_cast<unsigned long>((timeout_ms_ + 9) / 10);
  if (::ioctl(fd, I2C_TIMEOUT, units) != 0) return fail("I2C_TIMEOUT", errno, fd);
  fd_ = fd;
  smbus_only_ = smbus_only;
  return 0;
}

std::string LinuxI2cBus::open() {
  const char* call = "";
  const int err = open_device(&call);
  if (err == 0) return {};
  const std::string code = std::string(std::strerror(err)) + " (errno " + std::to_string(err) + ")";
  if (std::strcmp(call, "open") == 0) {
    std::string hint;
    if (err == ENOENT) hint = " (no such bus: is the i2c-dev module loaded and the bus enabled in the device tree?)";
    if (err == EACCES) hint = " (no permission: add the user to the group that owns the device, usually i2c)";
    return path_ + ": " + code + hint;
  }
  if (std::strcmp(call, "lock") == 0) {
    const int probe = ::open(path_.c_str(), O_RDWR | O_CLOEXEC);
    const std::string who = probe >= 0 ? lock_device(probe, path_) : std::string();
    if (probe >= 0) ::close(probe);
    return who.empty() ? path_ + " is in use by another program" : who;
  }
  if (std::strcmp(call, "I2C_FUNCS") == 0) return path_ + ": not an I2C adapter (I2C_FUNCS: " + code + ")";
  if (std::strcmp(call, "I2C_FUNC_I2C") == 0) {
    return path_ +
           ": the adapter can do neither plain I2C transfers (I2C_FUNC_I2C) nor SMBus byte-data writes with "
           "I2C-block reads, which the SRF02 needs";
  }
  return path_ + ": cannot set the adapter timeout to " + std::to_string(timeout_ms_) + " ms (I2C_TIMEOUT: " + code +
         ")";
}

I2cResult LinuxI2cBus::reopen() {
  // The real errno, for the caller's report.
  return {open_device(nullptr)};
}

I2cResult LinuxI2cBus::select(std::uint8_t address) {
  if (fd_ < 0) return {EBADF};
  if (selected_ == address) return {};
  if (::ioctl(fd_, I2C_SLAVE, static_cast<unsigned long>(address)) != 0) {
    // EBUSY here is a kernel driver owning the address (a PCA954x mux sits
    // at 0x70 too), not a held bus: it must not end the cycle as one.
    return {errno == EBUSY ? EADDRINUSE : errno};
  }
  selected_ = address;
  return {};
}

namespace {

std::int64_t monotonic_ns() {
  timespec t{};
  ::clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

// The call's result with how long it held the caller: the sonar array
// gives up a cycle on a slow transfer whatever the adapter returned.
template <typename Transfer>
I2cResult timed(Transfer transfer) {
  const std::int64_t began = monotonic_ns();
  I2cResult r = transfer();
  r.elapsed_ns = monotonic_ns() - began;
  return r;
}

}  // namespace

I2cResult LinuxI2cBus::write(std::uint8_t address, const std::uint8_t* data, std::size_t size) {
  return timed([&] { return write_untimed(address, data, size); });
}

I2cResult LinuxI2cBus::read(std::uint8_t address, std::uint8_t* data, std::size_t size) {
  return timed([&] { return read_untimed(address, data, size); });
}

I2cResult LinuxI2cBus::write_read(std::uint8_t address, const std::uint8_t* tx, std::size_t tx_size, std::uint8_t* rx,
                                  std::size_t rx_size) {
  return timed([&] { return write_read_untimed(address, tx, tx_size, rx, rx_size); });
}

I2cResult LinuxI2cBus::write_untimed(std::uint8_t address, const std::uint8_t* data, std::size_t size) {
  if (auto r = select(address); !r.ok()) return r;
  if (size == 2) {
    // libi2c returns -errno on failure.
    const int rc = i2c_smbus_write_byte_data(fd_, data[0], data[1]);
    return rc < 0 ? I2cResult{-rc} : I2cResult{};
  }
  const ssize_t n = ::write(fd_, data, size);
  if (n < 0) return {errno};
  return static_cast<std::size_t>(n) == size ? I2cResult{} : I2cResult{EIO};
}

I2cResult LinuxI2cBus::read_untimed(std::uint8_t address, std::uint8_t* data, std::size_t size) {
  if (auto r = select(address); !r.ok()) return r;
  const ssize_t n = ::read(fd_, data, size);
  if (n < 0) return {errno};
  return static_cast<std::size_t>(n) == size ? I2cResult{} : I2cResult{EIO};
}

I2cResult LinuxI2cBus::write_read_untimed(std::uint8_t address, const std::uint8_t* tx, std::size_t tx_size,
                                          std::uint8_t* rx, std::size_t rx_size) {
  if (fd_ < 0) return {EBADF};
  if (smbus_only_) {
    if (tx_size != 1 || rx_size > I2C_SMBUS_BLOCK_MAX) return {EOPNOTSUPP};
    if (auto r = select(address); !r.ok()) return r;
    const int n = i2c_smbus_read_i2c_block_data(fd_, tx[0], static_cast<std::uint8_t>(rx_size), rx);
    if (n < 0) return {-n};
    return static_cast<std::size_t>(n) == rx_size ? I2cResult{} : I2cResult{EIO};
  }
  i2c_msg messages[2] = {};
  messages[0].addr = address;
  messages[0].flags = 0;
  messages[0].len = static_cast<__u16>(tx_size);
  messages[0].buf = const_cast<std::uint8_t*>(tx);  // the kernel does not write a write message
  messages[1].addr = address;
  messages[1].flags = I2C_M_RD;
  messages[1].len = static_cast<__u16>(rx_size);
  messages[1].buf = rx;
  i2c_rdwr_ioctl_data transfer{messages, 2};
  if (::ioctl(fd_, I2C_RDWR, &transfer) < 0) return {errno};
  return {};
}

}  // namespace corvid
