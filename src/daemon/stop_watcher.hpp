// The stop that needs nothing to be started: corvidd starts corvid-stop at
// its own start, waiting on a pipe whose only writer is corvidd. However
// corvidd ends (SIGKILL, a segfault, the OOM killer, a watchdog kill), the
// kernel closes the pipe as the process dies, and the waiting corvid-stop
// writes the stop at once. The unit's ExecStopPost= runs corvid-stop again
// afterwards, but systemd takes time to start it inside the unit's sandbox
// (880 ms in the robot VM, most of it the sandbox's set-up), which the
// tracks should not run on for.
#pragma once

#include "corvid/result.hpp"

#include <sys/types.h>
#include <string>

namespace corvid {

// `config_path` is the file corvidd runs with; corvid-stop is looked for beside corvidd's own executable. Returns
// the watcher's pid; corvidd keeps the pipe's writing end open for as long
// as it lives and never writes to it.
Result<pid_t> start_stop_watcher(const std::string& config_path);

}  // namespace corvid
