// `corvid-sim faults WORLD`: the command line around fault_experiment.cpp.
#pragma once

#include "corvid/sim/fault_experiment.hpp"

#include <cstdint>
#include <string>

namespace CLI {
class App;
}

namespace corvid::sim {

struct FaultsOptions {
  std::string world;
  std::string out;  // also the figures as JSON here, when set
  std::uint64_t seed = 1;
  int restarts = 0;  // 0: the thesis's
  FaultExperimentConfig config;
};

CLI::App* add_faults_subcommand(CLI::App& app, FaultsOptions& options);
int run_faults(const FaultsOptions& options);

}  // namespace corvid::sim
