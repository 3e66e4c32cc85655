// A model selection's trainings on more than one thread
// (TrainControl::parallel): the simulator and a workstation have cores to
// spare where the robot has one. The models are the same either way; only
// the wall time changes.
#pragma once

#include <functional>

namespace corvid::sim {

// Calls run(0) .. run(count - 1), each once: on this thread and on up to
// `threads` - 1 more, which end before it returns. From the last index
// down, so that a grid's largest networks (its longest trainings) start
// first and the threads finish together. An exception from `run` stops
// the rest and is rethrown here. Returns the CPU seconds the extra threads
// spent (this thread's own are its own to count).
double run_on_threads(int threads, int count, const std::function<void(int)>& run);

// CPU seconds the calling thread has spent.
double thread_cpu_seconds();

}  // namespace corvid::sim
