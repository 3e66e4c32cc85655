// What the state directory says about other runs: which corvidd owns the
// robot now (an exclusive lock) and how the last one ended (a record
// rewritten at start and at a clean stop). After a crash, a watchdog kill
// or a power cut the robot must not resume driving by itself; after a clean
// stop and start (an upgrade's restart) it resumes what the operator set.
#pragma once

#include "corvid/experience_log.hpp"
#include "corvid/result.hpp"

#include <string>

namespace corvid {

// flock(2) on <state>/corvidd.lock, held for the process's life, with the
// holder's pid in the file for the refusal's message. The kernel drops it
// when the process dies, however it dies.
class InstanceLock {
 public:
  InstanceLock() = default;
  ~InstanceLock();
  InstanceLock(const InstanceLock&) = delete;
  InstanceLock& operator=(const InstanceLock&) = delete;
  // Empty on success, else why not: naming the other process when one
  // holds it.
  std::string acquire(const std::string& state_directory);

 private:
  int fd_ = -1;
};

// <state>/run-state: "running pid=N" while a loop runs, "stopped mode=M
// configured=C" after a clean stop (M the mode in force, C the
// configuration file's mode then).
std::string run_state_path(const std::string& state_directory);

struct StartMode {
  ControlMode mode = ControlMode::paused;
  std::string paused_reason;  // empty unless the start forced the pause
};
// The mode to start in. No record: a first start, the configured mode. A
// clean stop's: the mode then, unless the configuration's mode has changed
// since (the file wins). Anything else: paused, and why.
StartMode start_mode(const std::string& state_directory, ControlMode configured);
// Called just before the loop starts driving.
Status mark_running(const std::string& state_directory);
// Called after the tracks are stopped on a clean exit.
Status mark_stopped(const std::string& state_directory, ControlMode mode, ControlMode configured);

}  // namespace corvid
