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
#include "robot_backend.hpp"
#include "run_state.hpp"
#include "spsc_queue.hpp"
#include "watchdog_notifier.hpp"

#include "corvid/control_step.hpp"
#include "corvid/dataset.hpp"
#include "corvid/model_file.hpp"
#include "corvid/taught_goal.hpp"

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

struct DaemonOptions {
  std::string config_path;
  ConfigOverrides overrides;  // applied to the file at start and on reload
  std::string sim_world;      // empty: real hardware
  double time_scale = 1.0;    // simulated robot only; 0 = as fast as possible
  std::uint64_t seed = 1;
  std::uint64_t max_steps = 0;  // 0 = until a signal
  // With a simulated robot: drive the motor driver configured in [devices.serial]
  // instead of the simulated one (bench-testing a real Sabertooth; the
  // simulated robot then stands still).
  bool real_motor_driver = false;
  // Start corvid-stop waiting for this corvidd's end (stop_watcher.hpp).
  bool stop_watcher = false;
  // With a simulated robot: its bus blocks as omap-i2c does (kOmapI2cTimeoutMs).
  bool omap_i2c = false;
};

// The verification gate (beyond the thesis): a candidate takes over only if
// its direction accuracy on the newest pairs, which it was not trained on,
// beats the current model's, and its weights are finite. An ensemble's
// accuracy is its members' mean's, as the planner plans on the mean; each
// side is evaluated once per member, so the gate costs K + K' passes over
// the verify pairs (milliseconds for 300 pairs).
struct GateDecision {
  bool accept = false;
  double candidate_accuracy = 0.0;
  double current_accuracy = 0.0;
  std::string reason;  // why it was rejected
};
GateDecision verify_candidate(const ForwardEnsemble& candidate, const ForwardEnsemble* current, const Dataset& newest);
// The split every candidate is judged by: the newest `verify` pairs verify,
// the ones before them may train. Needs at least `verify` pairs.
struct GateSplit {
  Dataset train;
  Dataset newest;
};
// `train` in `train_layout` (the pairs' own or a thinner one: layouts
// nest), `newest` as loaded, so the model in force is judged on its own
// inputs whatever the candidate reads.
GateSplit split_for_gate(const Dataset& all, Eigen::Index verify, const InputLayout& train_layout);

// What the loop takes from a reload at a step boundary: plain values, so
// that taking them neither allocates nor frees.
struct LoopSettings {
  PlannerParams planner;
  StepOptions options;  // exploration and fault detection
  CurriculumConfig curriculum;
  float deadband = 0.0F;
  float max_power = 1.0F;
  // What Goal::taught scores against: the taught goal chosen last (a
  // copy; the planner points at the loop's own).
  TaughtGoal taught;
};
LoopSettings loop_settings(const DaemonConfig& config);
// The planner's params with Goal::taught pointing at `settings.taught`.
PlannerParams planner_of(const LoopSettings& settings);

// What a reload did: each changed key applied or refused, or the file
// refused whole (`error`).
struct ReloadOutcome {
  std::string error;
  std::vector<KeyChange> applied;
  std::vector<std::string> refused;  // keys that need a restart
  bool ok() const { return error.empty() && refused.empty(); }
};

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
  void loop();
  StepCommand command_for_step();
  void writer_thread();
  void log_reports();
  void trainer_thread();
  void socket_thread();  // control_socket.cpp
  std::string handle(const Request& request, bool& subscribe);
  // The socket's slow requests, model_load and reload, on a thread of their
  // own so that the socket thread answers a pause meanwhile
  // (control_socket.cpp). `client` is who gets the answer (0: SIGHUP's
  // reload, no one). False when one is already running: the caller says so.
  bool submit_slow(std::uint64_t client, const Request& request);
  void slow_worker_thread();
  void hold_gate_for(int ms);                      // the trainer's thread
  std::string load_model(const Request& request);  // model_load.cpp
  std::string status_json();
  std::string latest_step_line();  // for the subscribers
  std::string model_json();
  // Goals, and taught goals (taught_goals.cpp): the state directory's file at start,
  // teaching (the slow worker's: it waits for frames and writes the file),
  // listing, forgetting, choosing one, and handing it to the loop.
  void load_taught_goals_at_start();
  std::string teach_goal(const Request& request);
  std::string forget_goal(const Request& request);
  std::string list_goals_json();
  std::string set_goal(const Request& request);  // programmed or taught
  // Manual mode (manual_drive.cpp): a drive request, and what the loop
  // commands from the last one (a stop once kDeadman_ms have passed).
  std::string drive(const Request& request);
  MotorState manual_motors() const;
  nlohmann::json manual_json() const;
  std::string set_taught_goal(const Request& request);
  nlohmann::json taught_names_json();
  void hand_to_loop(const TaughtGoal& goal);
  std::string taught_goals_path() const;
  std::string goal_name();
  std::string taught_goal_name();  // the taught goal chosen last, "" if none
  ReloadOutcome reload();          // the slow worker's
  // The operator's mode (pause, resume, set_mode): counted, so that a
  // reload running meanwhile leaves it be.
  void set_mode_asked(ControlMode mode, bool operator_pause = false);
  void set_armed(bool armed, const std::string& reason);
  std::string disarmed_note();
  std::string runtime_directory() const;
  std::string reload_json(const ReloadOutcome& outcome);
  nlohmann::json configuration_json();
  // The loop's side of a reload, at a step boundary; never waits.
  void take_settings();
  void notify(const std::string& message);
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

  // The configuration at start: its restart-only keys are what runs, and
  // any thread may read them. Reloadable keys reach the threads through
  // the hand-offs below, never through this.
  const DaemonConfig config_;
  DaemonOptions options_;
  std::shared_ptr<spdlog::logger> log_;

  // The hardware or the simulated robot; the loop does not ask which.
  std::unique_ptr<RobotBackend> robot_;
  std::unique_ptr<ControlStep> step_;
  std::unique_ptr<ExperienceLogWriter> log_writer_;  // the writer thread's once running

  // The configuration in effect (the start's, then each reload's merged
  // in), which the next reload is compared with: written by the slow
  // worker's reload, read by the socket thread's status and resume.
  std::mutex effect_mutex_;
  DaemonConfig in_effect_;     // guarded
  std::uint64_t reloads_ = 0;  // guarded
  // Why the robot is disarmed ("not armed: ..."); empty while armed.
  std::string disarmed_reason_ = "not armed: starting";  // guarded
  std::uint64_t arms_asked_ = 0;                         // guarded: arms and disarms asked
  std::uint64_t modes_asked_ = 0;                        // guarded: modes set with corvidctl
  // The mode in force is a pause asked with corvidctl: a reload's mode
  // waits for the resume instead of ending it.
  bool paused_by_operator_ = false;  // guarded
  // Socket thread -> loop: a reload's settings, taken at a step boundary
  // with a try-lock. The loop's copy is its own.
  std::mutex settings_mutex_;
  LoopSettings pending_settings_;         // guarded
  std::uint64_t pending_generation_ = 0;  // guarded
  LoopSettings settings_in_force_;        // guarded: what the loop took last, for status
  std::uint64_t taken_generation_ = 0;    // guarded
  LoopSettings loop_settings_;            // the loop's own

  // Loop <-> others.
  ModelStore models_;
  std::atomic<int> mode_{0};
  // Disarmed, the loop plans and logs as paused whatever mode_ says; only
  // an operator's arm (or the start's rules, run_state.hpp) sets it.
  std::atomic<bool> armed_{false};
  std::uint64_t armed_steps_ = 0;  // the loop's: the curriculum's clock
  std::atomic<int> goal_{0};
  // The taught goals and which one Goal::taught means: the socket thread
  // and the slow worker's; the loop sees its copy (LoopSettings::taught).
  std::mutex taught_mutex_;
  TaughtGoals taught_goals_;  // guarded
  std::string taught_name_;   // guarded: the one chosen last
  std::atomic<float> epsilon_{0.0F};
  // Manual mode: the person's last drive request and its steady-clock time
  // (0: none since manual mode began).
  std::atomic<float> manual_forward_{0.0F};
  std::atomic<float> manual_turn_{0.0F};
  std::atomic<std::int64_t> manual_at_ns_{0};
  std::atomic<std::uint64_t> steps_{0};
  std::atomic<std::uint64_t> overruns_{0};
  // Steps that ended after their deadline on the wall clock: on the robot
  // the same as overruns_, under --sim the only count that sees a starved
  // loop (the simulated clock moves only when the loop does).
  std::atomic<std::uint64_t> wall_overruns_{0};
  std::atomic<std::uint64_t> halted_steps_{0};
  std::atomic<std::uint64_t> blocked_steps_{0};  // the last step's StepResult::blocked_steps
  std::atomic<bool> escaping_{false};            // and its StepResult::escaping
  std::atomic<std::uint64_t> escapes_{0};        // BlockedReports::escapes()
  std::atomic<int> stalled_{0};                  // the last step's StepResult::stalled
  std::atomic<std::uint64_t> stalls_{0};         // BlockedReports::stalls()
  std::atomic<std::uint64_t> forgets_asked_{0};  // corvidctl forget, counted; the loop takes them
  // Bit i: the residual monitor suspects sonar i (SuspectReports' mask).
  std::atomic<std::uint32_t> suspect_sonars_{0};
  // Models the loop has taken over since the start (each resets the
  // residual monitor's baselines).
  std::atomic<std::uint64_t> model_changes_{0};
  LatencyHistogram jitter_;
  LatencyHistogram duration_;
  SpscQueue<StepResult, 256> queue_;
  ReportQueue reports_;  // the drivers' messages, from the loop's thread
  // The socket thread's last pass (monotonic ns): the loop feeds systemd's
  // watchdog only while it is recent.
  std::atomic<std::int64_t> socket_beat_ns_{0};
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
  LearningConfig learning_;  // guarded by train_mutex_; read when a training starts
  // learning_'s trigger for the writer, which only wakes the trainer with it.
  std::atomic<int> train_every_frames_{0};
  std::atomic<bool> training_{false};
  std::atomic<bool> cancel_training_{false};
  std::atomic<bool> crash_trainer_{false};     // the simulated robot's fault
  std::atomic<int> stall_trainer_gate_ms_{0};  // likewise: hold the model gate this long
  std::mutex train_status_mutex_;
  std::string train_status_ = "idle";
  std::string train_kind_;  // the last training's: "warm start" or "full selection"
  // Trainer thread only: what the retrain schedule knows, and the frames
  // logged when the last full selection took its pairs.
  RetrainHistory retrain_history_;
  std::uint64_t logged_at_selection_ = 0;
  std::atomic<std::uint64_t> models_accepted_{0};
  std::atomic<std::uint64_t> models_rejected_{0};

  InstanceLock instance_lock_;

  std::uint64_t watchdog_usec_ = 0;  // 0: systemd does not watch us
  WatchdogNotifier watchdog_;
  // Written once by the loop's thread after the others have started;
  // readers look only once the flag says it is there.
  std::string realtime_note_;
  std::atomic<bool> realtime_noted_{false};
  std::thread writer_, trainer_, socket_, supervisor_, slow_worker_;
  int listen_fd_ = -1;
  // Socket <-> slow worker: one request at a time, its answer handed back
  // and the socket thread's poll woken through the eventfd.
  struct SlowJob {
    std::uint64_t client = 0;
    Request request;
  };
  std::mutex slow_mutex_;
  std::condition_variable slow_cv_;
  std::optional<SlowJob> slow_job_;                               // guarded: submitted, not yet taken
  bool slow_busy_ = false;                                        // guarded: submitted or running
  std::string slow_running_;                                      // guarded: what, for the busy answer
  std::vector<std::pair<std::uint64_t, std::string>> slow_done_;  // guarded: answers not yet sent
  int wake_fd_ = -1;
  std::atomic<std::uint64_t> clients_cut_off_{0};  // too far behind on their replies
};

}  // namespace corvid
