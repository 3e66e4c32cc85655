// A strict register-level model of SRF02 sonars on an I2C bus. The tests use
// it to check the driver byte for byte, the simulator feeds it ranges from
// its world: the real Srf02Array runs unchanged against it.
//
// Strict: an unknown command or register, a write to a read-only register
// or a transfer of the wrong length is recorded as a violation (tests fail
// on any) and answered with EINVAL. Timing: a ranging keeps the chip busy
// for 65 ms of the clock's time, during which it NACKs (or, as some units
// are reported to, answers 0xFF); the result appears only afterwards.
#pragma once

#include "corvid/clock.hpp"
#include "corvid/drivers/i2c_bus.hpp"
#include "corvid/drivers/srf02.hpp"
#include "corvid/rng.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace corvid::sim {

struct Srf02Chip {
  std::uint8_t address = 0x70;  // 7-bit
  std::uint8_t revision = 6;
  // The true distance to the nearest echo, in cm; nullopt = nothing there.
  std::optional<double> range_cm = 100.0;

  // Faults a test or the simulator may inject.
  bool present = true;                    // false: never acknowledges (unplugged)
  bool nack = false;                      // NACKs every transfer
  bool no_echo = false;                   // every ranging finds nothing
  double noise_cm = 0.0;                  // Gaussian noise on each ranging
  std::optional<std::uint16_t> stuck_cm;  // reports this whatever it sees
  double offset_cm = 0.0;                 // added to every echo (a transducer or timing fault)
  // An echo inside the minimum range answered as this many cm, a reading
  // the driver takes for valid, instead of the below-minimum report; 0:
  // the report (some units answer 17-18 cm: worlds/README.md).
  double inside_minimum_cm = 0.0;

  // State (read-only for users).
  std::int64_t busy_until_ns = 0;
  std::uint16_t range_register = 0;
  std::uint16_t pending_range = 0;
  std::uint8_t pointer = 0;
  int address_step = 0;  // progress through 0xA0, 0xAA, 0xA5
  std::uint64_t rangings = 0;
};

struct I2cTransfer {
  enum class Kind : std::uint8_t { write, read, write_read } kind;
  std::uint8_t address;
  std::vector<std::uint8_t> tx;
  std::size_t rx_size;
  std::int64_t time_ns;
  int error;
};

class FakeSrf02Bus final : public I2cBus {
 public:
  enum class Busy : std::uint8_t { nack, ones };
  static constexpr std::int64_t kRangingNs = 65'000'000;
  // Echoes closer than this are lost in the ringing; the chip reports it.
  static constexpr std::uint16_t kClosestReportCm = 15;
  static constexpr double kFarthestCm = srf02::kMaximumRangeCm;

  explicit FakeSrf02Bus(const Clock& clock, std::string name = "fake-i2c", std::uint64_t seed = 1);

  Srf02Chip& add(std::uint8_t address, std::optional<double> range_cm = 100.0);
  Srf02Chip* chip(std::uint8_t address);
  std::vector<Srf02Chip>& chips() { return chips_; }

  // Called at each ranging to get the distance a chip sees (the world).
  void set_range_source(std::function<std::optional<double>(const Srf02Chip&)> source) {
    range_source_ = std::move(source);
  }
  void set_busy_behaviour(Busy busy) { busy_ = busy; }
  // Whole-bus fault: every transfer fails (SDA held low), with ETIMEDOUT
  // unless set_fixed_adapter_block() says otherwise.
  void set_stuck(bool stuck) { stuck_ = stuck; }
  // Models the adapter's timeout (i2c-dev's I2C_TIMEOUT): a transfer on a
  // stuck bus returns only after `timeout_ms` on `waiter`, as a real one
  // blocks in the ioctl. Without a waiter it fails at once.
  void set_adapter_timeout(Clock* waiter, int timeout_ms) {
    waiter_ = waiter;
    timeout_ns_ = static_cast<std::int64_t>(timeout_ms) * 1'000'000;
  }
  // Models omap-i2c instead: a transfer on a stuck bus blocks `block_ms` on
  // `waiter` whatever set_adapter_timeout() asked, as the Overo's adapter
  // ignores I2C_TIMEOUT (kOmapI2cTimeoutMs), and then fails with EBUSY, as
  // the mainline driver's bus recovery does (ETIMEDOUT: an older driver's,
  // or a transfer that stalls once started). Tests may shorten the block.
  void set_fixed_adapter_block(Clock* waiter, int block_ms = kOmapI2cTimeoutMs, int held_error = EBUSY) {
    waiter_ = waiter;
    fixed_block_ns_ = static_cast<std::int64_t>(block_ms) * 1'000'000;
    held_error_ = held_error;
  }
  // Every transfer on a free bus takes `ms` on `waiter` and succeeds.
  void set_slow_transfers(Clock* waiter, int ms) {
    waiter_ = waiter;
    slow_ns_ = static_cast<std::int64_t>(ms) * 1'000'000;
  }
  bool stuck() const { return stuck_; }

  const std::vector<std::string>& violations() const { return violations_; }
  const std::vector<I2cTransfer>& transfers() const { return transfers_; }
  void clear_transfers() { transfers_.clear(); }
  void keep_transfers(bool keep) { keep_transfers_ = keep; }
  int reopens() const { return reopens_; }

  I2cResult write(std::uint8_t address, const std::uint8_t* data, std::size_t size) override;
  I2cResult read(std::uint8_t address, std::uint8_t* data, std::size_t size) override;
  I2cResult write_read(std::uint8_t address, const std::uint8_t* tx, std::size_t tx_size, std::uint8_t* rx,
                       std::size_t rx_size) override;
  I2cResult reopen() override;
  const std::string& name() const override { return name_; }

 private:
  // The chip that acknowledges `address` now, or an error.
  Srf02Chip* acknowledge(std::uint8_t address, I2cResult& result);
  I2cResult do_write(Srf02Chip& chip, const std::uint8_t* data, std::size_t size);
  I2cResult do_read(Srf02Chip& chip, std::uint8_t* data, std::size_t size);
  I2cResult command(Srf02Chip& chip, std::uint8_t value);
  void settle(Srf02Chip& chip);
  bool busy(const Srf02Chip& chip) const { return clock_.now_ns() < chip.busy_until_ns; }
  I2cResult violation(std::string what);
  void log(I2cTransfer::Kind kind, std::uint8_t address, const std::uint8_t* tx, std::size_t tx_size,
           std::size_t rx_size, const I2cResult& result);

  const Clock& clock_;
  std::string name_;
  Rng rng_;
  std::vector<Srf02Chip> chips_;
  std::function<std::optional<double>(const Srf02Chip&)> range_source_;
  Busy busy_ = Busy::nack;
  bool stuck_ = false;
  Clock* waiter_ = nullptr;
  std::int64_t timeout_ns_ = 0;
  std::int64_t fixed_block_ns_ = 0;  // > 0: the adapter ignores timeout_ns_
  int held_error_ = ETIMEDOUT;       // what a transfer on a stuck bus returns
  std::int64_t slow_ns_ = 0;
  bool keep_transfers_ = true;
  int reopens_ = 0;
  std::vector<std::string> violations_;
  std::vector<I2cTransfer> transfers_;
};

}  // namespace corvid::sim
