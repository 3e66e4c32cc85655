#include "daemon.hpp"

#include "blocked_reports.hpp"
#include "curriculum.hpp"
#include "realtime.hpp"
#include "run_state.hpp"
#include "stop_watcher.hpp"
#include "suspect_reports.hpp"

#include <systemd/sd-daemon.h>

#include <grp.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>

namespace corvid {

std::atomic<int> g_stop_signal{0};
std::atomic<bool> g_reload_signal{false};

namespace fs = std::filesystem;

Daemon::Daemon(DaemonConfig config, DaemonOptions options, std::shared_ptr<spdlog::logger> log)
    : config_(std::move(config)),
      options_(std::move(options)),
      log_(std::move(log)),
      in_effect_(config_),
      models_(config_.state_directory) {
  pending_settings_ = settings_in_force_ = loop_settings_ = loop_settings(config_);
  learning_ = config_.learning;
  train_every_frames_ = learning_.train_every_frames;
  mode_ = static_cast<int>(config_.mode);
  goal_ = static_cast<int>(config_.goal);
  epsilon_ = config_.epsilon;
}

Daemon::~Daemon() {
  if (wake_fd_ >= 0) ::close(wake_fd_);
  if (listen_fd_ >= 0) {
    ::close(listen_fd_);
    ::unlink(config_.socket.c_str());
  }
}

void Daemon::notify(const std::string& message) {
  // READY=1 must arrive (systemd would fail the start): sd_notify's
  // blocking send, at start, when the queue is empty. Everything later
  // never waits for the manager.
  if (message.rfind("READY=1", 0) == 0) {
    sd_notify(0, message.c_str());
  } else {
    (void)watchdog_.send(message);
  }
}

StepCommand Daemon::command_for_step() {
  StepCommand c;
  c.mode = static_cast<ControlMode>(mode_.load(std::memory_order_relaxed));
  c.goal = static_cast<Goal>(goal_.load(std::memory_order_relaxed));
  c.epsilon = epsilon_.load(std::memory_order_relaxed);
  if (!armed_.load(std::memory_order_relaxed)) {
    c.mode = ControlMode::paused;
    return c;
  }
  if (c.mode == ControlMode::manual) {
    c.manual = manual_motors();
    return c;
  }
  // The curriculum counts driven steps: a robot left disarmed for an hour
  // still babbles first once armed.
  return curriculum_command(loop_settings_.curriculum, armed_steps_++, c, loop_settings_.taught.examples() > 0);
}

LoopSettings loop_settings(const DaemonConfig& c) {
  return {c.planner, {c.exploration, c.fault_detection}, c.curriculum, c.sabertooth.deadband, c.sabertooth.max_power,
          {}};
}

PlannerParams planner_of(const LoopSettings& settings) {
  PlannerParams p = settings.planner;
  p.rewards.taught = &settings.taught;
  return p;
}

void Daemon::take_settings() {
  std::unique_lock<std::mutex> lock(settings_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || pending_generation_ == taken_generation_) return;
  loop_settings_ = pending_settings_;
  step_->set_planner(planner_of(loop_settings_));
  step_->set_options(loop_settings_.options);
  MotorDriver& tracks = robot_->motors();
  tracks.set_power_limits(loop_settings_.deadband, loop_settings_.max_power);
  // Status shows what the step and the driver now hold, read back from them.
  settings_in_force_.planner = step_->planner().params();
  settings_in_force_.options = step_->options();
  settings_in_force_.curriculum = loop_settings_.curriculum;
  settings_in_force_.deadband = tracks.deadband();
  settings_in_force_.max_power = tracks.max_power();
  taken_generation_ = pending_generation_;
}

void Daemon::loop() {
  Clock& clock = robot_->clock();
  const std::int64_t period = static_cast<std::int64_t>(config_.period_ms) * 1'000'000;
  robot_->loop_starting();
  std::int64_t deadline = clock.now_ns() + period;
  // systemd's watchdog runs on the wall clock, whatever the simulation's
  // time scale. Fed every step, from here only (WatchdogNotifier: never
  // waiting), and only while the socket thread beats too: a hung step
  // starves it, and so does a socket thread that could no longer answer a
  // pause.
  const MonotonicClock wall;
  const std::int64_t socket_silence_ns = static_cast<std::int64_t>(watchdog_usec_) * 1000 / 2;
  class QueueRecorder final : public StepRecorder {
   public:
    explicit QueueRecorder(SpscQueue<StepResult, 256>& q) : q_(q) {}
    void record(const StepResult& r) override { q_.push(r); }

   private:
    SpscQueue<StepResult, 256>& q_;
  } recorder(queue_);
  SuspectReports suspects(reports_.sink());
  BlockedReports blocked(reports_.sink());
  std::uint64_t forgets_taken = 0;
  const ForwardEnsemble* planned_with = nullptr;

  while (g_stop_signal.load(std::memory_order_relaxed) == 0 && !stopping_.load(std::memory_order_relaxed)) {
    take_settings();
    robot_->before_step();
    const std::int64_t start = clock.now_ns();
    if (const auto late = robot_->lateness_ns(deadline - period)) jitter_.record(*late);
    const ForwardEnsemble& model = models_.loop_acquire();
    // Another model (the trainer's, a rollback, corvidctl model load)
    // predicts differently: the residual monitor needs new baselines. The
    // comparison is sound because the model held until this acquire was
    // kept alive by the hazard pointer, so a newer one cannot share its
    // address.
    if (&model != planned_with) {
      if (planned_with != nullptr) {
        step_->model_changed();
        model_changes_.fetch_add(1, std::memory_order_relaxed);
      }
      planned_with = &model;
    }
    if (const std::uint64_t asked = forgets_asked_.load(std::memory_order_relaxed); asked != forgets_taken) {
      step_->forget_surroundings();
      forgets_taken = asked;
    }
    const StepResult& r = step_->run(model, command_for_step(), &recorder);
    suspects.update(step_->fault_monitor());
    blocked.update(r.blocked_steps * static_cast<std::uint64_t>(config_.period_ms), r.escaping, r.stalled);
    blocked_steps_.store(r.blocked_steps, std::memory_order_relaxed);
    escaping_.store(r.escaping, std::memory_order_relaxed);
    escapes_.store(blocked.escapes(), std::memory_order_relaxed);
    stalled_.store(r.stalled, std::memory_order_relaxed);
    stalls_.store(blocked.stalls(), std::memory_order_relaxed);
    suspect_sonars_.store(suspects.mask(), std::memory_order_relaxed);
    if (r.halted) halted_steps_.fetch_add(1, std::memory_order_relaxed);
    const std::int64_t end = clock.now_ns();
    duration_.record(end - start);
    if (const auto late = robot_->lateness_ns(deadline); late && *late > 0) {
      wall_overruns_.fetch_add(1, std::memory_order_relaxed);
    }
    const std::uint64_t n = steps_.fetch_add(1, std::memory_order_relaxed) + 1;
    robot_->after_step(r);
    if (socket_silence_ns > 0 && wall.now_ns() - socket_beat_ns_.load(std::memory_order_relaxed) < socket_silence_ns) {
      watchdog_.feed();
    }
    if (options_.max_steps > 0 && n >= options_.max_steps) break;
    if (end > deadline) {
      // Late: count it and start the next period from now, never a burst
      // of catch-up steps.
      overruns_.fetch_add(1, std::memory_order_relaxed);
      deadline = end + period;
    } else {
      clock.sleep_until_ns(deadline);
      deadline += period;
    }
  }
}

int Daemon::run() {
  std::error_code ec;
  fs::create_directories(config_.state_directory, ec);
  if (ec) {
    log_->critical("cannot create state directory {}: {}", config_.state_directory, ec.message());
    return 1;
  }
  // Before any device is opened or the socket's path unlinked: a second
  // corvidd on this state directory would otherwise take both over.
  if (const std::string busy = instance_lock_.acquire(config_.state_directory); !busy.empty()) {
    log_->critical("refusing to start: {}", busy);
    return 1;
  }
  // A real motor driver: the stop after any end of this corvidd is written
  // by a corvid-stop already running. After the lock, so that a second
  // corvidd refused here leaves none behind to stop the first one's tracks.
  if (options_.stop_watcher) {
    if (const auto watcher = start_stop_watcher(options_.config_path); watcher) {
      log_->info("corvid-stop (pid {}) waits for this corvidd's end to stop the tracks", *watcher);
    } else {
      log_->warn("{}; the unit's ExecStopPost= and the motor driver's timeout still stop the tracks", watcher.error());
    }
  }
  StartMode start = start_mode(config_.state_directory, runtime_directory(), config_.mode, config_.arm_at_boot);
  mode_ = static_cast<int>(start.mode);
  // A pause the operator had set survives the restart as theirs: a reload
  // changing the file's mode still waits for the resume.
  paused_by_operator_ = start.mode == ControlMode::paused && config_.mode != ControlMode::paused;
  log_options_.max_total_bytes = static_cast<std::uint64_t>(config_.log_cap_mib) << 20U;
  open_experience_log();
  models_.load_initial(options_.seed, *log_);
  load_taught_goals_at_start();
  if (options_.sim_world.empty()) {
    robot_ = make_hardware_backend(config_, reports_.sink(), log_);
  } else {
    SimulatedRobotOptions sim;
    sim.world_path = options_.sim_world;
    sim.time_scale = options_.time_scale;
    sim.seed = options_.seed;
    sim.real_motor_driver = options_.real_motor_driver;
    sim.omap_i2c = options_.omap_i2c;
    sim.writer_behind = [this] { return queue_.size() > 192 && g_stop_signal.load() == 0; };
    sim.crash_trainer = [this] {
      crash_trainer_ = true;
      train_cv_.notify_one();
    };
    sim.stall_trainer_gate = [this](int ms) {
      std::lock_guard<std::mutex> lock(train_mutex_);  // no wake-up lost between the check and the wait
      stall_trainer_gate_ms_ = ms;
      train_cv_.notify_one();
    };
    robot_ = make_simulated_backend(config_, std::move(sim), reports_.sink(), log_);
  }
  if (!robot_) return 1;
  step_ = std::make_unique<ControlStep>(robot_->sonars(), robot_->motors(), robot_->clock(), planner_of(loop_settings_),
                                        options_.seed * 2654435761ULL, loop_settings_.options);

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

  wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0) {
    log_->critical("cannot make the control socket's wake-up eventfd: {}", std::strerror(errno));
    return 1;
  }

  // Before any thread that may notify (the log writer's STATUS=).
  if (const std::string problem = watchdog_.open(); !problem.empty()) {
    log_->error("{}: systemd hears nothing after READY; its watchdog, if set, will restart corvidd", problem);
  }
  socket_beat_ns_ = MonotonicClock().now_ns();
  writer_ = guarded("log writer", [this] { writer_thread(); });
  set_thread_stack_bytes(kTrainerStackBytes);
  trainer_ = guarded("training", [this] { trainer_thread(); });
  set_thread_stack_bytes(kThreadStackBytes);
  socket_ = guarded("control socket", [this] { socket_thread(); });
  slow_worker_ = guarded("control requests", [this] { slow_worker_thread(); });
  supervisor_ = guarded("device supervisor", [this] { robot_->supervise(stopping_); });

  // Real-time: lock memory and ask for SCHED_FIFO, once, and run anyway.
  const RealtimeSetup rt = enter_realtime(config_.lock_memory, config_.priority);
  realtime_note_ = rt.note;
  realtime_noted_.store(true, std::memory_order_release);
  if (!rt.ok) log_->warn("{}", rt.note);

  if (std::uint64_t usec = 0; sd_watchdog_enabled(0, &usec) > 0) watchdog_usec_ = usec;
  // From here on the robot may drive: a run that ends other than cleanly
  // leaves this record for the next start to see. Armed only now, so that
  // a run the next start cannot judge never drives by itself.
  if (auto marked = mark_running(config_.state_directory, runtime_directory()); !marked) {
    log_->error("{}", marked.error());
    if (start.armed) start = {start.mode, false, "not armed: " + marked.error() + "; corvidctl arm drives"};
  }
  {
    // An arm or disarm asked since the socket opened is the operator's
    // word, newer than the start's.
    std::lock_guard<std::mutex> lock(effect_mutex_);
    if (arms_asked_ == 0) {
      disarmed_reason_ = start.disarmed_reason;
      armed_ = start.armed;
    }
  }
  if (!start.armed) log_->warn("starting {}", start.disarmed_reason);
  // `start`, not the members: the socket thread may already be changing them.
  notify("READY=1\nSTATUS=" + (start.armed ? "armed, " + std::string(to_string(start.mode)) : start.disarmed_reason) +
         robot_->description());
  log_->info("corvidd running: period {} ms, {}, mode {}, goal {}", config_.period_ms,
             start.armed ? "armed" : "disarmed", to_string(start.mode), to_string(config_.goal));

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
  robot_->wake_supervisor();
  slow_cv_.notify_all();
  socket_.join();
  slow_worker_.join();
  writer_.join();
  trainer_.join();
  supervisor_.join();
  robot_->log_shutdown();
  // The threads are joined: in_effect_ is ours to read.
  if (!failed_.load()) {
    // A person's hands are gone after a restart: manual comes back paused.
    auto mode = static_cast<ControlMode>(mode_.load());
    if (mode == ControlMode::manual) mode = ControlMode::paused;
    if (auto marked = mark_stopped(config_.state_directory, runtime_directory(), mode, in_effect_.mode, armed_.load());
        !marked) {
      log_->error("{}; the next start will be paused", marked.error());
    }
  }
  log_->info("corvidd stopped after {} steps ({} overruns, {} frames logged)", steps_.load(), overruns_.load(),
             logged_.load());
  return failed_.load() ? 1 : 0;
}

std::string Daemon::runtime_directory() const {
  // systemd's RuntimeDirectory= (a tmpfs it empties on a stop) whatever
  // control.socket says; else the socket's directory (tests, --sim).
  if (const char* run = std::getenv("RUNTIME_DIRECTORY"); run != nullptr && *run != '\0') {
    const std::string first(run, std::strcspn(run, ":"));
    if (!first.empty()) return first;
  }
  const fs::path dir = fs::path(config_.socket).parent_path();
  return dir.empty() ? std::string(".") : dir.string();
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
  slow_cv_.notify_all();
  if (robot_) robot_->wake_supervisor();
}

}  // namespace corvid
