// corvidctl drive: the robot by hand from a terminal, in the manner of
// ROS's teleop_twist_keyboard. It puts corvidd in manual mode, repeats the
// command every kBeat_ms (corvidd stops the tracks kDeadman_ms after the
// last one, so a dropped SSH session or a killed corvidctl stops them),
// and pauses corvidd when it leaves.
#include "corvidctl_drive.hpp"

#include "control_protocol.hpp"
#include "corvidctl_connection.hpp"

#include <termios.h>
#include <unistd.h>
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <optional>

namespace corvidctl {

namespace {

constexpr int kBeat_ms = 150;
constexpr float kSpeedStep = 0.1F;

// The terminal without line buffering or echo, and Ctrl-C as a key (so
// that leaving always pauses the robot); put back as found.
class RawTerminal {
 public:
  RawTerminal() {
    if (::isatty(STDIN_FILENO) == 0 || ::tcgetattr(STDIN_FILENO, &saved_) != 0) return;
    termios raw = saved_;
    raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO | ISIG);
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    active_ = ::tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
  }
  ~RawTerminal() {
    if (active_) ::tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;
  bool active() const { return active_; }

 private:
  termios saved_{};
  bool active_ = false;
};

struct Command {
  float forward = 0.0F, turn = 0.0F, speed = 0.5F;
  bool quit = false;
  int wait_beats = 0;  // from a pipe: '.' holds the command one beat
};

// One key; escape sequences for the arrows arrive as "\x1b[A" .. "\x1b[D".
void apply(char key, Command& c) {
  switch (key) {
    case 'w':
    case 'A':
      c.forward = c.speed;
      c.turn = 0.0F;
      break;
    case 's':
    case 'B':
      c.forward = -c.speed;
      c.turn = 0.0F;
      break;
    case 'a':
    case 'D':
      c.forward = 0.0F;
      c.turn = -c.speed;
      break;  // positive turn turns right
    case 'd':
    case 'C':
      c.forward = 0.0F;
      c.turn = c.speed;
      break;
    case ' ':
      c.forward = 0.0F;
      c.turn = 0.0F;
      break;
    case '+':
    case '=': c.speed = std::min(1.0F, c.speed + kSpeedStep); break;
    case '-': c.speed = std::max(kSpeedStep, c.speed - kSpeedStep); break;
    case '.': ++c.wait_beats; break;
    case 'q':
    case 3: c.quit = true; break;  // 3: Ctrl-C
    default: break;
  }
}

bool ask(Connection& c, const json& request, int timeout_ms, json& reply) {
  std::string line;
  if (!c.send(request) || !c.receive(line, timeout_ms)) return false;
  reply = json::parse(line, nullptr, false);
  return !reply.is_discarded();
}

}  // namespace

int drive(const std::string& socket, double timeout_s, float speed, const std::string& keys) {
  Connection c(socket);
  if (!c.error().empty()) {
    std::cerr << "corvidctl: " << c.error() << "\n";
    return 1;
  }
  const int timeout_ms = static_cast<int>(timeout_s * 1000.0);
  json reply;
  if (!ask(c, {{"request", "set_mode"}, {"mode", "manual"}}, timeout_ms, reply) || !reply.value("ok", false)) {
    std::cerr << "corvidctl: manual mode refused: " << reply.value("error", std::string("no answer")) << "\n";
    return 1;
  }
  const bool scripted = !keys.empty();
  const std::optional<RawTerminal> terminal = scripted ? std::nullopt : std::optional<RawTerminal>(std::in_place);
  const bool from_terminal = terminal && terminal->active();
  std::size_t next_key = 0;
  std::cerr << "manual mode: w/s forward/back, a/d turn, space stops, +/- speed, q leaves (and pauses)\n";
  Command command;
  command.speed = speed;
  int rc = 0;
  for (bool input_open = true; !command.quit;) {
    if (scripted && command.wait_beats == 0 && input_open) {
      // One key a beat, as a person would type them.
      if (next_key < keys.size()) apply(keys[next_key++], command);
      if (next_key == keys.size()) input_open = false;
      if (command.wait_beats == 0) ::usleep(kBeat_ms * 1000);
    } else if (command.wait_beats == 0 && input_open) {
      pollfd p{STDIN_FILENO, POLLIN, 0};
      if (::poll(&p, 1, kBeat_ms) > 0) {
        char typed[16];
        const ssize_t n = ::read(STDIN_FILENO, typed, sizeof typed);
        if (n <= 0 && !from_terminal) input_open = false;
        for (ssize_t i = 0; i < n; ++i) apply(typed[i], command);
      }
    } else {
      ::usleep(kBeat_ms * 1000);
      if (command.wait_beats > 0) --command.wait_beats;
    }
    // A pipe that has ended and has no beats left to hold: leave.
    if (!input_open && command.wait_beats == 0) command.quit = true;
    const json request{{"request", "drive"}, {"forward", command.forward}, {"turn", command.turn}};
    if (!ask(c, command.quit ? json{{"request", "drive"}, {"forward", 0.0}, {"turn", 0.0}} : request, timeout_ms,
             reply) ||
        !reply.value("ok", false)) {
      std::cerr << "\ncorvidctl: " << reply.value("error", std::string("corvidd did not answer")) << "\n";
      rc = 1;
      break;
    }
    std::fprintf(stderr, "\rforward %+.2f  turn %+.2f  speed %.1f%s   ", static_cast<double>(command.forward),
                 static_cast<double>(command.turn), static_cast<double>(command.speed),
                 reply.value("armed", true) ? "" : "  (not armed: corvidctl arm)");
  }
  std::cerr << "\n";
  // Leaving pauses: the robot is nobody's to drive any more.
  if (!ask(c, {{"request", "pause"}}, timeout_ms, reply) || !reply.value("ok", false)) {
    std::cerr << "corvidctl: could not pause corvidd; its dead-man stops the tracks in " << corvid::kDeadman_ms
              << " ms\n";
    return 1;
  }
  std::cout << "paused\n";
  return rc;
}

}  // namespace corvidctl
