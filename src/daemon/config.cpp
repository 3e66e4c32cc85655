#include "config.hpp"

#include <toml++/toml.h>

#include <charconv>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

namespace corvid {
namespace {

class Reader {
 public:
  Reader(const toml::table& root, std::string source) : root_(root), source_(std::move(source)) {}

  const std::string& error() const { return error_; }
  bool ok() const { return error_.empty(); }

  const toml::table* table(const std::string& path) {
    const toml::table* t = root_.at_path(path).as_table();
    if (t == nullptr && ok()) fail(1, path, "missing table [" + path + "]");
    if (t != nullptr) used_[path];
    return t;
  }

  template <typename T>
  T get(const std::string& path, const char* key, const char* expected) {
    const toml::table* t = table(path);
    if (t == nullptr) return T{};
    used_[path].insert(key);
    const toml::node* node = t->get(key);
    if (node == nullptr) {
      fail(t->source().begin.line, path + "." + key, std::string("missing key (expected ") + expected + ")");
      return T{};
    }
    if constexpr (std::is_same_v<T, double>) {
      if (auto v = node->value<double>()) return *v;  // integers are accepted for floats
    } else if constexpr (std::is_same_v<T, std::int64_t>) {
      if (node->is_integer()) return node->as_integer()->get();
    } else if constexpr (std::is_same_v<T, bool>) {
      if (node->is_boolean()) return node->as_boolean()->get();
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (node->is_string()) return node->as_string()->get();
    }
    fail(node->source().begin.line, path + "." + key, std::string("expected ") + expected);
    return T{};
  }

  // A key added after the first release: absent means `fallback`, so an
  // older file still loads.
  std::int64_t integer_or(const std::string& path, const char* key, const char* expected, std::int64_t fallback) {
    const toml::table* t = table(path);
    if (t == nullptr || t->get(key) == nullptr) {
      used_[path].insert(key);
      return fallback;
    }
    return get<std::int64_t>(path, key, expected);
  }

  std::vector<std::int64_t> integers(const std::string& path, const char* key, const char* expected) {
    std::vector<std::int64_t> out;
    const toml::table* t = table(path);
    if (t == nullptr) return out;
    used_[path].insert(key);
    const toml::node* node = t->get(key);
    if (node == nullptr) {
      fail(t->source().begin.line, path + "." + key, std::string("missing key (expected ") + expected + ")");
      return out;
    }
    const toml::array* a = node->as_array();
    if (a == nullptr) {
      fail(node->source().begin.line, path + "." + key, std::string("expected ") + expected);
      return out;
    }
    for (const auto& item : *a) {
      if (!item.is_integer()) {
        fail(item.source().begin.line, path + "." + key, std::string("expected ") + expected);
        return {};
      }
      out.push_back(item.as_integer()->get());
    }
    return out;
  }

  const toml::array* array(const std::string& path, const char* key, const char* expected) {
    const toml::table* t = table(path);
    if (t == nullptr) return nullptr;
    used_[path].insert(key);
    const toml::node* node = t->get(key);
    if (node == nullptr || !node->is_array()) {
      fail(node != nullptr ? node->source().begin.line : t->source().begin.line, path + "." + key,
           std::string(node == nullptr ? "missing key (expected " : "expected ") + expected + (node ? "" : ")"));
      return nullptr;
    }
    return node->as_array();
  }

  // Range checks on a value already read.
  void check(bool good, const std::string& path, const char* key, const std::string& expected) {
    if (good || !ok()) return;
    const toml::table* t = root_.at_path(path).as_table();
    const toml::node* node = t != nullptr ? t->get(key) : nullptr;
    fail(node != nullptr ? node->source().begin.line : 1, path + "." + key, expected);
  }

  // Every key present must have been read: a typo is an error.
  void unknown_keys() {
    std::function<void(const toml::table&, const std::string&)> walk = [&](const toml::table& t,
                                                                           const std::string& prefix) {
      for (const auto& [k, v] : t) {
        const std::string path = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
        if (v.is_table() && (used_.count(path) > 0 || has_used_below(path))) {
          walk(*v.as_table(), path);
        } else if (used_.count(prefix) == 0 || used_[prefix].count(std::string(k.str())) == 0) {
          fail(v.source().begin.line, path, "unknown key");
          return;
        }
      }
    };
    if (ok()) walk(root_, "");
  }

 private:
  bool has_used_below(const std::string& path) const {
    for (const auto& [p, keys] : used_) {
      if (p.rfind(path + ".", 0) == 0) return true;
    }
    return false;
  }
  void fail(std::uint32_t line, const std::string& key, const std::string& what) {
    if (ok()) error_ = source_ + ":" + std::to_string(line) + ": " + key + ": " + what;
  }

  const toml::table& root_;
  std::string source_;
  std::string error_;
  std::map<std::string, std::set<std::string>> used_;
};

}  // namespace

std::optional<ControlMode> mode_from_string(const std::string& name) {
  for (ControlMode m : {ControlMode::explore, ControlMode::goal, ControlMode::curriculum, ControlMode::paused}) {
    if (name == to_string(m)) return m;
  }
  return std::nullopt;
}

Result<DaemonConfig> parse_config(const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    return Error{source + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description())};
  }
  Reader r(root, source);
  DaemonConfig c;
  c.source = source;

  const std::string i2c = "devices.i2c";
  c.i2c_bus = r.get<std::string>(i2c, "bus", "a device path like \"/dev/i2c-3\"");
  const auto addresses = r.integers(i2c, "addresses", "an array of 8 integers 0x70..0x7f");
  r.check(addresses.size() == kSensorCount, i2c, "addresses", "expected an array of 8 integers 0x70..0x7f");
  for (std::size_t i = 0; i < addresses.size() && i < kSensorCount; ++i) {
    // Checked before narrowing: 0x170 must not pass as 0x70.
    r.check(
        addresses[i] >= srf02::kFirstAddress && addresses[i] <= srf02::kLastAddress, i2c, "addresses",
        "sonar " + std::to_string(i) + ": address " + std::to_string(addresses[i]) + " is outside 0x70..0x7f (7-bit)");
    c.sonars.addresses[i] = static_cast<std::uint8_t>(addresses[i]);
  }
  c.sonars.groups.clear();
  if (const toml::array* groups = r.array(i2c, "firing_groups", "an array of arrays of sensor positions")) {
    for (const auto& g : *groups) {
      std::vector<int> group;
      const toml::array* a = g.as_array();
      r.check(a != nullptr, i2c, "firing_groups", "expected an array of arrays of sensor positions");
      if (a == nullptr) break;
      for (const auto& p : *a) group.push_back(static_cast<int>(p.value_or<std::int64_t>(-1)));
      c.sonars.groups.push_back(group);
    }
  }
  c.sonars.ranging_ms = static_cast<int>(r.get<std::int64_t>(i2c, "ranging_ms", "an integer (ms)"));
  c.sonars.failures_before_failed = static_cast<int>(r.get<std::int64_t>(i2c, "failures_before_failed", "an integer"));
  c.sonars.reprobe_every_cycles = static_cast<int>(r.get<std::int64_t>(i2c, "reprobe_every_steps", "an integer"));
  const std::int64_t timeout_ms = r.integer_or(i2c, "timeout_ms", "an integer (ms)", LinuxI2cBus::kDefaultTimeoutMs);
  r.check(timeout_ms >= 10 && timeout_ms <= 1000, i2c, "timeout_ms", "expected an integer 10..1000 (ms)");
  c.i2c_timeout_ms = static_cast<int>(timeout_ms);
  if (r.ok()) {
    const std::string why = validate(c.sonars);
    r.check(why.empty(), i2c, "addresses", why);
  }

  const std::string serial = "devices.serial";
  c.serial.path = r.get<std::string>(serial, "port", "a device path like \"/dev/ttyO0\"");
  c.serial.baud = static_cast<int>(r.get<std::int64_t>(serial, "baud", "an integer (2400, 9600, 19200, 38400)"));
  r.check(c.serial.baud == 2400 || c.serial.baud == 9600 || c.serial.baud == 19200 || c.serial.baud == 38400, serial,
          "baud", "expected one of the Sabertooth's rates: 2400, 9600, 19200, 38400");
  const std::int64_t sabertooth_address = r.get<std::int64_t>(serial, "sabertooth_address", "128..135");
  // Checked before narrowing: 384 must not pass as 128.
  r.check(sabertooth_address >= sabertooth::kFirstAddress && sabertooth_address <= sabertooth::kLastAddress, serial,
          "sabertooth_address", "expected 128..135 (DIP switches 4-6)");
  c.sabertooth.address = static_cast<std::uint8_t>(sabertooth_address);
  const std::string protocol = r.get<std::string>(serial, "protocol", "\"packetized\" or \"simplified\"");
  r.check(protocol == "packetized" || protocol == "simplified", serial, "protocol",
          "expected \"packetized\" or \"simplified\"");
  c.sabertooth.protocol = protocol == "simplified" ? SabertoothProtocol::simplified : SabertoothProtocol::packetized;
  c.sabertooth.mixed = r.get<bool>(serial, "mixed", "true or false");
  c.sabertooth.autobaud = r.get<bool>(serial, "autobaud", "true or false");
  c.sabertooth.serial_timeout_s = r.get<double>(serial, "timeout_s", "seconds");
  c.sabertooth.left_motor = static_cast<int>(r.get<std::int64_t>(serial, "left_motor", "1 or 2"));
  c.sabertooth.deadband = static_cast<float>(r.get<double>(serial, "deadband", "a fraction"));
  c.sabertooth.max_power = static_cast<float>(r.get<double>(serial, "max_power", "a fraction"));
  if (r.ok()) {
    const std::string why = validate(c.sabertooth);
    r.check(why.empty(), serial, "sabertooth_address", why);
  }

  c.planner.actions.forward_acceleration =
      static_cast<float>(r.get<double>("robot", "forward_acceleration", "a fraction of full speed per second"));
  c.planner.actions.turn_acceleration =
      static_cast<float>(r.get<double>("robot", "turn_acceleration", "a fraction of full speed per second"));
  r.check(c.planner.actions.forward_acceleration > 0.0F && c.planner.actions.turn_acceleration > 0.0F, "robot",
          "forward_acceleration", "expected positive accelerations");

  const std::string ctl = "controller";
  const auto mode = mode_from_string(r.get<std::string>(ctl, "mode", "explore, goal, curriculum or paused"));
  r.check(mode.has_value(), ctl, "mode", "expected explore, goal, curriculum or paused");
  c.mode = mode.value_or(ControlMode::paused);
  const auto goal =
      goal_from_string(r.get<std::string>(ctl, "goal", "hold_distance, maximize_distances or keep_forward_distance"));
  r.check(goal.has_value(), ctl, "goal", "expected hold_distance, maximize_distances or keep_forward_distance");
  c.goal = goal.value_or(Goal::hold_distance);
  c.epsilon = static_cast<float>(r.get<double>(ctl, "epsilon", "a probability"));
  r.check(c.epsilon >= 0.0F && c.epsilon <= 1.0F, ctl, "epsilon", "expected a probability in [0, 1]");
  c.planner.depth = static_cast<int>(r.get<std::int64_t>(ctl, "horizon", "an integer 1..4"));
  r.check(c.planner.depth >= 1 && c.planner.depth <= kMaxPlanDepth, ctl, "horizon", "expected an integer 1..4");
  c.period_ms = static_cast<int>(r.get<std::int64_t>(ctl, "period_ms", "an integer (ms)"));
  c.planner.step_ms = c.period_ms;
  // One action is one period's worth of acceleration, whatever the period.
  c.planner.actions.step_s = static_cast<float>(c.period_ms) / 1000.0F;
  c.planner.safety.stop_margin_m = static_cast<float>(r.get<double>(ctl, "stop_margin_m", "metres"));
  c.planner.safety.side_offset_m = static_cast<float>(r.get<double>(ctl, "side_offset_m", "metres"));
  c.planner.safety.slow_down_m = static_cast<float>(r.get<double>(ctl, "slow_down_m", "metres"));
  c.planner.safety.slow_speed = static_cast<float>(r.get<double>(ctl, "slow_speed", "a fraction of full speed"));
  c.planner.rewards.hold_distance_m = static_cast<float>(r.get<double>(ctl, "hold_distance_m", "metres"));
  c.planner.rewards.forward_distance_m = static_cast<float>(r.get<double>(ctl, "forward_distance_m", "metres"));
  if (r.ok()) {
    const int group_time = c.sonars.ranging_ms * static_cast<int>(c.sonars.groups.size());
    r.check(c.period_ms > group_time && c.period_ms <= 2000, ctl, "period_ms",
            "expected more than the firing groups' " + std::to_string(group_time) + " ms and at most 2000");
    r.check(c.sabertooth.serial_timeout_s * 1000.0 > c.period_ms, serial, "timeout_s",
            "expected more than one period (" + std::to_string(c.period_ms) + " ms)");
  }

  c.curriculum.explore_steps = static_cast<int>(r.get<std::int64_t>("curriculum", "explore_steps", "an integer"));
  c.curriculum.epsilon = static_cast<float>(r.get<double>("curriculum", "epsilon", "a probability"));
  c.curriculum.goal_every_steps = static_cast<int>(r.get<std::int64_t>("curriculum", "goal_every_steps", "an integer"));
  r.check(c.curriculum.goal_every_steps > 0, "curriculum", "goal_every_steps", "expected a positive integer");

  const std::string learn = "learning";
  for (auto h : r.integers(learn, "hidden_sizes", "an array of integers 1..16")) {
    c.learning.hidden_sizes.push_back(static_cast<int>(h));
    r.check(ForwardModel::valid_hidden(static_cast<int>(h)), learn, "hidden_sizes", "expected integers 1..16");
  }
  r.check(!c.learning.hidden_sizes.empty(), learn, "hidden_sizes", "expected at least one hidden size");
  c.learning.restarts = static_cast<int>(r.get<std::int64_t>(learn, "restarts", "an integer"));
  c.learning.max_iterations = static_cast<int>(r.get<std::int64_t>(learn, "max_iterations", "an integer"));
  c.learning.train_every_frames = static_cast<int>(r.get<std::int64_t>(learn, "train_every_frames", "an integer"));
  c.learning.verify_pairs = static_cast<int>(r.get<std::int64_t>(learn, "verify_pairs", "an integer"));
  c.learning.min_pairs = static_cast<int>(r.get<std::int64_t>(learn, "min_pairs", "an integer"));
  c.learning.max_frames = static_cast<int>(r.get<std::int64_t>(learn, "max_frames", "an integer"));
  r.check(c.learning.max_frames >= c.learning.min_pairs + c.learning.verify_pairs, learn, "max_frames",
          "expected at least min_pairs + verify_pairs");
  r.check(c.learning.restarts >= 1 && c.learning.max_iterations >= 1 && c.learning.train_every_frames >= 1 &&
              c.learning.verify_pairs >= 10 && c.learning.min_pairs >= 20,
          learn, "restarts",
          "expected restarts, max_iterations, train_every_frames >= 1, verify_pairs >= 10, min_pairs >= 20");

  c.log_level = r.get<std::string>("logging", "level", "trace, debug, info, warn or error");
  r.check(std::set<std::string>{"trace", "debug", "info", "warn", "error"}.count(c.log_level) == 1, "logging", "level",
          "expected trace, debug, info, warn or error");
  c.state_directory = r.get<std::string>("logging", "state_directory", "a directory path");
  c.log_cap_mib = static_cast<int>(r.get<std::int64_t>("logging", "log_cap_mib", "an integer (MiB)"));
  r.check(c.log_cap_mib >= 2, "logging", "log_cap_mib", "expected at least 2 MiB");

  c.socket = r.get<std::string>("control", "socket", "a socket path");
  c.socket_group = r.get<std::string>("control", "socket_group", "a group name or \"\"");
  c.priority = static_cast<int>(r.get<std::int64_t>("realtime", "priority", "an integer 0..99"));
  r.check(c.priority >= 0 && c.priority <= 99, "realtime", "priority", "expected an integer 0..99");
  c.lock_memory = r.get<bool>("realtime", "lock_memory", "true or false");

  r.unknown_keys();
  if (!r.ok()) return Error{r.error()};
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
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open configuration file"};
  std::stringstream text;
  text << in.rdbuf();
  return parse_config(text.str(), path);
}

namespace {

// The shortest decimal that reads back as the same float: 0.3, not
// 0.30000001192092896.
double decimal(float v) {
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
  return std::strtod(std::string(buffer, end).c_str(), nullptr);
}

template <typename Container>
toml::array integers(const Container& values) {
  toml::array a;
  for (const auto& v : values) a.push_back(static_cast<std::int64_t>(v));
  return a;
}

}  // namespace

std::string describe(const DaemonConfig& c) {
  toml::array groups;
  for (const auto& g : c.sonars.groups) groups.push_back(integers(g));
  const toml::table i2c{{"bus", c.i2c_bus},
                        {"addresses", integers(c.sonars.addresses)},
                        {"firing_groups", groups},
                        {"ranging_ms", c.sonars.ranging_ms},
                        {"failures_before_failed", c.sonars.failures_before_failed},
                        {"reprobe_every_steps", c.sonars.reprobe_every_cycles},
                        {"timeout_ms", c.i2c_timeout_ms}};
  const toml::table serial{
      {"port", c.serial.path},
      {"baud", c.serial.baud},
      {"sabertooth_address", static_cast<int>(c.sabertooth.address)},
      {"protocol", c.sabertooth.protocol == SabertoothProtocol::simplified ? "simplified" : "packetized"},
      {"mixed", c.sabertooth.mixed},
      {"autobaud", c.sabertooth.autobaud},
      {"timeout_s", c.sabertooth.serial_timeout_s},
      {"left_motor", c.sabertooth.left_motor},
      {"deadband", decimal(c.sabertooth.deadband)},
      {"max_power", decimal(c.sabertooth.max_power)}};
  const toml::table root{
      {"devices", toml::table{{"i2c", i2c}, {"serial", serial}}},
      {"robot", toml::table{{"forward_acceleration", decimal(c.planner.actions.forward_acceleration)},
                            {"turn_acceleration", decimal(c.planner.actions.turn_acceleration)}}},
      {"controller", toml::table{{"mode", to_string(c.mode)},
                                 {"goal", to_string(c.goal)},
                                 {"epsilon", decimal(c.epsilon)},
                                 {"horizon", c.planner.depth},
                                 {"period_ms", c.period_ms},
                                 {"stop_margin_m", decimal(c.planner.safety.stop_margin_m)},
                                 {"side_offset_m", decimal(c.planner.safety.side_offset_m)},
                                 {"slow_down_m", decimal(c.planner.safety.slow_down_m)},
                                 {"slow_speed", decimal(c.planner.safety.slow_speed)},
                                 {"hold_distance_m", decimal(c.planner.rewards.hold_distance_m)},
                                 {"forward_distance_m", decimal(c.planner.rewards.forward_distance_m)}}},
      {"curriculum", toml::table{{"explore_steps", c.curriculum.explore_steps},
                                 {"epsilon", decimal(c.curriculum.epsilon)},
                                 {"goal_every_steps", c.curriculum.goal_every_steps}}},
      {"learning", toml::table{{"hidden_sizes", integers(c.learning.hidden_sizes)},
                               {"restarts", c.learning.restarts},
                               {"max_iterations", c.learning.max_iterations},
                               {"train_every_frames", c.learning.train_every_frames},
                               {"verify_pairs", c.learning.verify_pairs},
                               {"min_pairs", c.learning.min_pairs},
                               {"max_frames", c.learning.max_frames}}},
      {"logging",
       toml::table{{"level", c.log_level}, {"state_directory", c.state_directory}, {"log_cap_mib", c.log_cap_mib}}},
      {"control", toml::table{{"socket", c.socket}, {"socket_group", c.socket_group}}},
      {"realtime", toml::table{{"priority", c.priority}, {"lock_memory", c.lock_memory}}}};
  std::ostringstream o;
  // Loadable as it is: `corvidd --check-config` output can become a file.
  // Fifteen digits: 0.8 prints as 0.8 and still reads back as the same value.
  o << "# effective configuration from " << c.source << "\n"
    << toml::toml_formatter(root, toml::toml_formatter::default_flags | toml::format_flags::relaxed_float_precision)
    << "\n";
  return o.str();
}

std::vector<std::string> restart_required(const DaemonConfig& a, const DaemonConfig& b) {
  std::vector<std::string> keys;
  auto differs = [&](bool changed, const char* key) {
    if (changed) keys.emplace_back(key);
  };
  differs(a.i2c_bus != b.i2c_bus, "devices.i2c.bus");
  differs(a.i2c_timeout_ms != b.i2c_timeout_ms, "devices.i2c.timeout_ms");
  differs(a.sonars.addresses != b.sonars.addresses, "devices.i2c.addresses");
  differs(a.sonars.groups != b.sonars.groups || a.sonars.ranging_ms != b.sonars.ranging_ms, "devices.i2c (timing)");
  differs(a.serial.path != b.serial.path || a.serial.baud != b.serial.baud, "devices.serial.port/baud");
  differs(a.sabertooth.address != b.sabertooth.address || a.sabertooth.protocol != b.sabertooth.protocol ||
              a.sabertooth.mixed != b.sabertooth.mixed ||
              a.sabertooth.serial_timeout_s != b.sabertooth.serial_timeout_s,
          "devices.serial (Sabertooth)");
  differs(a.period_ms != b.period_ms || a.planner.depth != b.planner.depth, "controller.period_ms/horizon");
  differs(a.planner.safety.stop_margin_m != b.planner.safety.stop_margin_m ||
              a.planner.safety.side_offset_m != b.planner.safety.side_offset_m ||
              a.planner.safety.slow_down_m != b.planner.safety.slow_down_m ||
              a.planner.safety.slow_speed != b.planner.safety.slow_speed,
          "controller (safety)");
  differs(a.planner.rewards.hold_distance_m != b.planner.rewards.hold_distance_m ||
              a.planner.rewards.forward_distance_m != b.planner.rewards.forward_distance_m,
          "controller (reward targets)");
  differs(a.state_directory != b.state_directory || a.log_cap_mib != b.log_cap_mib,
          "logging.state_directory/log_cap_mib");
  differs(a.socket != b.socket || a.socket_group != b.socket_group, "control");
  differs(a.priority != b.priority || a.lock_memory != b.lock_memory, "realtime");
  return keys;
}

}  // namespace corvid
