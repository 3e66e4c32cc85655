#include "config.hpp"

#include "corvid/ensemble.hpp"

#include <toml++/toml.h>

#include <fcntl.h>
#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <sstream>
#include <type_traits>

namespace corvid {

const char* to_string(Reload when) {
  switch (when) {
    case Reload::next_step: return "applied at the next step";
    case Reload::next_training: return "applied when the next training starts";
    case Reload::at_once: return "applied at once";
    case Reload::restart: return "needs a restart";
  }
  return "?";
}

std::optional<ControlMode> mode_from_string(const std::string& name) {
  for (ControlMode m : {ControlMode::explore, ControlMode::goal, ControlMode::curriculum, ControlMode::paused}) {
    if (name == to_string(m)) return m;
  }
  return std::nullopt;
}

namespace {

using nlohmann::json;

// One key of corvid.toml. Everything that handles keys walks the table of
// these: parsing, defaults, validation, printing, reload and the man page.
struct Row {
  const char* name = "";  // dotted: table path, then the key
  std::string type;       // for a person: "integer, 10 to 1000"
  const char* units = "";
  const char* doc = "";
  Reload when = Reload::restart;
  bool hex = false;  // printed as 0x70
  // Stores the node's value in the configuration; empty, or what was
  // expected. `line` starts as the node's and may move to an element's.
  std::function<std::string(const toml::node&, DaemonConfig&, std::uint32_t& line)> read;
  // The value as JSON (floats as their shortest decimal): printed, compared
  // and reported from this one form.
  std::function<json(const DaemonConfig&)> value;
  std::function<void(const DaemonConfig& from, DaemonConfig& to)> copy;
  // The member the key sets, for mapping a driver's complaint to its key.
  std::function<const void*(const DaemonConfig&)> member;
};

// `[](DaemonConfig& c) -> auto& { return c.planner.depth; }` for a key's member.
#define CORVID_AT(member_path)    \
  [](DaemonConfig & c) -> auto& { \
    return c.member_path;         \
  }

template <typename Access>
using MemberOf = std::remove_reference_t<std::invoke_result_t<Access, DaemonConfig&>>;

template <typename Access>
auto& at_const(const Access& at, const DaemonConfig& c) {
  // The accessors only name members; reading through them does not write.
  return at(const_cast<DaemonConfig&>(c));
}

// The shortest decimal that reads back as the same float: 0.3, not
// 0.30000001192092896.
double decimal(float v) {
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
  return std::strtod(std::string(buffer, end).c_str(), nullptr);
}

std::string number_text(double v) {
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
  std::string s(buffer, end);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";  // TOML's float, not an integer
  return s;
}

template <typename Access>
Row base(const char* name, Access at, const char* units, const char* doc, Reload when) {
  Row r;
  r.name = name;
  r.units = units;
  r.doc = doc;
  r.when = when;
  r.copy = [at](const DaemonConfig& from, DaemonConfig& to) { at(to) = at_const(at, from); };
  r.member = [at](const DaemonConfig& c) -> const void* { return &at_const(at, c); };
  return r;
}

std::string range_text(std::int64_t lo, std::int64_t hi) {
  if (hi == std::numeric_limits<std::int32_t>::max()) return "at least " + std::to_string(lo);
  return std::to_string(lo) + " to " + std::to_string(hi);
}

// Integers are range-checked as written, before narrowing: 0x170 must not
// pass as 0x70.
template <typename Access>
Row integer(const char* name, Access at, std::int64_t lo, std::int64_t hi, const char* units, const char* doc,
            Reload when) {
  Row r = base(name, at, units, doc, when);
  r.type = "integer, " + range_text(lo, hi);
  const std::string expected = "expected an integer, " + range_text(lo, hi);
  r.read = [at, lo, hi, expected](const toml::node& n, DaemonConfig& c, std::uint32_t&) -> std::string {
    if (!n.is_integer()) return expected;
    const std::int64_t v = n.as_integer()->get();
    if (v < lo || v > hi) return expected + ", not " + std::to_string(v);
    at(c) = static_cast<MemberOf<Access>>(v);
    return {};
  };
  r.value = [at](const DaemonConfig& c) { return json(static_cast<std::int64_t>(at_const(at, c))); };
  return r;
}

constexpr std::int64_t kNoLimit = std::numeric_limits<std::int32_t>::max();

template <typename Access>
Row integer_of(const char* name, Access at, std::vector<std::int64_t> allowed, const char* units, const char* doc,
               Reload when) {
  Row r = base(name, at, units, doc, when);
  std::string list;
  for (auto v : allowed) list += (list.empty() ? "" : ", ") + std::to_string(v);
  r.type = "integer, one of " + list;
  r.read = [at, allowed, list](const toml::node& n, DaemonConfig& c, std::uint32_t&) -> std::string {
    if (!n.is_integer() || std::find(allowed.begin(), allowed.end(), n.as_integer()->get()) == allowed.end()) {
      return "expected one of " + list;
    }
    at(c) = static_cast<MemberOf<Access>>(n.as_integer()->get());
    return {};
  };
  r.value = [at](const DaemonConfig& c) { return json(static_cast<std::int64_t>(at_const(at, c))); };
  return r;
}

// A bound of a range of numbers: inclusive or not.
struct Bound {
  double value;
  bool inclusive = true;
};

template <typename Access>
Row number(const char* name, Access at, Bound lo, Bound hi, const char* units, const char* doc, Reload when) {
  Row r = base(name, at, units, doc, when);
  const std::string range = std::string(lo.inclusive ? "at least " : "more than ") + number_text(lo.value) +
                            (hi.inclusive ? ", at most " : ", less than ") + number_text(hi.value);
  r.type = "number, " + range;
  const std::string expected = "expected a number, " + range;
  r.read = [at, lo, hi, expected](const toml::node& n, DaemonConfig& c, std::uint32_t&) -> std::string {
    const std::optional<double> v = n.value<double>();  // an integer is a number too
    if (!v || !(n.is_floating_point() || n.is_integer())) return expected;
    // Written so that NaN fails every comparison.
    const bool above = lo.inclusive ? *v >= lo.value : *v > lo.value;
    const bool below = hi.inclusive ? *v <= hi.value : *v < hi.value;
    if (!above || !below) return expected + ", not " + number_text(*v);
    at(c) = static_cast<MemberOf<Access>>(*v);
    return {};
  };
  r.value = [at](const DaemonConfig& c) {
    const auto v = at_const(at, c);
    if constexpr (std::is_same_v<std::decay_t<decltype(v)>, float>) {
      return json(decimal(v));
    } else {
      return json(static_cast<double>(v));
    }
  };
  return r;
}

template <typename Access>
Row boolean(const char* name, Access at, const char* doc, Reload when) {
  Row r = base(name, at, "", doc, when);
  r.type = "boolean";
  r.read = [at](const toml::node& n, DaemonConfig& c, std::uint32_t&) -> std::string {
    if (!n.is_boolean()) return "expected true or false";
    at(c) = n.as_boolean()->get();
    return {};
  };
  r.value = [at](const DaemonConfig& c) { return json(at_const(at, c)); };
  return r;
}

template <typename Access>
Row text(const char* name, Access at, const char* what, bool may_be_empty, const char* doc, Reload when) {
  Row r = base(name, at, "", doc, when);
  r.type = std::string("string, ") + what;
  const std::string expected = std::string("expected ") + what;
  r.read = [at, expected, may_be_empty](const toml::node& n, DaemonConfig& c, std::uint32_t&) -> std::string {
    if (!n.is_string() || (!may_be_empty && n.as_string()->get().empty())) return expected;
    at(c) = n.as_string()->get();
    return {};
  };
  r.value = [at](const DaemonConfig& c) { return json(at_const(at, c)); };
  return r;
}

// A string naming one of a few values.
template <typename Access, typename T = MemberOf<Access>>
Row choice(const char* name, Access at, std::vector<std::pair<std::string, T>> names, const char* doc, Reload when) {
  Row r = base(name, at, "", doc, when);
  std::string list;
  for (std::size_t i = 0; i < names.size(); ++i) {
    list += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i].first;
  }
  r.type = "string: " + list;
  r.read = [at, names, list](const toml::node& n, DaemonConfig& c, std::uint32_t&) -> std::string {
    if (n.is_string()) {
      for (const auto& [text, v] : names) {
        if (n.as_string()->get() == text) {
          at(c) = v;
          return {};
        }
      }
    }
    return "expected " + list;
  };
  r.value = [at, names](const DaemonConfig& c) {
    for (const auto& [text, v] : names) {
      if (at_const(at, c) == v) return json(text);
    }
    return json("?");
  };
  return r;
}

// An array of integers in [lo, hi]; `size` 0 means any non-zero length.
template <typename Access>
Row integers(const char* name, Access at, std::size_t size, std::int64_t lo, std::int64_t hi, const char* doc,
             Reload when) {
  Row r = base(name, at, "", doc, when);
  const std::string count = size > 0 ? std::to_string(size) + " integers" : "integers";
  const bool hex = lo >= 0x70 && hi <= 0x7f;
  const auto shown = [hex](std::int64_t v) {
    if (!hex) return std::to_string(v);
    char buffer[16];
    std::snprintf(buffer, sizeof buffer, "0x%llx", static_cast<unsigned long long>(v));
    return std::string(buffer);
  };
  r.hex = hex;
  r.type = "array of " + count + ", each " + shown(lo) + " to " + shown(hi);
  const std::string expected = "expected an array of " + count + ", each " + shown(lo) + " to " + shown(hi);
  r.read = [at, size, lo, hi, expected, shown](const toml::node& n, DaemonConfig& c,
                                               std::uint32_t& line) -> std::string {
    const toml::array* a = n.as_array();
    if (a == nullptr || a->empty() || (size > 0 && a->size() != size)) return expected;
    MemberOf<Access> out{};
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& item = *a->get(i);
      line = item.source().begin.line;
      if (!item.is_integer()) return expected;
      const std::int64_t v = item.as_integer()->get();
      if (v < lo || v > hi) {
        return expected + "; item " + std::to_string(i) + " is " + std::to_string(v) + " (" + shown(v) + ")";
      }
      using Item = std::decay_t<decltype(out[0])>;
      if constexpr (std::is_same_v<MemberOf<Access>, std::vector<int>>) {
        out.push_back(static_cast<Item>(v));
      } else {
        out[i] = static_cast<Item>(v);
      }
    }
    at(c) = out;
    line = n.source().begin.line;
    return {};
  };
  r.value = [at](const DaemonConfig& c) {
    json a = json::array();
    for (auto v : at_const(at, c)) a.push_back(static_cast<std::int64_t>(v));
    return a;
  };
  return r;
}

Row firing_groups() {
  Row r = base("devices.i2c.firing_groups", CORVID_AT(sonars.groups), "",
               "Sonars fired together, as arrays of positions: cones within a group must not overlap, every "
               "position is in exactly one group, and the groups fire one after another.",
               Reload::restart);
  r.type = "array of arrays of positions 0 to 7";
  r.read = [](const toml::node& n, DaemonConfig& c, std::uint32_t& line) -> std::string {
    const char* expected = "expected an array of arrays of sensor positions 0 to 7";
    const toml::array* a = n.as_array();
    if (a == nullptr) return expected;
    std::vector<std::vector<int>> groups;
    for (const auto& g : *a) {
      line = g.source().begin.line;
      const toml::array* positions = g.as_array();
      if (positions == nullptr) return expected;
      std::vector<int> group;
      for (const auto& p : *positions) {
        if (!p.is_integer() || p.as_integer()->get() < 0 || p.as_integer()->get() >= kSensorCount) return expected;
        group.push_back(static_cast<int>(p.as_integer()->get()));
      }
      groups.push_back(group);
    }
    c.sonars.groups = groups;
    line = n.source().begin.line;
    return {};
  };
  r.value = [](const DaemonConfig& c) {
    json a = json::array();
    for (const auto& g : c.sonars.groups) a.push_back(g);
    return a;
  };
  return r;
}

// The table. Rows of one TOML table stay together, in the order printed.
// To add a key: one row here, the member in DaemonConfig (or the core's
// struct it belongs to) with its default, and where `when` is not restart,
// the code that hands it to the thread that uses it (daemon.cpp).
const std::vector<Row>& rows() {
  static const std::vector<Row> table = [] {
    const Reload step = Reload::next_step, training = Reload::next_training, restart = Reload::restart;
    std::vector<Row> t;
    t.push_back(text("devices.i2c.bus", CORVID_AT(i2c_bus), "a device path like \"/dev/i2c-3\"", false,
                     "The I2C bus of the sonars: the Overo's expansion-header bus 3 (1.8 V, via a level shifter).",
                     restart));
    t.push_back(integers("devices.i2c.addresses", CORVID_AT(sonars.addresses), kSensorCount, srf02::kFirstAddress,
                         srf02::kLastAddress,
                         "The 7-bit address of the sonar at each position, clockwise from front-right: 0 "
                         "front-right, 1-2 right side, 3-4 back, 5-6 left side, 7 front-left. No two alike.",
                         restart));
    t.push_back(firing_groups());
    t.push_back(integer("devices.i2c.ranging_ms", CORVID_AT(sonars.ranging_ms), srf02::kMinRangingWaitMs, 1000, "ms",
                        "The wait after triggering a group before reading it: a ranging takes up to 65 ms.", restart));
    t.push_back(integer("devices.i2c.failures_before_failed", CORVID_AT(sonars.failures_before_failed), 1, 1000, "",
                        "Consecutive failed readings before a sonar is marked failed.", restart));
    t.push_back(integer("devices.i2c.reprobe_every_steps", CORVID_AT(sonars.reprobe_every_cycles), 1, kNoLimit, "",
                        "A failed sonar is asked again every this many steps.", restart));
    t.push_back(integer("devices.i2c.timeout_ms", CORVID_AT(i2c_timeout_ms), 10, 1000, "ms",
                        "How long one transfer may wait for a bus held low (the adapter's timeout, set in 10 ms "
                        "units).",
                        restart));

    t.push_back(text("devices.serial.port", CORVID_AT(serial.path), "a device path like \"/dev/ttyO0\"", false,
                     "The UART wired to the Sabertooth's S1 (never UART3, the console); \"unix:PATH\" is a motor "
                     "driver simulated behind a UNIX socket.",
                     restart));
    t.push_back(integer_of("devices.serial.baud", CORVID_AT(serial.baud), {2400, 9600, 19200, 38400}, "baud",
                           "The serial rate, as set on the Sabertooth's DIP switches.", restart));
    t.push_back(integer("devices.serial.sabertooth_address", CORVID_AT(sabertooth.address), sabertooth::kFirstAddress,
                        sabertooth::kLastAddress, "",
                        "The packetized serial address set by the Sabertooth's DIP switches 4-6.", restart));
    t.push_back(
        choice("devices.serial.protocol", CORVID_AT(sabertooth.protocol),
               std::vector<std::pair<std::string, SabertoothProtocol>>{{"packetized", SabertoothProtocol::packetized},
                                                                       {"simplified", SabertoothProtocol::simplified}},
               "The Sabertooth's serial protocol.", restart));
    t.push_back(boolean("devices.serial.mixed", CORVID_AT(sabertooth.mixed),
                        "Mixed mode: the Sabertooth mixes drive and turn itself (commands 8-11; packetized only).",
                        restart));
    t.push_back(boolean("devices.serial.autobaud", CORVID_AT(sabertooth.autobaud),
                        "Send 0xAA at start, for v1 units that detect the baud rate.", restart));
    t.push_back(number("devices.serial.timeout_s", CORVID_AT(sabertooth.serial_timeout_s), {0.0, false}, {12.7}, "s",
                       "The Sabertooth stops the tracks by itself when no command arrives within this time; it "
                       "must exceed one period.",
                       restart));
    t.push_back(integer("devices.serial.left_motor", CORVID_AT(sabertooth.left_motor), 1, 2, "",
                        "Which Sabertooth output drives the left track.", restart));
    t.push_back(number("devices.serial.deadband", CORVID_AT(sabertooth.deadband), {0.0}, {1.0, false},
                       "fraction of full power", "Track power below this is sent as zero.", step));
    t.push_back(number("devices.serial.max_power", CORVID_AT(sabertooth.max_power), {0.0, false}, {1.0},
                       "fraction of full power", "The power sent for a motor command of 1.", step));

    t.push_back(number("robot.forward_acceleration", CORVID_AT(planner.actions.forward_acceleration), {0.0, false},
                       {10.0}, "fraction of full speed per second",
                       "How much one action changes the forward speed (the real robot's value from the original "
                       "implementation).",
                       step));
    t.push_back(number("robot.turn_acceleration", CORVID_AT(planner.actions.turn_acceleration), {0.0, false}, {10.0},
                       "fraction of full speed per second", "How much one action changes the turning speed.", step));

    t.push_back(choice("controller.mode", CORVID_AT(mode),
                       std::vector<std::pair<std::string, ControlMode>>{{"explore", ControlMode::explore},
                                                                        {"goal", ControlMode::goal},
                                                                        {"curriculum", ControlMode::curriculum},
                                                                        {"paused", ControlMode::paused}},
                       "What the robot does: random exploration, pursue the goal, the thesis's curriculum, or "
                       "stand still with the sonars read.",
                       step));
    t.push_back(
        choice("controller.goal", CORVID_AT(goal),
               std::vector<std::pair<std::string, Goal>>{{"hold_distance", Goal::hold_distance},
                                                         {"maximize_distances", Goal::maximize_distances},
                                                         {"keep_forward_distance", Goal::keep_forward_distance}},
               "The goal pursued in goal mode.", step));
    t.push_back(number("controller.epsilon", CORVID_AT(epsilon), {0.0}, {1.0}, "probability",
                       "The probability of a random (still safety-governed) action in goal mode.", step));
    t.push_back(integer("controller.horizon", CORVID_AT(planner.depth), 1, kMaxPlanDepth, "steps",
                        "The planning depth: 2 is the thesis's 25 leaves.", step));
    t.push_back(integer("controller.period_ms", CORVID_AT(period_ms), 1, 2000, "ms",
                        "The loop period, the sonars' update interval; the actions' step and the frame gaps "
                        "training accepts follow it. It must exceed the firing groups' ranging time.",
                        restart));
    t.push_back(number("controller.stop_margin_m", CORVID_AT(planner.safety.stop_margin_m), {0.0}, {6.0}, "m",
                       "Safety governor: no advance closer than this to an obstacle ahead.", step));
    t.push_back(number("controller.side_offset_m", CORVID_AT(planner.safety.side_offset_m), {0.0}, {6.0}, "m",
                       "Side sensors see beside the path: they count as this much farther away.", step));
    t.push_back(number("controller.slow_down_m", CORVID_AT(planner.safety.slow_down_m), {0.0}, {6.0}, "m",
                       "Below this distance the robot creeps at most slow_speed.", step));
    t.push_back(number("controller.slow_speed", CORVID_AT(planner.safety.slow_speed), {0.0}, {1.0},
                       "fraction of full speed", "The creeping speed near obstacles.", step));
    t.push_back(number("controller.hold_distance_m", CORVID_AT(planner.rewards.hold_distance_m), {0.0, false}, {6.0},
                       "m", "The hold-distance goal's target for the nearest obstacle.", step));
    t.push_back(number("controller.forward_distance_m", CORVID_AT(planner.rewards.forward_distance_m), {0.0, false},
                       {6.0}, "m", "The keep-forward-distance goal's target for the two front sonars.", step));

    t.push_back(number("safety.no_echo_hold_s", CORVID_AT(planner.safety.no_echo_hold_s), {0.0}, {60.0}, "s",
                       "A sonar hearing no echo may face open space or a wall at a glancing angle: its last "
                       "reading is held, moved by the robot's own motion, for this long before the silence "
                       "counts as far.",
                       step));

    t.push_back(number("planner.spread_penalty", CORVID_AT(planner.spread_penalty), {0.0}, {100.0},
                       "reward per metre of spread",
                       "With an ensemble (learning.ensemble_members > 1), each leaf of the search scores its "
                       "reward less this times the members' spread (their standard deviation of the predicted "
                       "distances, averaged over the sonars): the robot avoids what its model does not know. 0 "
                       "plans on the members' mean alone; one model has no spread.",
                       step));

    t.push_back(integer("curriculum.explore_steps", CORVID_AT(curriculum.explore_steps), 0, kNoLimit, "steps",
                        "The thesis's schedule: random exploration for the first this many steps.", step));
    t.push_back(number("curriculum.epsilon", CORVID_AT(curriculum.epsilon), {0.0}, {1.0}, "probability",
                       "After exploring, the share of random actions.", step));
    t.push_back(integer("curriculum.goal_every_steps", CORVID_AT(curriculum.goal_every_steps), 1, kNoLimit, "steps",
                        "After exploring, a goal is redrawn every this many steps.", step));

    t.push_back(integers("learning.hidden_sizes", CORVID_AT(learning.hidden_sizes), 0, kMinHidden, kMaxHidden,
                         "Model selection: the hidden-layer sizes tried.", training));
    t.push_back(integer("learning.restarts", CORVID_AT(learning.restarts), 1, 100, "",
                        "Model selection: trainings from new random weights per hidden size.", training));
    t.push_back(integer("learning.max_iterations", CORVID_AT(learning.max_iterations), 1, kNoLimit, "",
                        "The most RPROP iterations of one training.", training));
    t.push_back(integer("learning.train_every_frames", CORVID_AT(learning.train_every_frames), 1, kNoLimit, "frames",
                        "Train when this many new frames have arrived.", training));
    t.push_back(integer("learning.verify_pairs", CORVID_AT(learning.verify_pairs), 10, kNoLimit, "pairs",
                        "The newest pairs are held out to verify a candidate: it must beat the current model's "
                        "direction accuracy on them.",
                        training));
    t.push_back(integer("learning.min_pairs", CORVID_AT(learning.min_pairs), 20, kNoLimit, "pairs",
                        "With fewer usable training pairs than this, do not train yet.", training));
    t.push_back(integer("learning.max_frames", CORVID_AT(learning.max_frames), 30, kNoLimit, "frames",
                        "Train on about the newest this many frames of the log: bounds the trainer's memory "
                        "(about 120 bytes a pair) whatever the log has grown to. At least min_pairs + "
                        "verify_pairs.",
                        training));
    t.push_back(integer("learning.ensemble_members", CORVID_AT(learning.ensemble_members), 1, kMaxEnsemble, "",
                        "Beyond the thesis: after model selection, train this many networks of the chosen size "
                        "(the chosen one and the rest on bootstrap resamples) and plan on their mean. 1 is the "
                        "thesis's one model. Each extra member costs one training of the chosen size and one "
                        "more forward pass per node of the search.",
                        training));

    t.push_back(
        choice("logging.level", CORVID_AT(log_level),
               std::vector<std::pair<std::string, std::string>>{
                   {"trace", "trace"}, {"debug", "debug"}, {"info", "info"}, {"warn", "warn"}, {"error", "error"}},
               "The least severe message logged.", Reload::at_once));
    t.push_back(text("logging.state_directory", CORVID_AT(state_directory), "a directory path", false,
                     "The experience log and the models live here (systemd's StateDirectory); --state-dir "
                     "replaces it.",
                     restart));
    t.push_back(integer("logging.log_cap_mib", CORVID_AT(log_cap_mib), 2, 1 << 20, "MiB",
                        "The experience log's cap: the oldest segments are deleted past it.", restart));

    t.push_back(text("control.socket", CORVID_AT(socket), "a socket path", false,
                     "The UNIX socket for corvidctl, one JSON object per line each way; --socket replaces it.",
                     restart));
    t.push_back(text("control.socket_group", CORVID_AT(socket_group), "a group name, or \"\"", true,
                     "The group given access to the socket (mode 0660); \"\" keeps the default group.", restart));

    t.push_back(integer("realtime.priority", CORVID_AT(priority), 0, 99, "",
                        "The loop's SCHED_FIFO priority when permitted; 0 does not ask for it.", restart));
    t.push_back(
        boolean("realtime.lock_memory", CORVID_AT(lock_memory), "Lock memory so the loop never page-faults.", restart));
    return t;
  }();
  return table;
}

std::size_t row_index(const std::string& name) {
  const auto& t = rows();
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (name == t[i].name) return i;
  }
  return t.size();
}

std::string table_of(const std::string& name) {
  return name.substr(0, name.rfind('.'));
}
std::string key_of(const std::string& name) {
  return name.substr(name.rfind('.') + 1);
}

// Errors found while reading, each at its line (0: not in the file).
struct Problems {
  std::string source;
  std::vector<std::pair<std::uint32_t, std::string>> list;
  void add(std::uint32_t line, const std::string& key, const std::string& what) {
    list.emplace_back(line, key + ": " + what);
  }
  bool empty() const { return list.empty(); }
  // All of them, in the file's order, one a line.
  std::string text() {
    std::stable_sort(list.begin(), list.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    std::string out;
    for (const auto& [line, what] : list) {
      out += (out.empty() ? "" : "\n") + source + ":" + (line > 0 ? std::to_string(line) + ":" : "") + " " + what;
    }
    return out;
  }
};

// Values that follow from others.
void derive(DaemonConfig& c) {
  c.planner.step_ms = c.period_ms;
  // One action is one period's worth of acceleration, whatever the period.
  c.planner.actions.step_s = static_cast<float>(c.period_ms) / 1000.0F;
}

// Checks across keys, each blaming one key; `lines` has each row's line.
void check_together(const DaemonConfig& c, const std::vector<std::uint32_t>& lines, Problems& p) {
  auto line_of = [&](const char* name) { return lines[row_index(name)]; };
  const int group_time = c.sonars.ranging_ms * static_cast<int>(c.sonars.groups.size());
  if (c.period_ms <= group_time) {
    p.add(line_of("controller.period_ms"), "controller.period_ms",
          "expected more than the firing groups' " + std::to_string(group_time) + " ms");
  }
  if (!(c.sabertooth.serial_timeout_s * 1000.0 > c.period_ms)) {
    p.add(line_of("devices.serial.timeout_s"), "devices.serial.timeout_s",
          "expected more than one period (" + std::to_string(c.period_ms) + " ms)");
  }
  if (c.learning.max_frames < c.learning.min_pairs + c.learning.verify_pairs) {
    p.add(line_of("learning.max_frames"), "learning.max_frames",
          "expected at least min_pairs + verify_pairs (" +
              std::to_string(c.learning.min_pairs + c.learning.verify_pairs) + ")");
  }
  // The drivers' own checks, each pinned on the key of the member at fault.
  auto blame = [&](const void* member, const std::string& why) {
    const auto& t = rows();
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i].member(c) == member) {
        p.add(lines[i], t[i].name, why);
        return;
      }
    }
    p.add(0, "devices", why);  // a member no key sets: a bug, said anyway
  };
  const void* field = nullptr;
  if (const std::string why = validate(c.sonars, &field); !why.empty()) blame(field, why);
  if (const std::string why = validate(c.sabertooth, &field); !why.empty()) blame(field, why);
}

// Every key in the file must be one of the table's: a typo is an error.
void unknown_keys(const toml::table& t, const std::string& prefix, Problems& p) {
  for (const auto& [k, v] : t) {
    const std::string path = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    const bool is_key = row_index(path) < rows().size();
    const bool has_keys_below = std::any_of(
        rows().begin(), rows().end(), [&](const Row& r) { return std::string(r.name).rfind(path + ".", 0) == 0; });
    if (v.is_table() && has_keys_below) {
      unknown_keys(*v.as_table(), path, p);
    } else if (has_keys_below) {
      p.add(v.source().begin.line, path, "expected a table [" + path + "]");
    } else if (!is_key) {
      p.add(v.source().begin.line, path, "unknown key");
    }
  }
}

// A string as TOML writes it.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (u < 0x20 || u == 0x7f) {
      char buffer[8];
      std::snprintf(buffer, sizeof buffer, "\\u%04x", u);
      out += buffer;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string toml_text(const json& v, bool hex) {
  switch (v.type()) {
    case json::value_t::boolean: return v.get<bool>() ? "true" : "false";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned: {
      if (!hex) return std::to_string(v.get<std::int64_t>());
      char buffer[24];
      std::snprintf(buffer, sizeof buffer, "0x%llx", static_cast<unsigned long long>(v.get<std::int64_t>()));
      return buffer;
    }
    case json::value_t::number_float: return number_text(v.get<double>());
    case json::value_t::string: return quoted(v.get<std::string>());
    case json::value_t::array: {
      std::string out = "[";
      for (std::size_t i = 0; i < v.size(); ++i) out += (i == 0 ? "" : ", ") + toml_text(v[i], hex);
      return out + "]";
    }
    default: return "?";
  }
}

KeyOrigin origin_of(const DaemonConfig& c, std::size_t row) {
  return row < c.origins.size() ? c.origins[row] : KeyOrigin::file;
}

}  // namespace

void apply_overrides(DaemonConfig& c, const ConfigOverrides& o) {
  c.origins.resize(rows().size(), KeyOrigin::file);
  if (!o.state_directory.empty()) {
    c.state_directory = o.state_directory;
    c.origins[row_index("logging.state_directory")] = KeyOrigin::command_line;
  }
  if (!o.socket.empty()) {
    c.socket = o.socket;
    c.origins[row_index("control.socket")] = KeyOrigin::command_line;
  }
}

Result<DaemonConfig> parse_config(const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    return Error{source + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description())};
  }
  DaemonConfig c;
  c.source = source;
  const auto& t = rows();
  c.origins.assign(t.size(), KeyOrigin::default_value);
  std::vector<std::uint32_t> lines(t.size(), 0);
  Problems problems{source, {}};
  for (std::size_t i = 0; i < t.size(); ++i) {
    const toml::node* node = root.at_path(t[i].name).node();
    if (node == nullptr) continue;  // absent: the default stays
    std::uint32_t line = node->source().begin.line;
    lines[i] = line;
    c.origins[i] = KeyOrigin::file;
    if (const std::string why = t[i].read(*node, c, line); !why.empty()) problems.add(line, t[i].name, why);
  }
  unknown_keys(root, "", problems);
  if (problems.empty()) {
    derive(c);
    check_together(c, lines, problems);
  }
  if (!problems.empty()) return Error{problems.text()};
  return c;
}

FilterParams training_filter(const DaemonConfig& c) {
  FilterParams f;
  // The thesis's 250-350 ms at its 300 ms period: within a sixth of it.
  f.min_step_ms = c.period_ms - c.period_ms / 6;
  f.max_step_ms = c.period_ms + c.period_ms / 6;
  return f;
}

Result<DaemonConfig> load_config(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Error{path + ": cannot open the configuration file: " + std::strerror(errno)};
  std::string text;
  char buffer[4096];
  // A configuration is a few KiB; this bound keeps a wrong path (a device,
  // a huge file) from being read for ever.
  constexpr std::size_t kMaxBytes = 1U << 20U;
  while (true) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      ::close(fd);
      return Error{path + ": cannot read the configuration file: " + std::strerror(error)};
    }
    if (n == 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
    if (text.size() > kMaxBytes) {
      ::close(fd);
      return Error{path + ": not a configuration file: larger than 1 MiB"};
    }
  }
  ::close(fd);
  return parse_config(text, path);
}

std::string describe(const DaemonConfig& c) {
  std::ostringstream o;
  // Loadable as it is: `corvidd --check-config` output can become a file.
  o << "# effective configuration from " << c.source << "\n";
  std::string table;
  const auto& t = rows();
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (table_of(t[i].name) != table) {
      table = table_of(t[i].name);
      o << (i == 0 ? "" : "\n") << "[" << table << "]\n";
    }
    o << key_of(t[i].name) << " = " << toml_text(t[i].value(c), t[i].hex);
    switch (origin_of(c, i)) {
      case KeyOrigin::file: break;
      case KeyOrigin::default_value: o << "  # default"; break;
      case KeyOrigin::command_line: o << "  # command line"; break;
    }
    o << "\n";
  }
  return o.str();
}

json config_json(const DaemonConfig& c) {
  json j = json::object();
  for (const Row& r : rows()) j[r.name] = r.value(c);
  return j;
}

std::vector<KeyChange> config_keys() {
  std::vector<KeyChange> out;
  for (const Row& r : rows()) out.push_back({r.name, r.when});
  return out;
}

std::vector<KeyChange> changed_keys(const DaemonConfig& a, const DaemonConfig& b) {
  std::vector<KeyChange> out;
  for (const Row& r : rows()) {
    if (r.value(a) != r.value(b)) out.push_back({r.name, r.when});
  }
  return out;
}

std::vector<std::string> restart_required(const DaemonConfig& a, const DaemonConfig& b) {
  std::vector<std::string> keys;
  for (const KeyChange& k : changed_keys(a, b)) {
    if (k.when == Reload::restart) keys.push_back(k.key);
  }
  return keys;
}

Result<DaemonConfig> merge_reloadable(const DaemonConfig& running, const DaemonConfig& next) {
  DaemonConfig merged = running;
  const auto& t = rows();
  merged.origins.resize(t.size(), KeyOrigin::file);
  std::vector<std::uint32_t> lines(t.size(), 0);
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i].when == Reload::restart) continue;
    t[i].copy(next, merged);
    merged.origins[i] = origin_of(next, i);
  }
  derive(merged);
  Problems problems{next.source, {}};
  check_together(merged, lines, problems);
  if (!problems.empty()) {
    return Error{"with the keys that need a restart kept as they run: " + problems.text()};
  }
  return merged;
}

namespace {

// scdoc treats these as markup.
std::string scdoc_escaped(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '_' || ch == '*' || ch == '\\' || ch == '`') out += '\\';
    out += ch;
  }
  return out;
}

}  // namespace

std::string config_reference() {
  std::ostringstream o;
  o << "corvid.toml(5)\n\n"
       "# NAME\n\n"
       "corvid.toml - the configuration of corvidd, the corvid robot controller\n\n"
       "# SYNOPSIS\n\n"
       "_/etc/corvid/corvid.toml_\n\n"
       "# DESCRIPTION\n\n"
       "corvidd(8) reads its configuration from a TOML file, by default /etc/corvid/corvid.toml "
       "(*--config* names another). Every key may be omitted and then takes the default listed below, "
       "so a file written for an earlier release still loads. A key that is not listed here, a value of "
       "the wrong type or out of its range is an error naming the file, the line and the key; "
       "*corvidd --check-config* _FILE_ checks a file without starting anything and prints the "
       "effective configuration, keys not set in the file marked *# default*.\n\n"
       "# RELOAD\n\n"
       "*systemctl reload corvid* (SIGHUP) or *corvidctl reload* reads the file again and compares it "
       "with the configuration in effect, the command line's *--state-dir* and *--socket* applied to "
       "both. Each changed key is either applied - at the next step of the control loop, when the next "
       "training starts, or at once, as listed for it - or, if it needs a restart, refused by name "
       "with its running value kept; the log and corvidctl's reply list both. A file that does not "
       "load is refused whole.\n\n"
       "# KEYS\n";
  std::string table;
  for (const Row& r : rows()) {
    if (table_of(r.name) != table) {
      table = table_of(r.name);
      o << "\n## [" << scdoc_escaped(table) << "]\n";
    }
    o << "\n*" << scdoc_escaped(key_of(r.name)) << "* = " << scdoc_escaped(toml_text(r.value(DaemonConfig{}), r.hex))
      << "\n";
    o << "\t" << scdoc_escaped(r.doc) << "\n\n";
    o << "\tType: " << scdoc_escaped(r.type) << (std::strlen(r.units) > 0 ? "; unit: " : "") << scdoc_escaped(r.units)
      << ". Reload: " << to_string(r.when) << ".\n";
  }
  o << "\n# FILES\n\n"
       "_/etc/corvid/corvid.toml_\n"
       "\tThe installed configuration (a conffile: edits survive upgrades).\n\n"
       "# SEE ALSO\n\n"
       "*corvidd*(8), *corvidctl*(1), *systemd.service*(5)\n";
  return o.str();
}

}  // namespace corvid
