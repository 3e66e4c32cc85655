// corvidd: one process, a fixed-period control loop, a writer thread for
// the experience log, an idle-priority training thread and the control
// socket. The loop runs the shared ControlStep; after start-up it neither
// allocates, throws nor touches the disk.
#pragma once

#include "config.hpp"
#include "control_protocol.hpp"
#include "histogram.hpp"
#include "model_store.hpp"
#include "report_queue.hpp"
#include "spsc_queue.hpp"

#include "corvid/control_step.hpp"
#include "corvid/dataset.hpp"
#include "corvid/model_file.hpp"

#include <spdlog/logger.h>
#include <nlohmann/json.hpp>

#include <array>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace corvid {

namespace sim {
class SimulatedCorvid;
struct World;
}  // namespace sim

struct DaemonOptions {
  std::string config_path;
  std::string sim_world;    // empty: real hardware
  double time_scale = 1.0;  // simulated robot only; 0 = as fast as possible
  std::uint64_t seed = 1;
  std::uint64_t max_steps = 0;  // 0 = until a signal
  // With a simulated robot: drive the motor driver configured in [devices.serial]
  // instead of the simulated one (bench-testing a real Sabertooth; the
  // simulated robot then stands still).
  bool real_motor_driver = false;
};

// The verification gate (beyond the thesis): a candidate takes over only if
// its direction accuracy on the newest pairs, which it was not trained on,
// beats the current model's, and its weights are finite.
struct GateDecision {
  bool accept = false;
  double candidate_accuracy = 0.0;
  double current_accuracy = 0.0;
  std::string reason;  // why it was rejected
};
GateDecision verify_candidate(const ForwardModel& candidate, const ForwardModel* current, const Dataset& newest);
// The split every candidate is judged by: the newest `verify` pairs verify,
// the ones before them may train. Needs at least `verify` pairs.
struct GateSplit {
  Dataset train;
  Dataset newest;
};
GateSplit split_for_gate(const Dataset& all, Eigen::Index verify);

// Signals only set these; the threads read them.
extern std::atomic<int> g_stop_signal;
extern std::atomic<bool> g_reload_signal;

class Daemon {
 public:
  Daemon(DaemonConfig config, DaemonOptions options, std::shared_ptr<spdlog::logger> log);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Runs until a stop signal (or max_steps); returns the exit code.
  int run();

 private:
  bool start_devices();
  void loop();
  StepCommand command_for_step();
  void writer_thread();
  void log_reports();
  void trainer_thread();
  void socket_thread();
  std::string handle(const Request& request, bool& subscribe);
  std::string load_model(const Request& request);  // model_load.cpp
  std::string status_json();
  std::string model_json();
  nlohmann::json devices_json();
  void reload();
  void notify(const std::string& message);
  void apply_faults();
  void publish_devices();
  void open_experience_log();
  std::string log_directory() const { return config_.state_directory + "/experience"; }
  // An exception escaping any thread ends the daemon, tracks stopped first.
  void fatal(const char* thread, const char* what);
  template <typename Body>
  std::thread guarded(const char* name, Body body) {
    return std::thread([this, name, body] {
      try {
        body();
      } catch (const std::exception& e) {
        fatal(name, e.what());
      } catch (...) {
        fatal(name, "unknown exception");
      }
    });
  }

  DaemonConfig config_;
  DaemonOptions options_;
  std::shared_ptr<spdlog::logger> log_;

  // Devices: either the hardware or the simulated robot behind the same
  // interfaces.
  std::unique_ptr<sim::World> world_;
  std::unique_ptr<sim::SimulatedCorvid> sim_;
  std::unique_ptr<Clock> clock_;
  std::unique_ptr<I2cBus> bus_;
  std::unique_ptr<SerialPort> raw_serial_;
  std::unique_ptr<ReconnectingSerialPort> serial_;
  std::unique_ptr<Srf02Array> sonars_;
  std::unique_ptr<Sabertooth> tracks_;
  std::unique_ptr<SabertoothMotorDriver> motors_;
  std::unique_ptr<ControlStep> step_;
  std::unique_ptr<ExperienceLogWriter> log_writer_;  // the writer thread's once running

  // The devices as the loop last saw them, for status. The loop only
  // try-locks: a status request can make a snapshot one step stale, never
  // make the loop wait.
  struct DeviceSnapshot {
    std::array<SonarReading, kSensorCount> sonars{};
    bool bus_down = false;
    std::uint64_t bus_reopens = 0;
    bool motor_driver_open = false;
    std::uint64_t motor_driver_connection = 0;
    std::uint64_t motor_driver_reconnects = 0;
    std::uint64_t motor_driver_write_errors = 0;
    // The simulated robot only.
    double x_m = 0.0, y_m = 0.0, heading_rad = 0.0;
    float sim_motor1 = 0.0F, sim_motor2 = 0.0F;
    bool sim_timed_out = false;
    std::uint64_t sim_collisions = 0;
  };
  std::mutex devices_mutex_;
  DeviceSnapshot devices_;
  // Faults for the simulated robot, applied by the loop at a step boundary.
  std::mutex faults_mutex_;
  std::vector<FaultSpec> pending_faults_;
  std::array<FaultKind, kSensorCount> sonar_faults_{};
  FaultKind bus_fault_ = FaultKind::none;
  FaultKind motor_driver_fault_ = FaultKind::none;

  // Loop <-> others.
  ModelStore models_;
  std::atomic<int> mode_{0};
  std::atomic<int> goal_{0};
  std::atomic<float> epsilon_{0.0F};
  std::atomic<std::uint64_t> steps_{0};
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<std::uint64_t> halted_steps_{0};
  LatencyHistogram jitter_;
  LatencyHistogram duration_;
  SpscQueue<StepResult, 256> queue_;
  ReportQueue reports_;  // the drivers' messages, from the loop's thread
  std::atomic<bool> stopping_{false};
  std::atomic<bool> failed_{false};  // a thread ended by an exception

  // Writer -> socket/trainer.
  std::mutex latest_mutex_;
  StepResult latest_;
  std::atomic<std::uint64_t> latest_seq_{0};
  std::atomic<std::uint64_t> logged_{0};
  std::atomic<std::uint64_t> log_errors_{0};
  std::atomic<bool> log_degraded_{false};
  LogOptions log_options_;
  std::atomic<std::uint64_t> frames_since_training_{0};

  // Trainer.
  std::mutex train_mutex_;
  std::condition_variable train_cv_;
  bool train_requested_ = false;
  std::atomic<bool> training_{false};
  std::atomic<bool> cancel_training_{false};
  std::atomic<bool> crash_trainer_{false};  // the simulated robot's fault
  std::mutex train_status_mutex_;
  std::string train_status_ = "idle";
  std::atomic<std::uint64_t> models_accepted_{0};
  std::atomic<std::uint64_t> models_rejected_{0};
  // One gate decision at a time: a trained and a loaded candidate are each
  // compared with the model in force when they are published.
  std::mutex gate_mutex_;

  // Lateness of a step start against its deadline, on the wall clock.
  std::function<std::int64_t(std::int64_t expected_ns)> jitter_of_;
  std::uint64_t watchdog_usec_ = 0;  // 0: systemd does not watch us
  // Written once by the loop's thread after the others have started;
  // readers look only once the flag says it is there.
  std::string realtime_note_;
  std::atomic<bool> realtime_noted_{false};
  std::thread writer_, trainer_, socket_;
  int listen_fd_ = -1;
  std::atomic<std::uint64_t> clients_cut_off_{0};  // too far behind on their replies
};

}  // namespace corvid
