// corvid-train: trains and evaluates forward models from experience logs on
// the robot's idle time or on a workstation from copied logs.
#pragma once

#include <ostream>

namespace corvid {

// The whole command line; returns the process exit code. Separate from
// main() so the tests run it in-process.
int corvid_train_main(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace corvid
