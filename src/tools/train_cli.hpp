// corvid-train: trains and evaluates forward models from experience logs on
// the robot's idle time or on a workstation from copied logs.
#pragma once

#include <ostream>

namespace corvid {

// `fit --hold-out-newest`: the shipped configuration's learning.verify_pairs
// (a test keeps the two equal), so that the robot's gate judges a model
// trained here on pairs it never saw.
inline constexpr int kDefaultHoldOutNewest = 300;

// The whole command line; returns the process exit code. Separate from
// main() so the tests run it in-process.
int corvid_train_main(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace corvid
