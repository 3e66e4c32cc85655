// `corvidctl dashboard`: a web page bridged to corvidd's control socket.
// It runs in corvidctl's process, never in corvidd's: the daemon only sees
// one more client of its socket.
#pragma once

#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace corvid::dashboard {

struct Options {
  std::string socket;  // corvidd's control socket (corvidctl's --socket)
  std::string listen = "127.0.0.1:8080";
  bool listen_any = false;
  bool read_only = false;
  std::string world;                     // the simulated robot's world file, optional
  std::vector<std::string> allow_hosts;  // Host names beside loopback and --listen's
};

// Registers `dashboard` and its options on corvidctl; returns the subcommand
// so the caller can ask whether it was given.
CLI::App* add_subcommand(CLI::App& app, Options& options);

// Serves until SIGINT or SIGTERM; returns the process exit code.
int run(const Options& options);

}  // namespace corvid::dashboard
