#include "corvid/sim/sim_sabertooth.hpp"

#include "corvid/drivers/sabertooth.hpp"

#include <algorithm>

namespace corvid::sim {

SimSabertooth::SimSabertooth(const Clock& clock, std::uint8_t address, Mode mode, std::string name)
    : clock_(clock), address_(address), mode_(mode), name_(std::move(name)) {}

SerialResult SimSabertooth::open() {
  if (unplugged_) return {ENOENT, "No such file or directory (unplugged)"};
  open_ = true;
  ++connection_;
  return {};
}

void SimSabertooth::set_unplugged(bool unplugged) {
  unplugged_ = unplugged;
  if (unplugged) open_ = false;
}

void SimSabertooth::power_cycle() {
  have_ = 0;
  timeout_units_ = 0;
  motor_[0] = motor_[1] = 0.0F;
  mixed_drive_ = mixed_turn_ = 0.0F;
  autobauded_ = false;
  heard_since_power_up_ = false;
}

SerialResult SimSabertooth::write(const std::uint8_t* data, std::size_t size, int /*timeout_ms*/) {
  if (unplugged_) return SerialResult::failed(EIO);
  if (!open_) return SerialResult::failed(EBADF);
  for (std::size_t i = 0; i < size; ++i) {
    if (keep_bytes_) bytes_.push_back(data[i]);
    feed(data[i]);
  }
  return {};
}

bool SimSabertooth::timed_out() const {
  if (timeout_units_ == 0) return false;
  return clock_.now_ns() - last_command_ns_ > static_cast<std::int64_t>(timeout_units_) * 100'000'000LL;
}

float SimSabertooth::motor1() const {
  return timed_out() ? 0.0F : motor_[0];
}
float SimSabertooth::motor2() const {
  return timed_out() ? 0.0F : motor_[1];
}

void SimSabertooth::feed(std::uint8_t byte) {
  if (mode_ == Mode::simplified) {
    last_command_ns_ = clock_.now_ns();
    if (byte == sabertooth::kSimplifiedAllStop) {
      motor_[0] = motor_[1] = 0.0F;
    } else if (byte < 128) {
      motor_[0] = static_cast<float>(byte - sabertooth::kSimplifiedMotor1Stop) / 63.0F;
    } else {
      motor_[1] = static_cast<float>(byte - sabertooth::kSimplifiedMotor2Stop) / 63.0F;
    }
    return;
  }
  // The autobaud byte is only meaningful as the first after power-up.
  const bool first = !heard_since_power_up_;
  heard_since_power_up_ = true;
  if (first && byte == sabertooth::kAutobaud) {
    autobauded_ = true;
    return;
  }
  // A packet starts with an address byte (bit 7 set); data bytes never
  // have it, which is how the real driver resynchronises.
  if (have_ == 0 && (byte & 0x80U) == 0) return;
  if (have_ > 0 && (byte & 0x80U) != 0) have_ = 0;
  partial_[static_cast<std::size_t>(have_ & 3)] = byte;
  if (++have_ < 4) return;
  have_ = 0;
  const SabertoothPacket p{partial_[0], partial_[1], partial_[2], partial_[3]};
  if (p.address != address_) return;
  if (sabertooth::checksum(p.address, p.command, p.data) != p.checksum) {
    ++bad_checksums_;
    return;
  }
  last_packet_ = p;
  ++packet_count_;
  if (keep_bytes_) packets_.push_back(p);
  apply(p);
}

void SimSabertooth::apply(const SabertoothPacket& p) {
  const float power = static_cast<float>(p.data) / static_cast<float>(sabertooth::kMaxData);
  switch (p.command) {
    case sabertooth::kMotor1Forward: motor_[0] = power; break;
    case sabertooth::kMotor1Backward: motor_[0] = -power; break;
    case sabertooth::kMotor2Forward: motor_[1] = power; break;
    case sabertooth::kMotor2Backward: motor_[1] = -power; break;
    case sabertooth::kSerialTimeout: timeout_units_ = p.data; break;
    // Mixed mode: drive and turn combine as left = drive + turn.
    case sabertooth::kMixedForward:
    case sabertooth::kMixedBackward:
    case sabertooth::kMixedTurnRight:
    case sabertooth::kMixedTurnLeft: {
      if (p.command == sabertooth::kMixedForward) mixed_drive_ = power;
      if (p.command == sabertooth::kMixedBackward) mixed_drive_ = -power;
      if (p.command == sabertooth::kMixedTurnRight) mixed_turn_ = power;
      if (p.command == sabertooth::kMixedTurnLeft) mixed_turn_ = -power;
      motor_[0] = std::max(-1.0F, std::min(1.0F, mixed_drive_ + mixed_turn_));
      motor_[1] = std::max(-1.0F, std::min(1.0F, mixed_drive_ - mixed_turn_));
      break;
    }
    default: break;  // battery, baud, ramping, deadband: accepted, not modelled
  }
  last_command_ns_ = clock_.now_ns();
}

}  // namespace corvid::sim
