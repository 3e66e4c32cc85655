// corvidd: the controller daemon. See docs/corvidd.md.
#include "config.hpp"
#include "daemon.hpp"
#include "realtime.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <fcntl.h>
#include <pthread.h>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <thread>

namespace {

// SIGTERM, SIGINT and SIGHUP are blocked in every thread (each inherits the
// mask from main) and taken by one with sigwait(2): no handler interrupts
// the loop's sleep or a driver's write on whatever thread the kernel picks.
sigset_t control_signals() {
  sigset_t set;
  sigemptyset(&set);
  for (int s : {SIGTERM, SIGINT, SIGHUP}) sigaddset(&set, s);
  return set;
}

std::atomic<bool> g_signals_done{false};

void take_signals(sigset_t set) {
  for (;;) {
    int signal = 0;
    if (sigwait(&set, &signal) != 0) continue;
    if (g_signals_done.load()) return;
    if (signal == SIGHUP) {
      corvid::g_reload_signal = true;
    } else {
      corvid::g_stop_signal = signal;
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  // Started with stdin, stdout or stderr closed, the next open (the serial
  // port, in the stop watcher too) would take that number, and messages
  // would go to the motor driver: /dev/null holds each closed one.
  for (int fd = 0; fd <= 2; ++fd) {
    if (::fcntl(fd, F_GETFD) < 0 && ::open("/dev/null", O_RDWR) < 0) return 1;
  }
  CLI::App app{"corvidd: the corvid robot controller daemon"};
  app.name("corvidd");
  std::string config_path = "/etc/corvid/corvid.toml";
  std::string check_path;
  bool check = false;
  std::string sim_world, time_scale = "1", state_dir, socket;
  std::uint64_t seed = 1, max_steps = 0;
  bool real_motor_driver = false;
  bool omap_i2c = false;
  bool arm = false;
  bool no_stop_watcher = false;
  app.add_option("--config,-c", config_path, "configuration file")->capture_default_str();
  app.add_option("--check-config", check_path, "validate FILE (default: --config), print the effective configuration")
      ->expected(0, 1)
      ->each([&](const std::string&) { check = true; });
  app.add_flag_callback(
      "--check", [&] { check = true; }, "same as --check-config with --config's file");
  bool reference = false;
  app.add_flag("--config-reference", reference,
               "print corvid.toml(5), every key with its type, default, units and reload behaviour, in scdoc's "
               "format");
  app.add_option("--sim", sim_world, "run on the simulated robot in this world file");
  app.add_option("--time-scale", time_scale, "simulated robot: times real time, or 'max'")->capture_default_str();
  app.add_option("--state-dir", state_dir, "override logging.state_directory");
  app.add_option("--socket", socket, "override control.socket");
  app.add_option("--seed", seed, "seed for the simulated robot and exploration")->capture_default_str();
  app.add_option("--max-steps", max_steps, "stop after this many steps (0: run until a signal)");
  app.add_flag("--arm", arm, "arm at start (controller.arm_at_boot for this run): never after an unclean stop");
  app.add_flag("--omap-i2c", omap_i2c,
               "with --sim: a held bus blocks each transfer 1 s, as the Overo's omap-i2c does whatever "
               "devices.i2c.timeout_ms says");
  app.add_flag("--real-motor-driver", real_motor_driver,
               "with --sim: drive the motor driver of [devices.serial], simulate only the sonars");
  app.add_flag("--no-stop-watcher", no_stop_watcher,
               "do not start corvid-stop waiting for corvidd's end (tests of what happens without it)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (app.count("--check-config") > 0) check = true;
  if (reference) {
    std::cout << corvid::config_reference();
    return 0;
  }

  const std::string path = check && !check_path.empty() ? check_path : config_path;
  auto config = corvid::load_config(path);
  if (!config) {
    std::cerr << "corvidd: " << config.error() << "\n";
    return 2;
  }
  // Applied again to the file on every reload, so that it is compared
  // with what runs.
  const corvid::ConfigOverrides overrides{state_dir, socket, arm};
  corvid::apply_overrides(*config, overrides);
  if (check) {
    // The effective configuration on stdout is itself a loadable file.
    std::cout << corvid::describe(*config);
    std::cerr << "corvidd: " << path << " is valid\n";
    return 0;
  }

  corvid::DaemonOptions options;
  options.config_path = path;
  options.overrides = overrides;
  options.sim_world = sim_world;
  options.seed = seed;
  options.max_steps = max_steps;
  options.real_motor_driver = real_motor_driver;
  options.stop_watcher = (sim_world.empty() || real_motor_driver) && !no_stop_watcher;
  options.omap_i2c = omap_i2c;
  if (omap_i2c && sim_world.empty()) {
    std::cerr << "corvidd: --omap-i2c needs --sim WORLD (on the robot the adapter is what it is)\n";
    return 2;
  }
  if (real_motor_driver && sim_world.empty()) {
    std::cerr << "corvidd: --real-motor-driver needs --sim WORLD\n";
    return 2;
  }
  if (time_scale == "max") {
    options.time_scale = 0.0;
  } else {
    try {
      options.time_scale = std::stod(time_scale);
    } catch (const std::exception&) {
      options.time_scale = -1.0;
    }
    if (!(options.time_scale > 0.0)) {
      std::cerr << "corvidd: --time-scale must be a positive number or 'max', not '" << time_scale << "'\n";
      return 2;
    }
  }

  // journald when systemd started us (it sets JOURNAL_STREAM), the terminal otherwise.
  std::shared_ptr<spdlog::logger> log;
  if (std::getenv("JOURNAL_STREAM") != nullptr) {
    log = std::make_shared<spdlog::logger>("corvidd", std::make_shared<spdlog::sinks::systemd_sink_mt>());
  } else {
    log = spdlog::stderr_color_mt("corvidd");
  }
  log->set_level(spdlog::level::from_str(config->log_level));

  const sigset_t signals = control_signals();
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  // Before the first thread: each thread's stack is locked whole.
  corvid::small_thread_stacks();
  std::thread signal_thread(take_signals, signals);
  std::signal(SIGPIPE, SIG_IGN);
  // A file-size limit must fail the write (the log degrades), not kill the robot.
  std::signal(SIGXFSZ, SIG_IGN);

  int code = 1;
  try {
    corvid::Daemon daemon(std::move(*config), options, log);
    code = daemon.run();
  } catch (const std::exception& e) {
    log->critical("{}", e.what());
  }
  // A blocked signal sent to the thread itself ends its wait.
  g_signals_done = true;
  pthread_kill(signal_thread.native_handle(), SIGTERM);
  signal_thread.join();
  return code;
}
