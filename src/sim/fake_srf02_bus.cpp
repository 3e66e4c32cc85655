#include "corvid/sim/fake_srf02_bus.hpp"

#include "corvid/drivers/srf02.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace corvid::sim {
namespace {

std::string hex(unsigned value) {
  char text[8];
  std::snprintf(text, sizeof text, "0x%02x", value);
  return text;
}

constexpr std::uint8_t kLastRegister = 5;

}  // namespace

FakeSrf02Bus::FakeSrf02Bus(const Clock& clock, std::string name, std::uint64_t seed)
    : clock_(clock), name_(std::move(name)), rng_(seed) {}

Srf02Chip& FakeSrf02Bus::add(std::uint8_t address, std::optional<double> range_cm) {
  Srf02Chip chip;
  chip.address = address;
  chip.range_cm = range_cm;
  chips_.push_back(chip);
  return chips_.back();
}

Srf02Chip* FakeSrf02Bus::chip(std::uint8_t address) {
  for (auto& c : chips_) {
    if (c.address == address) return &c;
  }
  return nullptr;
}

I2cResult FakeSrf02Bus::violation(std::string what) {
  violations_.push_back(name_ + ": " + std::move(what));
  return {EINVAL};
}

void FakeSrf02Bus::log(I2cTransfer::Kind kind, std::uint8_t address, const std::uint8_t* tx, std::size_t tx_size,
                       std::size_t rx_size, const I2cResult& result) {
  if (!keep_transfers_) return;
  transfers_.push_back(
      {kind, address, std::vector<std::uint8_t>(tx, tx + tx_size), rx_size, clock_.now_ns(), result.error});
}

Srf02Chip* FakeSrf02Bus::acknowledge(std::uint8_t address, I2cResult& result) {
  if (stuck_) {
    const std::int64_t block_ns = fixed_block_ns_ > 0 ? fixed_block_ns_ : timeout_ns_;
    if (waiter_ != nullptr) waiter_->sleep_until_ns(waiter_->now_ns() + block_ns);
    result = {held_error_};
    return nullptr;
  }
  // A slow adapter (clock stretching, a bus at its limit): the transfer
  // goes through, late.
  if (slow_ns_ > 0 && waiter_ != nullptr) waiter_->sleep_until_ns(waiter_->now_ns() + slow_ns_);
  Srf02Chip* c = chip(address);
  if (c == nullptr || !c->present || c->nack) {
    result = {ENXIO};
    return nullptr;
  }
  settle(*c);
  result = {};
  return c;
}

void FakeSrf02Bus::settle(Srf02Chip& c) {
  // A finished ranging's result becomes visible in registers 2-3.
  if (!busy(c)) c.range_register = c.pending_range;
}

I2cResult FakeSrf02Bus::do_write(Srf02Chip& c, const std::uint8_t* data, std::size_t size) {
  if (busy(c)) return {ENXIO};  // a ranging chip does not listen
  if (size == 0) return violation("empty write to " + hex(c.address));
  const std::uint8_t reg = data[0];
  if (reg > kLastRegister)
    return violation("write to unknown register " + std::to_string(reg) + " of " + hex(c.address));
  if (size == 1) {
    c.pointer = reg;
    return {};
  }
  if (size != 2) return violation("write of " + std::to_string(size) + " bytes to " + hex(c.address));
  if (reg != srf02::kCommandRegister) {
    return violation("write to read-only register " + std::to_string(reg) + " of " + hex(c.address));
  }
  c.pointer = reg;
  return command(c, data[1]);
}

I2cResult FakeSrf02Bus::command(Srf02Chip& c, std::uint8_t value) {
  // The address change sequence: any other write in between breaks it.
  if (c.address_step == 3) {
    c.address_step = 0;
    if (value >= 0xE0 && value <= 0xFE && value % 2 == 0) {
      c.address = static_cast<std::uint8_t>(value >> 1U);
      return {};
    }
    return violation("address change to invalid 8-bit address " + hex(value));
  }
  if (value == srf02::kAddressSequence[c.address_step]) {
    ++c.address_step;
    return {};
  }
  c.address_step = value == srf02::kAddressSequence[0] ? 1 : 0;
  if (c.address_step == 1) return {};

  switch (value) {
    case srf02::kRangeInches:
    case srf02::kRangeCentimetres:
    case srf02::kRangeMicroseconds:
    case srf02::kFakeRangeInches:
    case srf02::kFakeRangeCentimetres:
    case srf02::kFakeRangeMicroseconds: {
      std::optional<double> cm = range_source_ ? range_source_(c) : c.range_cm;
      if (c.no_echo) cm.reset();
      if (cm) cm = *cm + c.offset_cm;
      if (cm && c.noise_cm > 0.0) cm = *cm + c.noise_cm * static_cast<double>(rng_.normal());
      std::uint16_t result = 0;  // 0: no echo within the window
      if (c.stuck_cm) {
        result = *c.stuck_cm;
      } else if (cm && *cm <= kFarthestCm) {
        double near = std::max(*cm, static_cast<double>(kClosestReportCm));
        if (c.inside_minimum_cm > 0.0 && *cm < srf02::kMinimumRangeCm) near = c.inside_minimum_cm;
        const std::uint8_t unit = static_cast<std::uint8_t>(value & 0x0FU);  // 0: in, 1: cm, 2: us (also fake)
        const double scaled =
            unit == 0x0 || unit == 0x6 ? near / 2.54 : (unit == 0x1 || unit == 0x7 ? near : near * 58.0);
        result = static_cast<std::uint16_t>(std::lround(std::min(scaled, 65000.0)));
      }
      c.pending_range = result;
      c.busy_until_ns = clock_.now_ns() + kRangingNs;
      ++c.rangings;
      return {};
    }
    case srf02::kBurstOnly: c.busy_until_ns = clock_.now_ns() + kRangingNs; return {};
    case srf02::kAutotuneRestart: return {};
    default: return violation("unknown command " + hex(value) + " to " + hex(c.address));
  }
}

I2cResult FakeSrf02Bus::do_read(Srf02Chip& c, std::uint8_t* data, std::size_t size) {
  if (size == 0) return violation("empty read from " + hex(c.address));
  if (busy(c)) {
    if (busy_ == Busy::nack) return {ENXIO};
    std::fill(data, data + size, srf02::kBusy);
    return {};
  }
  for (std::size_t i = 0; i < size; ++i) {
    const std::uint8_t reg = c.pointer;
    if (reg > kLastRegister) {
      return violation("read past register " + std::to_string(kLastRegister) + " of " + hex(c.address));
    }
    switch (reg) {
      case 0: data[i] = c.revision; break;
      case 1: data[i] = srf02::kUnusedRegisterValue; break;
      case 2: data[i] = static_cast<std::uint8_t>(c.range_register >> 8U); break;
      case 3: data[i] = static_cast<std::uint8_t>(c.range_register & 0xFFU); break;
      case 4: data[i] = 0; break;
      default: data[i] = 18; break;  // autotune minimum, cm after settling
    }
    ++c.pointer;
  }
  return {};
}

I2cResult FakeSrf02Bus::write(std::uint8_t address, const std::uint8_t* data, std::size_t size) {
  const std::int64_t began = clock_.now_ns();
  I2cResult r;
  if (Srf02Chip* c = acknowledge(address, r)) r = do_write(*c, data, size);
  r.elapsed_ns = clock_.now_ns() - began;
  log(I2cTransfer::Kind::write, address, data, size, 0, r);
  return r;
}

I2cResult FakeSrf02Bus::read(std::uint8_t address, std::uint8_t* data, std::size_t size) {
  const std::int64_t began = clock_.now_ns();
  I2cResult r;
  if (Srf02Chip* c = acknowledge(address, r)) r = do_read(*c, data, size);
  r.elapsed_ns = clock_.now_ns() - began;
  log(I2cTransfer::Kind::read, address, nullptr, 0, size, r);
  return r;
}

I2cResult FakeSrf02Bus::write_read(std::uint8_t address, const std::uint8_t* tx, std::size_t tx_size, std::uint8_t* rx,
                                   std::size_t rx_size) {
  const std::int64_t began = clock_.now_ns();
  I2cResult r;
  if (Srf02Chip* c = acknowledge(address, r)) {
    if (tx_size != 1) {
      r = violation("write-then-read must set the register pointer with one byte, got " + std::to_string(tx_size));
    } else if (busy(*c) && busy_ == Busy::nack) {
      r = {ENXIO};
    } else if (tx[0] > kLastRegister) {
      r = violation("read of unknown register " + std::to_string(tx[0]) + " of " + hex(address));
    } else {
      c->pointer = tx[0];
      r = do_read(*c, rx, rx_size);
    }
  }
  r.elapsed_ns = clock_.now_ns() - began;
  log(I2cTransfer::Kind::write_read, address, tx, tx_size, rx_size, r);
  return r;
}

I2cResult FakeSrf02Bus::reopen() {
  ++reopens_;
  // Reopening the device does not touch the wires: it does not block.
  return stuck_ ? I2cResult{held_error_} : I2cResult{};
}

}  // namespace corvid::sim
