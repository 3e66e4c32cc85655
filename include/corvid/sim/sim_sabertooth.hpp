// A simulated Sabertooth behind the SerialPort interface: it parses
// packetized (or simplified) serial byte by byte as the real one does,
// ignores packets with a bad checksum, and honours the serial timeout by
// stopping both motors when no valid command arrives in time. Without a
// timeout (none set since power-up) the motors run on the last command for
// ever, as the real ones do.
#pragma once

#include "corvid/clock.hpp"
#include "corvid/drivers/serial_port.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace corvid::sim {

struct SabertoothPacket {
  std::uint8_t address, command, data, checksum;
};

class SimSabertooth final : public SerialPort {
 public:
  enum class Mode : std::uint8_t { packetized, simplified };
  SimSabertooth(const Clock& clock, std::uint8_t address = 128, Mode mode = Mode::packetized,
                std::string name = "sim-sabertooth");

  // SerialPort
  SerialResult open() override;
  void close() override { open_ = false; }
  bool is_open() const override { return open_; }
  SerialResult write(const std::uint8_t* data, std::size_t size, int timeout_ms) override;
  SerialResult drain(int) override { return open_ ? SerialResult{} : SerialResult::failed(EBADF); }
  std::uint64_t connection() const override { return connection_; }
  const std::string& name() const override { return name_; }

  // The driver's outputs in [-1, 1] (motor 1, motor 2), after the timeout.
  float motor1() const;
  float motor2() const;
  bool timed_out() const;
  // Faults: the cable (or USB adapter) is gone.
  void set_unplugged(bool unplugged);
  // Faults: the driver lost power for a moment (a brownout of its supply
  // alone; the host's port stays open and sees nothing). It comes back
  // stopped, with the serial timeout off (command 14 is not stored), a
  // half-received packet dropped, and, on a v1 unit, waiting for 0xAA.
  void power_cycle();

  const std::vector<std::uint8_t>& bytes() const { return bytes_; }
  // Every valid packet (only while keep_bytes is on), the last one, and how many.
  const std::vector<SabertoothPacket>& packets() const { return packets_; }
  const SabertoothPacket& last_packet() const { return last_packet_; }
  std::uint64_t packet_count() const { return packet_count_; }
  std::uint64_t bad_checksums() const { return bad_checksums_; }
  bool autobauded() const { return autobauded_; }
  int serial_timeout_units() const { return timeout_units_; }
  // Off in long simulations: memory stays constant.
  void keep_bytes(bool keep) { keep_bytes_ = keep; }

 private:
  void feed(std::uint8_t byte);
  void apply(const SabertoothPacket& p);

  const Clock& clock_;
  std::uint8_t address_;
  Mode mode_;
  std::string name_;
  bool open_ = false;
  bool unplugged_ = false;
  std::uint64_t connection_ = 0;
  std::vector<std::uint8_t> bytes_;
  std::vector<SabertoothPacket> packets_;
  SabertoothPacket last_packet_{};
  std::uint64_t packet_count_ = 0;
  std::uint8_t partial_[4]{};
  int have_ = 0;
  bool autobauded_ = false;
  bool heard_since_power_up_ = false;  // 0xAA counts only as the first byte
  bool keep_bytes_ = true;
  std::uint64_t bad_checksums_ = 0;
  int timeout_units_ = 0;
  std::int64_t last_command_ns_ = 0;
  float motor_[2]{};
  float mixed_drive_ = 0.0F;
  float mixed_turn_ = 0.0F;
};

}  // namespace corvid::sim
