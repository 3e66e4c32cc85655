// The simulated robot: a world, the tracked kinematics, the register-level
// SRF02 fakes and the packet-parsing Sabertooth, on a virtual clock paced
// against the wall clock. The same drivers run on it as on the robot, and
// faults are injected here, at a step boundary.
#include "robot_backend.hpp"

#include "corvid/sim/robot.hpp"
#include "corvid/sim/sim_settings.hpp"
#include "corvid/sim/world.hpp"

#include <chrono>
#include <thread>
#include <vector>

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
  // From now on the simulation's present is the wall clock's present.
  void restart_pacing() {
    if (scale_ > 0.0) wall_origin_ = wall_.now_ns() - static_cast<std::int64_t>(static_cast<double>(now_ns()) / scale_);
  }
  bool paced() const { return scale_ > 0.0; }
  std::int64_t wall_now_ns() const { return wall_.now_ns(); }

 private:
  Clock& sim_;
  double scale_;
  MonotonicClock wall_;
  std::int64_t wall_origin_;
};

// The world file's [sonar] and [tracks] give the room its own sonar and
// tracks (a glass wall, a weak track): the daemon's tests drive at them.
sim::SimConfig sim_config(const DaemonConfig& config, const sim::World& world) {
  sim::SimConfig sc;
  sim::apply_world_settings(world, sc);
  sc.addresses = config.sonars.addresses;
  sc.sabertooth_address = config.sabertooth.address;
  sc.left_motor = config.sabertooth.left_motor;
  return sc;
}

class SimulatedBackend final : public RobotBackend {
 public:
  SimulatedBackend(const DaemonConfig& config, sim::World world, SimulatedRobotOptions options, ReportSink loop_reports,
                   std::shared_ptr<spdlog::logger> log)
      : config_(config),
        options_(std::move(options)),
        log_(log),
        world_(std::move(world)),
        robot_(world_, sim_config(config, world_), options_.seed),
        clock_(robot_.clock(), options_.time_scale),
        real_port_(options_.real_motor_driver ? make_serial_port(config.serial) : nullptr),
        // The simulated port's link is supervised on the loop's thread
        // (before_step()), so its reports take the loop's queue too.
        devices_(robot_.i2c(), real_port_ ? *real_port_ : robot_.serial(), config, loop_reports,
                 real_port_ ? logger_sink(log) : loop_reports, log) {
    Rng rng(options_.seed);
    robot_.robot().set_pose(world_.starts.empty() ? robot_.robot().random_free_pose(rng)
                                                  : world_.starts.begin()->second);
    // A stuck simulated bus blocks each transfer as an adapter that honours
    // devices.i2c.timeout_ms would, or (--omap-i2c) as the Overo's does: a
    // fixed second. On the paced clock, so that it takes wall time too
    // (systemd's watchdog).
    robot_.i2c().set_adapter_timeout(&clock_, config.i2c_timeout_ms);
    if (options_.omap_i2c) robot_.i2c().set_fixed_adapter_block(&clock_);
    log_->info("simulated robot in world '{}' ({}), time scale {}", world_.name, options_.world_path,
               clock_.paced() ? std::to_string(options_.time_scale) : std::string("max"));
    if (const std::string parts = sim::describe_settings(sim_config(config, world_)); !parts.empty()) {
      log_->info("the room's own sonar and tracks (the world file): {}", parts);
    }
    if (real_port_) log_->info("motor driver: the real one on {} (simulated sonars)", config.serial.path);
    pending_.reserve(kMaxPending);
    devices_.start(clock_.now_ms());
  }

  Clock& clock() override { return clock_; }
  SonarArray& sonars() override { return devices_.sonars; }
  MotorDriver& motors() override { return devices_.link; }

  // Made before the daemon opened its socket, started its threads and
  // loaded its model: tens of milliseconds on a loaded machine, which at
  // time scale 20 made the first steps late (a 15 ms period).
  void loop_starting() override { clock_.restart_pacing(); }

  void before_step() override {
    apply_faults();
    // The simulated Sabertooth lives on the loop's virtual clock, so its
    // link is brought back here, between steps; a real port has the
    // supervisor thread.
    if (!real_port_) devices_.link.supervise(clock_.now_ms());
    // Simulated time is free: at full speed the loop waits for the writer
    // rather than outrun it (on the robot the loop never waits).
    while (!clock_.paced() && options_.writer_behind && options_.writer_behind()) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }

  void after_step(const StepResult& last) override {
    devices_.publish(last);
    last_step_ = last.step;
    if (last.halted && bus_stuck_ && bus_first_halted_.load(std::memory_order_relaxed) == 0) {
      bus_first_halted_.store(last.step, std::memory_order_relaxed);
    }
    std::unique_lock<std::mutex> lock(sim_mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;
    const sim::Pose& p = robot_.robot().pose();
    sim_state_.pose = p;
    sim_state_.motor1 = robot_.serial().motor1();
    sim_state_.motor2 = robot_.serial().motor2();
    sim_state_.timed_out = robot_.serial().timed_out();
    sim_state_.collisions = robot_.robot().collisions();
  }

  std::optional<std::int64_t> lateness_ns(std::int64_t deadline_ns) const override {
    // Lateness is measured against the wall clock the simulation is paced to.
    if (!clock_.paced()) return std::nullopt;
    return clock_.wall_now_ns() - clock_.wall_for(deadline_ns);
  }

  void supervise(const std::atomic<bool>& stopping) override {
    if (real_port_) devices_.link.run_supervisor(stopping);
  }
  void wake_supervisor() override { devices_.link.wake(); }

  nlohmann::json devices_json() override {
    nlohmann::json j = devices_.json();
    SimState s;
    Faults f;
    {
      std::lock_guard<std::mutex> lock(sim_mutex_);
      s = sim_state_;
    }
    {
      std::lock_guard<std::mutex> lock(faults_mutex_);
      f = faults_;
    }
    for (int i = 0; i < kSensorCount; ++i) j["sonars"][i]["fault"] = to_string(f.sonars[static_cast<std::size_t>(i)]);
    j["bus"]["fault"] = to_string(f.bus);
    // Which step the bus fault came after, and the first step it halted.
    j["bus"]["fault_after_step"] = bus_after_step_.load(std::memory_order_relaxed);
    j["bus"]["first_halted_step"] = bus_first_halted_.load(std::memory_order_relaxed);
    j["motor_driver"]["fault"] = to_string(f.motor_driver);
    j["simulated_robot"] = {{"pose", {s.pose.x, s.pose.y, s.pose.heading}},
                            {"motor_outputs", {s.motor1, s.motor2}},
                            {"serial_timed_out", s.timed_out},
                            {"collisions", s.collisions}};
    return j;
  }

  std::string inject(const FaultSpec& fault) override {
    if (real_port_) return "faults can only be injected into a fully simulated robot (corvidd --sim)";
    std::lock_guard<std::mutex> lock(faults_mutex_);
    if (pending_.size() >= kMaxPending) return "too many faults pending";
    pending_.push_back(fault);
    log_->warn("injecting fault: {} {}{}", to_string(fault.device), to_string(fault.kind),
               fault.device == FaultDevice::sonar ? " at position " + std::to_string(fault.position) : "");
    return {};
  }

  const char* description() const override { return " (simulated robot)"; }

  void log_shutdown() override {
    const sim::SimSabertooth& s = robot_.serial();
    if (s.packet_count() == 0) return;
    const auto& p = s.last_packet();
    log_->info("simulated Sabertooth: last packet address {} command {} data {}; motors {:.2f} {:.2f}", p.address,
               p.command, p.data, s.motor1(), s.motor2());
  }

 private:
  static constexpr std::size_t kMaxPending = 64;
  struct SimState {
    sim::Pose pose;
    float motor1 = 0.0F, motor2 = 0.0F;
    bool timed_out = false;
    std::uint64_t collisions = 0;
  };
  struct Faults {
    std::array<FaultKind, kSensorCount> sonars{};
    FaultKind bus = FaultKind::none;
    FaultKind motor_driver = FaultKind::none;
  };

  // The loop's thread. A request arriving while the loop holds the lock
  // waits for the next step; the loop never waits for the socket.
  void apply_faults() {
    std::unique_lock<std::mutex> lock(faults_mutex_, std::try_to_lock);
    if (!lock.owns_lock() || pending_.empty()) return;
    int stall_ms = 0;
    for (const FaultSpec& f : pending_) {
      switch (f.device) {
        case FaultDevice::sonar: {
          sim::Srf02Chip* chip = robot_.i2c().chip(config_.sonars.addresses[static_cast<std::size_t>(f.position)]);
          if (chip == nullptr) break;
          chip->present = f.kind != FaultKind::unplugged;
          chip->nack = f.kind == FaultKind::nack;
          chip->no_echo = f.kind == FaultKind::no_echo;
          chip->stuck_cm.reset();
          if (f.kind == FaultKind::stuck) chip->stuck_cm = static_cast<std::uint16_t>(f.value);
          faults_.sonars[static_cast<std::size_t>(f.position)] = f.kind;
          break;
        }
        case FaultDevice::bus:
          robot_.i2c().set_stuck(f.kind == FaultKind::stuck);
          faults_.bus = f.kind;
          bus_stuck_ = f.kind == FaultKind::stuck;
          bus_after_step_.store(last_step_, std::memory_order_relaxed);
          bus_first_halted_.store(0, std::memory_order_relaxed);
          break;
        case FaultDevice::motor_driver:
          robot_.serial().set_unplugged(f.kind == FaultKind::unplugged);
          robot_.robot().set_stalled(f.kind == FaultKind::stall);
          faults_.motor_driver = f.kind;
          break;
        case FaultDevice::loop: stall_ms += f.value; break;
        case FaultDevice::trainer:
          if (f.kind == FaultKind::crash && options_.crash_trainer) options_.crash_trainer();
          if (f.kind == FaultKind::stall && options_.stall_trainer_gate) options_.stall_trainer_gate(f.value);
          break;
        case FaultDevice::socket: break;  // the daemon's own thread: Daemon::handle
      }
    }
    pending_.clear();
    lock.unlock();
    // As a driver call that hangs would: the step starts late, on the wall clock.
    if (stall_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(stall_ms));
  }

  DaemonConfig config_;
  SimulatedRobotOptions options_;
  std::shared_ptr<spdlog::logger> log_;
  sim::World world_;
  sim::SimulatedCorvid robot_;
  PacedClock clock_;
  std::unique_ptr<SerialPort> real_port_;
  DeviceStack devices_;
  std::mutex sim_mutex_;
  SimState sim_state_;
  std::mutex faults_mutex_;
  std::vector<FaultSpec> pending_;
  Faults faults_;
  std::uint64_t last_step_ = 0;  // the loop's
  bool bus_stuck_ = false;       // the loop's
  std::atomic<std::uint64_t> bus_after_step_{0};
  std::atomic<std::uint64_t> bus_first_halted_{0};
};

}  // namespace

std::unique_ptr<RobotBackend> make_simulated_backend(const DaemonConfig& config, SimulatedRobotOptions options,
                                                     ReportSink loop_reports, std::shared_ptr<spdlog::logger> log) {
  auto world = sim::load_world(options.world_path);
  if (!world) {
    log->critical("{}", world.error());
    return nullptr;
  }
  return std::make_unique<SimulatedBackend>(config, std::move(*world), std::move(options), std::move(loop_reports),
                                            std::move(log));
}

}  // namespace corvid
