#include "daemon.hpp"

#include "corvid/sim/robot.hpp"
#include "corvid/sim/world.hpp"

#include <chrono>
#include <thread>

namespace corvid {

namespace {

// The simulated robot's clock, paced against the wall clock: sleeping
// advances the simulation, then waits until the scaled real time catches
// up (scale 0: no waiting at all).
class PacedClock final : public Clock {
 public:
  PacedClock(Clock& sim, double scale) : sim_(sim), scale_(scale), wall_origin_(wall_.now_ns()) {}
  std::int64_t now_ns() const override { return sim_.now_ns(); }
  void sleep_until_ns(std::int64_t deadline_ns) override {
    sim_.sleep_until_ns(deadline_ns);
    if (scale_ > 0.0) wall_.sleep_until_ns(wall_for(deadline_ns));
  }
  // When the wall clock should read `sim_ns` (scale > 0 only).
  std::int64_t wall_for(std::int64_t sim_ns) const {
    return wall_origin_ + static_cast<std::int64_t>(static_cast<double>(sim_ns) / scale_);
  }
  bool paced() const { return scale_ > 0.0; }

 private:
  Clock& sim_;
  double scale_;
  MonotonicClock wall_;
  std::int64_t wall_origin_;
};

}  // namespace

bool Daemon::start_devices() {
  const ReportSink report = reports_.sink();
  I2cBus* bus = nullptr;
  if (!options_.sim_world.empty()) {
    auto world = sim::load_world(options_.sim_world);
    if (!world) {
      log_->critical("{}", world.error());
      return false;
    }
    world_ = std::make_unique<sim::World>(std::move(*world));
    sim::SimConfig sc;
    sc.addresses = config_.sonars.addresses;
    sc.sabertooth_address = config_.sabertooth.address;
    sc.left_motor = config_.sabertooth.left_motor;
    sim_ = std::make_unique<sim::SimulatedCorvid>(*world_, sc, options_.seed);
    Rng rng(options_.seed);
    sim_->robot().set_pose(world_->starts.empty() ? sim_->robot().random_free_pose(rng)
                                                  : world_->starts.begin()->second);
    auto paced = std::make_unique<PacedClock>(sim_->clock(), options_.time_scale);
    if (paced->paced()) {
      // Lateness is measured against the wall clock the simulation is paced to.
      jitter_of_ = [clock = paced.get(), wall = MonotonicClock()](std::int64_t expected) {
        return wall.now_ns() - clock->wall_for(expected);
      };
    }
    clock_ = std::move(paced);
    bus = &sim_->i2c();
    // A stuck simulated bus blocks each transfer as the real adapter would.
    sim_->i2c().set_adapter_timeout(&sim_->clock(), config_.i2c_timeout_ms);
    log_->info("simulated robot in world '{}' ({}), time scale {}", world_->name, options_.sim_world,
               options_.time_scale > 0.0 ? std::to_string(options_.time_scale) : std::string("max"));
  } else {
    clock_ = std::make_unique<MonotonicClock>();
    jitter_of_ = [clock = clock_.get()](std::int64_t expected) { return clock->now_ns() - expected; };
    auto linux_bus = std::make_unique<LinuxI2cBus>(config_.i2c_bus, config_.i2c_timeout_ms);
    if (const std::string problem = linux_bus->open(); !problem.empty()) {
      // Keep running: the tracks stay stopped and the bus is reopened with
      // backoff until it appears.
      log_->error("{}", problem);
    }
    bus_ = std::move(linux_bus);
    bus = bus_.get();
  }
  // The simulated motor driver sits behind the same reconnecting port as a
  // real one, so a vanished port is handled by the same code in both.
  SerialPort* port = nullptr;
  if (sim_ && !options_.real_motor_driver) {
    port = &sim_->serial();
  } else {
    if (SocketSerialPort::names_socket(config_.serial.path)) {
      raw_serial_ = std::make_unique<SocketSerialPort>(config_.serial.path);
    } else {
      raw_serial_ = std::make_unique<LibSerialPort>(config_.serial);
    }
    port = raw_serial_.get();
    if (sim_) log_->info("motor driver: the real one on {} (simulated sonars)", config_.serial.path);
  }
  Clock* clock = clock_.get();
  serial_ = std::make_unique<ReconnectingSerialPort>(
      *port, [clock] { return clock->now_ms(); }, ReconnectingSerialPort::Backoff{});
  SerialPort* serial = serial_.get();
  if (auto r = serial->open(); !r.ok()) log_->error("{}", r.message);
  sonars_ = std::make_unique<Srf02Array>(*bus, config_.sonars, report);
  int answering = 0;
  for (const auto& p : sonars_->probe()) {
    if (p.answered) {
      ++answering;
      log_->info("sonar {} at 0x{:02x}: revision {}", p.position, p.address, p.revision);
    } else {
      log_->warn("sonar {} at 0x{:02x}: no answer on {}", p.position, p.address, bus->name());
    }
  }
  log_->info("{} of 8 sonars answer on {}", answering, bus->name());
  tracks_ = std::make_unique<Sabertooth>(*serial, config_.sabertooth, report);
  // A failure is reported by the driver itself, once.
  (void)tracks_->start();
  tracks_->stop();
  motors_ = std::make_unique<SabertoothMotorDriver>(*tracks_);
  step_ = std::make_unique<ControlStep>(*sonars_, *motors_, *clock_, config_.planner, options_.seed * 2654435761ULL);
  return true;
}

void Daemon::apply_faults() {
  std::unique_lock<std::mutex> lock(faults_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || pending_faults_.empty()) return;
  int stall_ms = 0;
  for (const FaultSpec& f : pending_faults_) {
    switch (f.device) {
      case FaultDevice::sonar: {
        sim::Srf02Chip* chip = sim_->i2c().chip(config_.sonars.addresses[static_cast<std::size_t>(f.position)]);
        if (chip == nullptr) break;
        chip->present = f.kind != FaultKind::unplugged;
        chip->nack = f.kind == FaultKind::nack;
        chip->no_echo = f.kind == FaultKind::no_echo;
        chip->stuck_cm.reset();
        if (f.kind == FaultKind::stuck) chip->stuck_cm = static_cast<std::uint16_t>(f.value);
        sonar_faults_[static_cast<std::size_t>(f.position)] = f.kind;
        break;
      }
      case FaultDevice::bus:
        sim_->i2c().set_stuck(f.kind == FaultKind::stuck);
        bus_fault_ = f.kind;
        break;
      case FaultDevice::motor_driver:
        sim_->serial().set_unplugged(f.kind == FaultKind::unplugged);
        motor_driver_fault_ = f.kind;
        break;
      case FaultDevice::loop: stall_ms += f.value; break;
      case FaultDevice::trainer:
        crash_trainer_ = true;
        train_cv_.notify_one();
        break;
    }
  }
  pending_faults_.clear();
  lock.unlock();
  // As a driver call that hangs would: the step starts late, on the wall clock.
  if (stall_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(stall_ms));
}

void Daemon::publish_devices() {
  std::unique_lock<std::mutex> lock(devices_mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;
  DeviceSnapshot& d = devices_;
  for (int i = 0; i < kSensorCount; ++i) {
    auto& sonar = d.sonars[static_cast<std::size_t>(i)];
    sonar = sonars_->reading(i);
    // The step's verdict: it also knows a reading stuck while driving.
    sonar.status = step_->last().record.frame.status[static_cast<std::size_t>(i)];
  }
  d.bus_down = sonars_->bus_down();
  d.bus_reopens = sonars_->bus_reopens();
  d.motor_driver_open = serial_->is_open();
  d.motor_driver_connection = serial_->connection();
  d.motor_driver_reconnects = serial_->reconnect_attempts();
  d.motor_driver_write_errors = tracks_->write_errors();
  if (sim_) {
    const sim::Pose& p = sim_->robot().pose();
    d.x_m = p.x;
    d.y_m = p.y;
    d.heading_rad = p.heading;
    d.sim_motor1 = sim_->serial().motor1();
    d.sim_motor2 = sim_->serial().motor2();
    d.sim_timed_out = sim_->serial().timed_out();
    d.sim_collisions = sim_->robot().collisions();
  }
}

}  // namespace corvid
