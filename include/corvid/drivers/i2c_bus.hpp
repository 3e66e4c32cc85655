// The one bus primitive the sonar driver needs (PX4's transfer(), Linux's
// i2c_msg): write, read, or write-then-read with a repeated start, to a
// 7-bit address. A fake implements it register by register; LinuxI2cBus
// implements it on /dev/i2c-N.
#pragma once

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <string>

namespace corvid {

// 0 on success, else an errno value. NACKs surface as ENXIO or EREMOTEIO
// depending on the adapter (omap-i2c: EREMOTEIO).
struct I2cResult {
  int error = 0;
  // How long the transfer held the caller (0 where nobody measured): a
  // transfer of a few bytes takes under a millisecond at 100 kHz, so a
  // long one means a bus in trouble whatever it returned.
  std::int64_t elapsed_ns = 0;
  bool ok() const { return error == 0; }
  // The device did not acknowledge: absent, or busy ranging.
  bool nack() const { return error == ENXIO || error == EREMOTEIO; }
};

class I2cBus {
 public:
  virtual ~I2cBus() = default;
  virtual I2cResult write(std::uint8_t address, const std::uint8_t* data, std::size_t size) = 0;
  virtual I2cResult read(std::uint8_t address, std::uint8_t* data, std::size_t size) = 0;
  virtual I2cResult write_read(std::uint8_t address, const std::uint8_t* tx, std::size_t tx_size, std::uint8_t* rx,
                               std::size_t rx_size) = 0;
  // Closes and opens the device again (whole-bus recovery); a fake may
  // treat it as a no-op.
  virtual I2cResult reopen() = 0;
  // "/dev/i2c-3", or what a fake calls itself: used in messages.
  virtual const std::string& name() const = 0;
};

// omap-i2c (the Overo's adapter, drivers/i2c/busses/i2c-omap.c) waits a
// fixed OMAP_I2C_TIMEOUT for the controller, both for a busy bus and for a
// transfer to complete, and never reads the adapter timeout I2C_TIMEOUT
// sets. On a bus held low the mainline driver's wait for bus-free ends in
// its bus recovery, which returns EBUSY (omap_i2c_wait_for_bb,
// omap_i2c_recover_bus); a transfer that starts and stalls returns
// ETIMEDOUT. Either comes after this long.
inline constexpr int kOmapI2cTimeoutMs = 1000;
// A transfer that held the caller longer than this ends the cycle's
// transfers and marks the bus suspect, whatever it returned: eight sonars'
// transfers must fit a 300 ms period.
inline constexpr std::int64_t kSlowI2cTransferNs = 50'000'000;

// Linux i2c-dev. Opening fails with a message naming the path and errno.
class LinuxI2cBus final : public I2cBus {
 public:
  // Whole units of 10 ms (I2C_TIMEOUT counts jiffies of 10 ms). Adapters
  // that honour it bound a transfer on a bus held low by it; omap-i2c does
  // not (kOmapI2cTimeoutMs), which is why Srf02Array abandons a cycle at
  // its first timeout.
  static constexpr int kDefaultTimeoutMs = 10;
  explicit LinuxI2cBus(std::string path, int timeout_ms = kDefaultTimeoutMs);
  ~LinuxI2cBus() override;
  LinuxI2cBus(const LinuxI2cBus&) = delete;
  LinuxI2cBus& operator=(const LinuxI2cBus&) = delete;

  // Opens the device and checks it is an I2C adapter (I2C_FUNCS) that can
  // do the SRF02's transfers: plain I2C, or SMBus byte-data writes with
  // I2C-block reads (the same transfers on the wire). Returns an empty
  // string on success, else the reason.
  std::string open();
  bool is_open() const { return fd_ >= 0; }

  I2cResult write(std::uint8_t address, const std::uint8_t* data, std::size_t size) override;
  I2cResult read(std::uint8_t address, std::uint8_t* data, std::size_t size) override;
  I2cResult write_read(std::uint8_t address, const std::uint8_t* tx, std::size_t tx_size, std::uint8_t* rx,
                       std::size_t rx_size) override;
  I2cResult reopen() override;
  const std::string& name() const override { return path_; }

 private:
  I2cResult write_untimed(std::uint8_t address, const std::uint8_t* data, std::size_t size);
  I2cResult read_untimed(std::uint8_t address, std::uint8_t* data, std::size_t size);
  I2cResult write_read_untimed(std::uint8_t address, const std::uint8_t* tx, std::size_t tx_size, std::uint8_t* rx,
                               std::size_t rx_size);
  I2cResult select(std::uint8_t address);
  // open() without the message (reopen() runs in the loop): errno, and
  // which call failed.
  int open_device(const char** failed_call);

  std::string path_;
  int timeout_ms_;
  int fd_ = -1;
  int selected_ = -1;
  // An SMBus-only adapter (i2c-stub, some SMBus controllers): register
  // reads go as SMBus I2C-block reads, not I2C_RDWR.
  bool smbus_only_ = false;
};

// "/dev/i2c-3: address 0x70: Remote I/O error (errno 121)"
std::string describe_i2c_error(const std::string& bus, std::uint8_t address, int error);

}  // namespace corvid
