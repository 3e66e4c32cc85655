// corvid-stop: the unit's ExecStopPost=. Whatever ended corvidd (a clean
// stop, a segfault, SIGKILL, the OOM killer, a watchdog kill), systemd
// runs this after it, and this writes the stop to the motor driver the
// configuration names: for every wiring (packetized, mixed, simplified,
// a v1 unit's autobaud first), so that the tracks stop without waiting
// for the Sabertooth's own serial timeout, or where it has none.
#include "config.hpp"
#include "robot_backend.hpp"

#include "corvid/drivers/sabertooth.hpp"

#include <CLI/CLI.hpp>

#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>

namespace {

// Why corvidd ended, as systemd tells ExecStopPost= (systemd.exec(5)).
std::string why_stopped() {
  const char* result = std::getenv("SERVICE_RESULT");
  const char* code = std::getenv("EXIT_CODE");
  const char* status = std::getenv("EXIT_STATUS");
  if (result == nullptr) return "run by hand";
  std::string why = std::string("service result ") + result;
  if (code != nullptr) why += std::string(", ") + code + (status != nullptr ? std::string(" ") + status : "");
  return why;
}

// Blocks until every writer of `fd` is gone: corvidd, however it ended.
void wait_for_eof(int fd) {
  char byte;
  while (true) {
    const ssize_t n = ::read(fd, &byte, 1);
    if (n == 0 || (n < 0 && errno != EINTR)) return;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Stop the tracks: write the motor driver's stop command, whatever state corvidd left it in"};
  std::string config_path = "/etc/corvid/corvid.toml";
  int attempts_ms = 800;
  app.add_option("--config,-c", config_path, "configuration file (the one corvidd runs with)")->capture_default_str();
  app.add_option("--within-ms", attempts_ms, "keep trying to open the port this long (a port corvidd still held)")
      ->capture_default_str()
      ->check(CLI::Range(0, 10000));
  int watch_fd = -1;
  app.add_option("--watch-fd", watch_fd,
                 "first wait until every writer of this descriptor is gone (corvidd starts corvid-stop so, with "
                 "a pipe only it holds)");
  CLI11_PARSE(app, argc, argv);

  auto config = corvid::load_config(config_path);
  if (!config) {
    std::cerr << "corvid-stop: " << config.error() << "\n";
    return 2;
  }
  std::string why = why_stopped();
  if (watch_fd >= 0) {
    // systemd signals the whole unit when corvidd dies or is stopped
    // (SIGTERM; SIGABRT at a watchdog kill, which the robot VM saw end this
    // one before corvidd); the stop must still be written, so only
    // corvidd's end ends the wait. Only the final SIGKILL is stronger.
    for (const int s : {SIGTERM, SIGINT, SIGHUP, SIGABRT, SIGQUIT}) std::signal(s, SIG_IGN);
    // Resident when it is needed, not paged in from the card then.
    (void)::mlockall(MCL_CURRENT | MCL_FUTURE);
    const pid_t corvidd = ::getppid();
    wait_for_eof(watch_fd);
    why = "corvidd (pid " + std::to_string(corvidd) + ") ended";
  }
  auto port = corvid::make_serial_port(config->serial);
  // The lock corvidd held goes with its process; a dying corvidd may
  // still hold it for a moment.
  corvid::SerialResult opened = port->open();
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(attempts_ms);
  while (!opened.ok() && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    opened = port->open();
  }
  if (!opened.ok()) {
    std::cerr << "corvid-stop: " << config->serial.path << ": " << opened.message
              << "; the tracks are left to the motor driver's own timeout (" << why << ")\n";
    return 1;
  }
  // start() first: a v1 unit that browned out needs 0xAA before it hears
  // anything, and the serial timeout goes with it.
  corvid::Sabertooth tracks(*port, config->sabertooth);
  const corvid::SerialResult started = tracks.start();
  const corvid::SerialResult stopped = tracks.stop();
  if (!stopped.ok()) {
    std::cerr << "corvid-stop: " << config->serial.path << ": cannot write the stop: " << stopped.message << " (" << why
              << ")\n";
    return 1;
  }
  std::cerr << "corvid-stop: tracks stopped on " << config->serial.path << " (" << why << ")"
            << (started.ok() ? "" : "; the serial timeout could not be set: " + started.message) << "\n";
  return 0;
}
