#include "daemon.hpp"

#include "corvid/dataset.hpp"
#include "corvid/file_io.hpp"
#include "corvid/metrics.hpp"
#include "corvid/sim/robot.hpp"
#include "corvid/sim/world.hpp"
#include "corvid/trainer.hpp"

#include <systemd/sd-daemon.h>
#include <nlohmann/json.hpp>

#include <grp.h>
#include <malloc.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace corvid {

std::atomic<int> g_stop_signal{0};
std::atomic<bool> g_reload_signal{false};

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr std::size_t kThreadStackBytes = 512 * 1024;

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

std::string log_directory(const DaemonConfig& c) {
  return c.state_directory + "/experience";
}

json distances_json(const Distances& d) {
  json a = json::array();
  for (int i = 0; i < kSensorCount; ++i) a.push_back(std::round(static_cast<double>(d(i)) * 1000.0) / 1000.0);
  return a;
}

json step_json(const StepResult& r, std::uint64_t step) {
  json status = json::array();
  for (SensorStatus s : r.record.frame.status) status.push_back(to_string(s));
  return json{{"event", "step"},
              {"step", step},
              {"timestamp_ms", r.record.frame.timestamp_ms},
              {"mode", to_string(r.record.mode)},
              {"goal", to_string(r.record.goal)},
              {"action", to_string(r.record.action)},
              {"explored", r.record.explored},
              {"halted", r.halted},
              {"motors", {r.plan.motors.forward, r.plan.motors.turn}},
              {"distances_m", distances_json(r.record.frame.distances_m)},
              {"status", status},
              {"predicted_next_m", distances_json(r.plan.predicted_next_m)},
              {"predicted_reward", r.plan.predicted_reward},
              {"reward", r.reward}};
}

}  // namespace

GateDecision verify_candidate(const ForwardModel& candidate, const ForwardModel* current, const Dataset& newest) {
  GateDecision d;
  if (!candidate.finite()) {
    d.reason = "non-finite weights";
    return d;
  }
  d.candidate_accuracy = evaluate_model(candidate, newest).direction_accuracy;
  d.current_accuracy = current != nullptr ? evaluate_model(*current, newest).direction_accuracy : 0.0;
  if (!std::isfinite(d.candidate_accuracy) || !(d.candidate_accuracy > d.current_accuracy)) {
    d.reason = "direction accuracy " + std::to_string(d.candidate_accuracy) +
               " on the newest pairs does not beat the current model's " + std::to_string(d.current_accuracy);
    return d;
  }
  d.accept = true;
  return d;
}

Daemon::Daemon(DaemonConfig config, DaemonOptions options, std::shared_ptr<spdlog::logger> log)
    : config_(std::move(config)), options_(std::move(options)), log_(std::move(log)), models_(config_.state_directory) {
  mode_ = static_cast<int>(config_.mode);
  goal_ = static_cast<int>(config_.goal);
  epsilon_ = config_.epsilon;
  curriculum_goal_ = static_cast<int>(config_.goal);
}

Daemon::~Daemon() {
  if (listen_fd_ >= 0) {
    ::close(listen_fd_);
    ::unlink(config_.socket.c_str());
  }
}

void Daemon::notify(const std::string& message) {
  sd_notify(0, message.c_str());
}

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
    log_->info("simulated robot in world '{}' ({}), time scale {}", world_->name, options_.sim_world,
               options_.time_scale > 0.0 ? std::to_string(options_.time_scale) : std::string("max"));
  } else {
    clock_ = std::make_unique<MonotonicClock>();
    jitter_of_ = [clock = clock_.get()](std::int64_t expected) { return clock->now_ns() - expected; };
    auto linux_bus = std::make_unique<LinuxI2cBus>(config_.i2c_bus);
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

StepCommand Daemon::command_for_step() {
  StepCommand c;
  c.mode = static_cast<ControlMode>(mode_.load(std::memory_order_relaxed));
  c.goal = static_cast<Goal>(goal_.load(std::memory_order_relaxed));
  c.epsilon = epsilon_.load(std::memory_order_relaxed);
  if (c.mode == ControlMode::curriculum) {
    // The thesis's schedule: babble first, then half random actions and a
    // goal redrawn every goal_every_steps.
    const std::uint64_t n = steps_.load(std::memory_order_relaxed);
    if (n < static_cast<std::uint64_t>(config_.curriculum.explore_steps)) {
      c.mode = ControlMode::explore;
    } else {
      c.epsilon = config_.curriculum.epsilon;
      const std::uint64_t since = n - static_cast<std::uint64_t>(config_.curriculum.explore_steps);
      if (since % static_cast<std::uint64_t>(config_.curriculum.goal_every_steps) == 0) {
        // A fixed pseudo-random sequence: no RNG shared with other threads.
        curriculum_goal_ = static_cast<int>(
            (since / static_cast<std::uint64_t>(config_.curriculum.goal_every_steps) * 2654435761ULL >> 7U) %
            kGoalCount);
      }
      c.goal = static_cast<Goal>(curriculum_goal_.load(std::memory_order_relaxed));
    }
  }
  return c;
}

void Daemon::loop() {
  const std::int64_t period = static_cast<std::int64_t>(config_.period_ms) * 1'000'000;
  std::int64_t deadline = clock_->now_ns() + period;
  // systemd's watchdog runs on the wall clock, whatever the simulation's
  // time scale; feeding it at half the interval (sd_watchdog_enabled(3))
  // and only from here means a hung step starves it.
  const MonotonicClock wall;
  const std::int64_t watchdog_ns = static_cast<std::int64_t>(watchdog_usec_) * 1000 / 2;
  std::int64_t last_watchdog = wall.now_ns();
  class QueueRecorder final : public StepRecorder {
   public:
    explicit QueueRecorder(SpscQueue<StepResult, 256>& q) : q_(q) {}
    void record(const StepResult& r) override { q_.push(r); }

   private:
    SpscQueue<StepResult, 256>& q_;
  } recorder(queue_);

  while (g_stop_signal.load(std::memory_order_relaxed) == 0 && !stopping_.load(std::memory_order_relaxed)) {
    if (sim_) {
      apply_faults();
      // Simulated time is free: at full speed the loop waits for the writer
      // rather than outrun it. Never on the robot, whose loop never waits.
      while (options_.time_scale == 0.0 && queue_.size() > 192 && g_stop_signal.load() == 0) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    }
    const std::int64_t start = clock_->now_ns();
    if (jitter_of_) jitter_.record(jitter_of_(deadline - period));
    const StepResult& r = step_->run(models_.loop_acquire(), command_for_step(), &recorder);
    if (r.halted) halted_steps_.fetch_add(1, std::memory_order_relaxed);
    const std::int64_t end = clock_->now_ns();
    duration_.record(end - start);
    const std::uint64_t n = steps_.fetch_add(1, std::memory_order_relaxed) + 1;
    publish_devices();
    if (watchdog_ns > 0 && wall.now_ns() - last_watchdog >= watchdog_ns) {
      sd_notify(0, "WATCHDOG=1");
      last_watchdog = wall.now_ns();
    }
    if (options_.max_steps > 0 && n >= options_.max_steps) break;
    if (end > deadline) {
      // Late: count it and start the next period from now, never a burst
      // of catch-up steps.
      overruns_.fetch_add(1, std::memory_order_relaxed);
      deadline = end + period;
    } else {
      clock_->sleep_until_ns(deadline);
      deadline += period;
    }
  }
}

void Daemon::open_experience_log() {
  auto writer = ExperienceLogWriter::open(log_directory(config_), log_options_);
  if (!writer) {
    if (!log_degraded_.exchange(true)) {
      // Control does not depend on the log: run, degraded, and say so.
      log_->error("experience log unavailable, frames will not be recorded until it is: {}", writer.error());
    }
    return;
  }
  log_writer_ = std::move(*writer);
  log_degraded_ = false;
  const LogRecovery& rec = log_writer_->recovery();
  log_->info("experience log {}: {} segments; {} records in the newest", log_directory(config_), rec.segments,
             rec.records);
  if (rec.dropped_tail_bytes > 0) {
    log_->warn("experience log: cut {} bytes of a torn record off the newest segment", rec.dropped_tail_bytes);
  }
  for (const auto& q : rec.quarantined) log_->warn("experience log: set aside {}", q);
}

void Daemon::log_reports() {
  reports_.drain([this](const ReportQueue::Item& item) {
    if (item.severity == Severity::error) {
      log_->error("{}", item.text);
    } else if (item.severity == Severity::warning) {
      log_->warn("{}", item.text);
    } else {
      log_->info("{}", item.text);
    }
  });
}

void Daemon::writer_thread() {
  StepResult r;
  auto last_sync = std::chrono::steady_clock::now();
  std::uint64_t lost_at_degrade = 0;
  auto last_open_attempt = std::chrono::steady_clock::now();
  while (true) {
    if (!log_writer_ && std::chrono::steady_clock::now() - last_open_attempt > std::chrono::seconds(5)) {
      // The state directory may come back (a remount, space freed).
      last_open_attempt = std::chrono::steady_clock::now();
      open_experience_log();
    }
    log_reports();
    bool any = false;
    while (queue_.pop(r)) {
      any = true;
      if (log_writer_) {
        if (auto s = log_writer_->append(r.record); !s) {
          const std::uint64_t lost = log_errors_.fetch_add(1) + 1;
          if (!log_degraded_.exchange(true)) {
            lost_at_degrade = lost - 1;
            log_->error("experience log degraded, frames are being lost: {}", s.error());
            notify("STATUS=running; experience log degraded: " + s.error());
          } else if (lost % 1000 == 0) {
            log_->error("experience log still degraded ({} frames lost so far): {}", lost, s.error());
          }
        } else {
          if (log_degraded_.exchange(false)) {
            log_->info("experience log recovered: appending again after {} lost frames",
                       log_errors_.load() - lost_at_degrade);
            notify("STATUS=running; experience log recovered");
          }
          logged_.fetch_add(1, std::memory_order_relaxed);
          if (frames_since_training_.fetch_add(1) + 1 >=
              static_cast<std::uint64_t>(config_.learning.train_every_frames)) {
            train_cv_.notify_one();
          }
        }
      } else {
        log_errors_.fetch_add(1, std::memory_order_relaxed);
      }
      {
        std::lock_guard<std::mutex> lock(latest_mutex_);
        latest_ = r;
      }
      latest_seq_.fetch_add(1, std::memory_order_release);
    }
    // At most 15 s of frames are only in the page cache when the power
    // goes; by the clock, not a frame count, so a simulation at full speed
    // does not sync hundreds of times a second.
    if (log_writer_ && std::chrono::steady_clock::now() - last_sync > std::chrono::seconds(15)) {
      log_writer_->sync();
      last_sync = std::chrono::steady_clock::now();
    }
    if (!any) {
      if (stopping_.load()) break;
      // 20 ms holds 1/15 of a real period; a simulation at full speed fills
      // the queue in a few milliseconds.
      std::this_thread::sleep_for(std::chrono::milliseconds(options_.time_scale > 0.0 ? 20 : 1));
    }
  }
  if (log_writer_) log_writer_->sync();
  log_reports();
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

void Daemon::trainer_thread() {
  // The robot's learning happens when nothing else wants the CPU.
  sched_param idle{};
  if (pthread_setschedparam(pthread_self(), SCHED_IDLE, &idle) != 0) ::setpriority(PRIO_PROCESS, 0, 19);
  while (true) {
    {
      std::unique_lock<std::mutex> lock(train_mutex_);
      train_cv_.wait_for(lock, std::chrono::seconds(1), [&] {
        return stopping_.load() || train_requested_ || crash_trainer_.load() ||
               frames_since_training_.load() >= static_cast<std::uint64_t>(config_.learning.train_every_frames);
      });
      if (stopping_.load()) return;
      if (crash_trainer_.load()) throw std::runtime_error("injected fault: trainer crash");
      if (!train_requested_ &&
          frames_since_training_.load() < static_cast<std::uint64_t>(config_.learning.train_every_frames)) {
        continue;
      }
      train_requested_ = false;
    }
    frames_since_training_ = 0;
    training_ = true;
    auto set_status = [&](const std::string& s) {
      std::lock_guard<std::mutex> lock(train_status_mutex_);
      train_status_ = s;
    };
    set_status("loading the experience log");
    auto loaded =
        load_dataset(log_directory(config_), FilterParams{}, static_cast<std::uint64_t>(config_.learning.max_frames));
    if (!loaded) {
      log_->error("training: {}", loaded.error());
      set_status("failed: " + loaded.error());
      training_ = false;
      continue;
    }
    const Eigen::Index n = loaded->data.size();
    const Eigen::Index verify = config_.learning.verify_pairs;
    if (n < config_.learning.min_pairs + verify) {
      const std::string why = "not enough usable pairs yet (" + std::to_string(n) + ", need " +
                              std::to_string(config_.learning.min_pairs + verify) + ")";
      log_->info("training postponed: {}", why);
      set_status("waiting: " + why);
      training_ = false;
      continue;
    }
    // The newest pairs verify; the candidate never sees them.
    const Dataset train = loaded->data.head(n - verify);
    std::vector<Eigen::Index> newest(static_cast<std::size_t>(verify));
    for (Eigen::Index i = 0; i < verify; ++i) newest[static_cast<std::size_t>(i)] = n - verify + i;
    const Dataset check = loaded->data.subset(newest);
    SelectionParams s;
    s.hidden_sizes = config_.learning.hidden_sizes;
    s.restarts = config_.learning.restarts;
    s.train.max_iterations = config_.learning.max_iterations;
    s.seed = options_.seed + models_accepted_ + models_rejected_;
    TrainControl control;
    control.cancel = &cancel_training_;
    control.progress = [&](const TrainProgress& p) {
      set_status("training run " + std::to_string(p.run + 1) + "/" + std::to_string(p.runs) + " (hidden " +
                 std::to_string(p.hidden) + ", iteration " + std::to_string(p.iteration) + ")");
    };
    log_->info("training on {} pairs ({} held out for verification)", train.size(), verify);
    auto selected = select_model(train, s, control);
    if (!selected || selected->cancelled) {
      set_status(selected ? "cancelled" : "failed: " + selected.error());
      training_ = false;
      continue;
    }
    const ModelStore::Entry in_force = models_.current();
    const GateDecision gate = verify_candidate(selected->model, in_force.model.get(), check);
    const double candidate_accuracy = gate.candidate_accuracy;
    const double current_accuracy = gate.current_accuracy;
    if (!gate.accept) {
      ++models_rejected_;
      log_->warn("candidate model rejected: {}", gate.reason);
      set_status("rejected a candidate: " + gate.reason);
      training_ = false;
      continue;
    }
    ModelMetadata meta;
    meta.sample_count = static_cast<std::uint64_t>(train.size());
    meta.validation_direction_accuracy = static_cast<float>(candidate_accuracy);
    meta.created_unix_s = static_cast<std::int64_t>(std::time(nullptr));
    if (auto saved = models_.save_and_publish({std::make_shared<ForwardModel>(selected->model), meta, {}}); !saved) {
      log_->error("{}", saved.error());
    }
    ++models_accepted_;
    log_->info("new model in use: hidden {}, direction accuracy {:.1f} % vs {:.1f} % for the previous one",
               selected->model.hidden(), 100.0 * candidate_accuracy, 100.0 * current_accuracy);
    set_status("idle; last candidate accepted");
    training_ = false;
  }
}

std::string Daemon::model_json() {
  const ModelStore::Entry m = models_.current();
  return json{{"ok", true},
              {"hidden", m.model->hidden()},
              {"origin", m.origin},
              {"sample_count", m.metadata.sample_count},
              {"validation_direction_accuracy", m.metadata.validation_direction_accuracy},
              {"created_unix_s", m.metadata.created_unix_s},
              {"accepted", models_accepted_.load()},
              {"rejected", models_rejected_.load()}}
      .dump();
}

json Daemon::devices_json() {
  DeviceSnapshot d;
  {
    std::lock_guard<std::mutex> lock(devices_mutex_);
    d = devices_;
  }
  std::array<FaultKind, kSensorCount> sonar_faults{};
  FaultKind bus_fault = FaultKind::none, motor_driver_fault = FaultKind::none;
  {
    std::lock_guard<std::mutex> lock(faults_mutex_);
    sonar_faults = sonar_faults_;
    bus_fault = bus_fault_;
    motor_driver_fault = motor_driver_fault_;
  }
  json sonars = json::array();
  for (int i = 0; i < kSensorCount; ++i) {
    const SonarReading& s = d.sonars[static_cast<std::size_t>(i)];
    json one{{"position", i},
             {"address", config_.sonars.addresses[static_cast<std::size_t>(i)]},
             {"status", to_string(s.status)},
             {"distance_m", std::round(static_cast<double>(s.distance_m) * 1000.0) / 1000.0},
             {"consecutive_failures", s.consecutive_failures},
             {"readings", s.readings},
             {"errors", s.errors}};
    if (sim_) one["fault"] = to_string(sonar_faults[static_cast<std::size_t>(i)]);
    sonars.push_back(one);
  }
  json j{{"sonars", sonars},
         {"bus", {{"name", config_.i2c_bus}, {"down", d.bus_down}, {"reopens", d.bus_reopens}}},
         {"motor_driver",
          {{"port", serial_ ? serial_->name() : config_.serial.path},
           {"open", d.motor_driver_open},
           {"connection", d.motor_driver_connection},
           {"reconnect_attempts", d.motor_driver_reconnects},
           {"write_errors", d.motor_driver_write_errors}}}};
  if (sim_) {
    j["bus"]["fault"] = to_string(bus_fault);
    j["motor_driver"]["fault"] = to_string(motor_driver_fault);
    j["simulated_robot"] = {{"pose", {d.x_m, d.y_m, d.heading_rad}},
                            {"motor_outputs", {d.sim_motor1, d.sim_motor2}},
                            {"serial_timed_out", d.sim_timed_out},
                            {"collisions", d.sim_collisions}};
  }
  return j;
}

std::string Daemon::status_json() {
  json j;
  j["ok"] = true;
  j["mode"] = to_string(static_cast<ControlMode>(mode_.load()));
  j["goal"] = to_string(static_cast<Goal>(goal_.load()));
  j["epsilon"] = epsilon_.load();
  j["steps"] = steps_.load();
  j["halted_steps"] = halted_steps_.load();
  j["simulated"] = !options_.sim_world.empty();
  j["loop"] = {
      {"period_ms", config_.period_ms},
      {"overruns", overruns_.load()},
      {"jitter_us", {{"p50", jitter_.quantile_us(0.5)}, {"p99", jitter_.quantile_us(0.99)}, {"max", jitter_.max_us()}}},
      {"duration_us",
       {{"p50", duration_.quantile_us(0.5)}, {"p99", duration_.quantile_us(0.99)}, {"max", duration_.max_us()}}},
      {"realtime", realtime_note_},
      {"reports_dropped", reports_.dropped()}};
  j["experience_log"] = {{"frames", logged_.load()},
                         {"errors", log_errors_.load()},
                         {"degraded", log_degraded_.load()},
                         {"queue_dropped", queue_.dropped()}};
  j["devices"] = devices_json();
  {
    std::lock_guard<std::mutex> lock(train_status_mutex_);
    j["training"] = {{"active", training_.load()},
                     {"state", train_status_},
                     {"accepted", models_accepted_.load()},
                     {"rejected", models_rejected_.load()}};
  }
  const ModelStore::Entry m = models_.current();
  j["model"] = {{"hidden", m.model->hidden()}, {"origin", m.origin}};
  if (latest_seq_.load() > 0) {
    std::lock_guard<std::mutex> lock(latest_mutex_);
    j["last_step"] = step_json(latest_, steps_.load());
  }
  return j.dump();
}

std::string Daemon::handle(const Request& r, bool& subscribe) {
  const json ok{{"ok", true}};
  switch (r.kind) {
    case RequestKind::status: return status_json();
    case RequestKind::set_goal:
      goal_ = static_cast<int>(r.goal);
      log_->info("goal set to {}", to_string(r.goal));
      return ok.dump();
    case RequestKind::set_mode:
      mode_ = static_cast<int>(r.mode);
      log_->info("mode set to {}", to_string(r.mode));
      return ok.dump();
    case RequestKind::set_epsilon: epsilon_ = r.epsilon; return ok.dump();
    case RequestKind::pause: mode_ = static_cast<int>(ControlMode::paused); return ok.dump();
    case RequestKind::resume:
      if (mode_ == static_cast<int>(ControlMode::paused))
        mode_ = static_cast<int>(config_.mode == ControlMode::paused ? ControlMode::goal : config_.mode);
      return ok.dump();
    case RequestKind::train_now: {
      std::lock_guard<std::mutex> lock(train_mutex_);
      train_requested_ = true;
      train_cv_.notify_one();
      return ok.dump();
    }
    case RequestKind::model_info: return model_json();
    case RequestKind::model_rollback: {
      if (auto s = models_.rollback(); !s) return error_reply(s.error());
      log_->info("rolled back to the previous model");
      return ok.dump();
    }
    case RequestKind::subscribe: subscribe = true; return ok.dump();
    case RequestKind::fault: {
      if (!sim_ || options_.real_motor_driver) {
        return error_reply("faults can only be injected into a fully simulated robot (corvidd --sim)");
      }
      std::lock_guard<std::mutex> lock(faults_mutex_);
      if (pending_faults_.size() >= 64) return error_reply("too many faults pending");
      pending_faults_.push_back(r.fault);
      log_->warn("injecting fault: {} {}{}", to_string(r.fault.device), to_string(r.fault.kind),
                 r.fault.device == FaultDevice::sonar ? " at position " + std::to_string(r.fault.position) : "");
      return ok.dump();
    }
  }
  return error_reply("unhandled request");
}

void Daemon::reload() {
  auto next = load_config(config_.source);
  if (!next) {
    log_->error("reload refused, running configuration kept: {}", next.error());
    return;
  }
  const auto keys = restart_required(config_, *next);
  if (!keys.empty()) {
    std::string list;
    for (const auto& k : keys) list += (list.empty() ? "" : ", ") + k;
    log_->error("reload refused, running configuration kept: changing {} needs a restart", list);
    return;
  }
  mode_ = static_cast<int>(next->mode);
  goal_ = static_cast<int>(next->goal);
  epsilon_ = next->epsilon;
  log_->set_level(spdlog::level::from_str(next->log_level));
  config_.learning.train_every_frames = next->learning.train_every_frames;
  config_.mode = next->mode;
  config_.goal = next->goal;
  config_.epsilon = next->epsilon;
  config_.log_level = next->log_level;
  log_->info("configuration reloaded from {}", config_.source);
}

void Daemon::socket_thread() {
  struct Client {
    int fd;
    std::string in;
    std::string out;  // whole lines not yet taken by the client
    bool subscribed = false;
    bool closing = false;  // sends what it has of a line, then is closed
    std::chrono::steady_clock::time_point closing_since{};
  };
  std::vector<Client> clients;
  constexpr std::size_t kMaxClients = 32;
  // A subscriber more than this behind is dropped: 64 KiB is some 100 step
  // lines, half a minute at the real period.
  constexpr std::size_t kMaxBacklogBytes = 64 * 1024;
  // What a closing client has left of a line; after this it is cut off.
  constexpr auto kClosingGrace = std::chrono::seconds(2);
  std::uint64_t sent_seq = latest_seq_.load();
  auto close_client = [](Client& c) {
    ::close(c.fd);
    c.fd = -1;
  };
  auto flush = [&](Client& c) {
    while (!c.out.empty()) {
      const ssize_t n = ::send(c.fd, c.out.data(), c.out.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n < 0) {
        if (errno != EAGAIN && errno != EWOULDBLOCK) close_client(c);
        return;
      }
      c.out.erase(0, static_cast<std::size_t>(n));
    }
    if (c.closing) close_client(c);
  };
  // Only whole lines are queued; a client that cannot keep up gets the rest
  // of the line it is in the middle of, then is closed.
  auto send_line = [&](Client& c, const std::string& line) {
    if (c.closing) return;
    if (c.out.size() + line.size() + 1 > kMaxBacklogBytes) {
      c.out.resize(c.out.find('\n') + 1);
      c.closing = true;
      c.closing_since = std::chrono::steady_clock::now();
    } else {
      c.out += line;
      c.out += '\n';
    }
    flush(c);
  };
  while (!stopping_.load()) {
    if (g_reload_signal.exchange(false)) reload();
    std::vector<pollfd> fds;
    fds.push_back({listen_fd_, POLLIN, 0});
    for (const auto& c : clients) {
      fds.push_back({c.fd, static_cast<short>(POLLIN | (c.out.empty() ? 0 : POLLOUT)), 0});
    }
    ::poll(fds.data(), fds.size(), 50);
    if ((fds[0].revents & POLLIN) != 0) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd >= 0) {
        if (clients.size() >= kMaxClients) {
          const std::string busy = error_reply("too many clients") + "\n";
          ::send(fd, busy.data(), busy.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
          ::close(fd);
        } else {
          clients.push_back({fd, {}, {}, false, false, {}});
        }
      }
    }
    const auto now = std::chrono::steady_clock::now();
    for (std::size_t i = 1; i < fds.size(); ++i) {
      Client& c = clients[i - 1];
      if (c.fd >= 0 && (fds[i].revents & POLLOUT) != 0) flush(c);
      if (c.fd >= 0 && c.closing && now - c.closing_since > kClosingGrace) close_client(c);
      if (c.fd < 0 || (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      char buffer[1024];
      const ssize_t n = ::recv(c.fd, buffer, sizeof buffer, MSG_DONTWAIT);
      if (n <= 0) {
        if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK)) close_client(c);
        continue;
      }
      c.in.append(buffer, static_cast<std::size_t>(n));
      std::size_t newline;
      while (c.fd >= 0 && !c.closing && (newline = c.in.find('\n')) != std::string::npos) {
        const std::string line = c.in.substr(0, newline);
        c.in.erase(0, newline + 1);
        auto request = parse_request(line);
        bool subscribe = false;
        const std::string reply = request ? handle(*request, subscribe) : error_reply(request.error());
        if (subscribe) c.subscribed = true;
        send_line(c, reply);
      }
      if (c.fd >= 0 && !c.closing && c.in.size() > kMaxRequestBytes) {
        // An endless line: answer once and hang up, memory stays bounded.
        send_line(c, error_reply("request longer than " + std::to_string(kMaxRequestBytes) + " bytes"));
        if (c.fd >= 0 && !c.closing) {
          c.closing = true;
          c.closing_since = now;
          flush(c);
        }
      }
    }
    const std::uint64_t seq = latest_seq_.load(std::memory_order_acquire);
    if (seq != sent_seq) {
      sent_seq = seq;
      std::string line;
      for (auto& c : clients) {
        if (c.fd < 0 || !c.subscribed) continue;
        if (line.empty()) {
          std::lock_guard<std::mutex> lock(latest_mutex_);
          line = step_json(latest_, steps_.load()).dump();
        }
        send_line(c, line);
      }
    }
    clients.erase(std::remove_if(clients.begin(), clients.end(), [](const Client& c) { return c.fd < 0; }),
                  clients.end());
  }
  for (auto& c : clients) ::close(c.fd);
}

int Daemon::run() {
  std::error_code ec;
  fs::create_directories(config_.state_directory, ec);
  if (ec) {
    log_->critical("cannot create state directory {}: {}", config_.state_directory, ec.message());
    return 1;
  }
  log_options_.max_total_bytes = static_cast<std::uint64_t>(config_.log_cap_mib) << 20U;
  open_experience_log();
  models_.load_initial(options_.seed, *log_);
  if (!start_devices()) return 1;

  // The control socket.
  fs::create_directories(fs::path(config_.socket).parent_path(), ec);
  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (config_.socket.size() >= sizeof addr.sun_path) {
    log_->critical("control socket path too long: {}", config_.socket);
    return 1;
  }
  std::strncpy(addr.sun_path, config_.socket.c_str(), sizeof addr.sun_path - 1);
  ::unlink(config_.socket.c_str());
  if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(listen_fd_, 8) != 0) {
    log_->critical("cannot listen on {}: {}", config_.socket, std::strerror(errno));
    return 1;
  }
  ::chmod(config_.socket.c_str(), 0660);
  if (!config_.socket_group.empty()) {
    if (const group* g = ::getgrnam(config_.socket_group.c_str()); g != nullptr) {
      if (::chown(config_.socket.c_str(), static_cast<uid_t>(-1), g->gr_gid) != 0) {
        log_->warn("cannot give {} to group {}: {}", config_.socket, config_.socket_group, std::strerror(errno));
      }
    } else {
      log_->warn("socket group '{}' does not exist; {} keeps its default group", config_.socket_group, config_.socket);
    }
  }

  // With memory locked, every thread's whole stack and every malloc arena
  // is resident: glibc's defaults (8 MiB stacks, an arena per thread) would
  // pin ~100 MiB of a 256 MiB board. None of our threads recurses or keeps
  // big arrays on its stack, and only the loop (which never allocates) is
  // time-critical, so small stacks and one arena cost nothing.
  pthread_attr_t attributes;
  pthread_attr_init(&attributes);
  pthread_attr_setstacksize(&attributes, kThreadStackBytes);
  pthread_setattr_default_np(&attributes);
  pthread_attr_destroy(&attributes);
  mallopt(M_ARENA_MAX, 1);

  writer_ = guarded("log writer", [this] { writer_thread(); });
  trainer_ = guarded("training", [this] { trainer_thread(); });
  socket_ = guarded("control socket", [this] { socket_thread(); });

  // Real-time: lock memory and ask for SCHED_FIFO, once, and run anyway.
  std::string notes;
  if (config_.lock_memory && ::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    notes += std::string("mlockall refused (") + std::strerror(errno) + "); ";
  }
  if (config_.priority > 0) {
    sched_param p{};
    p.sched_priority = config_.priority;
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) != 0) {
      notes += "SCHED_FIFO " + std::to_string(config_.priority) + " not permitted; running at normal priority";
    }
  }
  if (notes.empty()) {
    realtime_note_ = (config_.priority > 0 ? "SCHED_FIFO " + std::to_string(config_.priority) : "normal priority") +
                     (config_.lock_memory ? ", memory locked" : ", memory not locked");
  } else {
    realtime_note_ = notes;
  }
  if (!notes.empty()) log_->warn("{}", notes);

  if (std::uint64_t usec = 0; sd_watchdog_enabled(0, &usec) > 0) watchdog_usec_ = usec;
  notify("READY=1\nSTATUS=running " + std::string(to_string(config_.mode)) + (sim_ ? " (simulated robot)" : ""));
  log_->info("corvidd running: period {} ms, mode {}, goal {}", config_.period_ms, to_string(config_.mode),
             to_string(config_.goal));

  try {
    loop();
  } catch (const std::exception& e) {
    fatal("control loop", e.what());
  } catch (...) {
    fatal("control loop", "unknown exception");
  }

  // Shutdown: the tracks first, then the threads, then the log.
  notify("STOPPING=1");
  if (step_->stop()) {
    log_->info("tracks stopped");
  } else {
    log_->error("could not write the stop command; the Sabertooth's serial timeout stops the tracks");
  }
  stopping_ = true;
  cancel_training_ = true;
  train_cv_.notify_all();
  socket_.join();
  writer_.join();
  trainer_.join();
  if (sim_) {
    if (sim_->serial().packet_count() > 0) {
      const auto& p = sim_->serial().last_packet();
      log_->info("simulated Sabertooth: last packet address {} command {} data {}; motors {:.2f} {:.2f}", p.address,
                 p.command, p.data, sim_->serial().motor1(), sim_->serial().motor2());
    }
  }
  log_->info("corvidd stopped after {} steps ({} overruns, {} frames logged)", steps_.load(), overruns_.load(),
             logged_.load());
  return failed_.load() ? 1 : 0;
}

void Daemon::fatal(const char* thread, const char* what) {
  // The loop sees stopping_ at its next step boundary and leaves; run()
  // then stops the tracks and joins the others, so the exit is orderly
  // instead of std::terminate leaving the tracks to the serial timeout.
  if (!failed_.exchange(true)) {
    log_->critical("{} thread: uncaught exception: {}; stopping the tracks and exiting", thread, what);
  }
  stopping_ = true;
  cancel_training_ = true;
  train_cv_.notify_all();
}

}  // namespace corvid
