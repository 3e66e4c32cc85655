#include "srf02_tool.hpp"

#include "corvid/drivers/srf02.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <optional>
#include <vector>

namespace corvid {
namespace {

std::string hex(unsigned value) {
  char text[8];
  std::snprintf(text, sizeof text, "0x%02x", value);
  return text;
}

struct Sighting {
  std::uint8_t address;
  std::uint8_t revision;
  std::optional<std::uint16_t> range_cm;
};

std::optional<std::uint16_t> one_reading(Srf02& sonar, const Srf02ToolIo& io) {
  if (!sonar.start_ranging().ok()) return std::nullopt;
  io.sleep_ms(srf02::kDefaultRangingMs);
  I2cResult r;
  return sonar.read_range(&r);
}

std::vector<Sighting> scan(I2cBus& bus, const Srf02ToolIo& io, bool with_reading) {
  std::vector<Sighting> found;
  for (unsigned a = srf02::kFirstAddress; a <= srf02::kLastAddress; ++a) {
    Srf02 sonar(bus, static_cast<std::uint8_t>(a));
    if (auto revision = sonar.revision()) {
      Sighting s{static_cast<std::uint8_t>(a), *revision, std::nullopt};
      if (with_reading) s.range_cm = one_reading(sonar, io);
      found.push_back(s);
    }
  }
  return found;
}

nlohmann::json to_json(const Sighting& s) {
  nlohmann::json j{{"address", hex(s.address)}, {"address_8bit", hex(s.address * 2U)}, {"revision", s.revision}};
  j["range_cm"] = s.range_cm ? nlohmann::json(*s.range_cm) : nlohmann::json(nullptr);
  return j;
}

std::string describe_range(const std::optional<std::uint16_t>& cm) {
  if (!cm) return "no reading (busy after 70 ms)";
  if (*cm == 0) return "no echo";
  return std::to_string(*cm) + " cm";
}

std::optional<std::uint8_t> address_argument(const std::string& text, const std::string& what, std::ostream& out,
                                             std::ostream& err, bool quiet) {
  bool eight_bit = false;
  const auto address = parse_srf02_address(text, &eight_bit);
  if (!address) {
    err << "srf02-tool: " << what << " '" << text
        << "' is not an SRF02 address: 7-bit 0x70..0x7f or 8-bit 0xe0..0xfe (even)\n";
    return std::nullopt;
  }
  if (!quiet) {
    out << what << " " << text << " read as " << (eight_bit ? "8-bit (datasheet) notation" : "7-bit (Linux) notation")
        << ": 7-bit " << hex(*address) << " = 8-bit " << hex(*address * 2U) << "\n";
  }
  return address;
}

// "3" is /dev/i2c-3, as i2c-tools read a bus number; anything else is a path.
std::string bus_device(const std::string& text) {
  const bool number = !text.empty() && text.size() <= 3 && text.find_first_not_of("0123456789") == std::string::npos;
  return number ? "/dev/i2c-" + text : text;
}

// The exit codes, documented in --help.
constexpr int kOk = 0;
constexpr int kRefused = 1;  // the bus or a sonar said no, or the change was not confirmed
constexpr int kUsage = 2;

}  // namespace

int srf02_tool_main(int argc, const char* const* argv, std::ostream& out, std::ostream& err, const Srf02ToolIo& io) {
  CLI::App app{"srf02-tool: find, read and address Devantech SRF02 sonars on an I2C bus"};
  app.name("srf02-tool");
  app.require_subcommand(1);
  std::string bus_text = "3";
  bool json = false;
  app.add_option("--bus", bus_text, "I2C bus: a number (3 = /dev/i2c-3, the Overo's expansion header) or a device path")
      ->capture_default_str();
  app.add_flag("--json", json, "machine-readable output");

  CLI::App* scan_cmd = app.add_subcommand("scan", "probe 0x70..0x7f: address, software revision, one reading");
  std::string address_text;
  int count = 1;
  int interval_ms = 300;
  CLI::App* read_cmd = app.add_subcommand("read", "read one sonar's range (cm)");
  read_cmd->add_option("ADDR", address_text, "address, 7-bit (0x70) or 8-bit (0xe0)")->required();
  read_cmd->add_option("--count", count, "number of readings")->capture_default_str()->check(CLI::Range(1, 1000000));
  read_cmd->add_option("--interval-ms", interval_ms, "time between readings")
      ->capture_default_str()
      ->check(CLI::Range(70, 60000));
  std::string old_text, new_text;
  bool yes = false;
  CLI::App* set_cmd =
      app.add_subcommand("set-address", "give the only sonar on the bus a new address (0xA0, 0xAA, 0xA5, new)");
  set_cmd->add_option("OLD", old_text, "its current address")->required();
  set_cmd->add_option("NEW", new_text, "the address to give it")->required();
  set_cmd->add_flag("--yes,-y", yes, "do not ask for confirmation");
  app.footer(
      "Addresses: Linux uses 7-bit addresses (factory default 0x70); the SRF02 datasheet uses 8-bit (0xE0).\n"
      "Both are accepted. Set addresses one sonar at a time: only one may be on the bus for set-address.\n"
      "Exit status: 0 done; 1 the bus or a sonar said no (or a change was not confirmed); 2 usage error.\n");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e, out, err);
    return code == 0 ? kOk : kUsage;  // --help is not an error
  }

  // Every argument is checked before the bus is opened.
  std::optional<std::uint8_t> address, old_address, new_address;
  if (read_cmd->parsed()) {
    address = address_argument(address_text, "address", out, err, true);
    if (!address) return kUsage;
  }
  if (set_cmd->parsed()) {
    old_address = address_argument(old_text, "OLD", out, err, json);
    new_address = address_argument(new_text, "NEW", out, err, json);
    if (!old_address || !new_address) return kUsage;
    if (*old_address == *new_address) {
      err << "srf02-tool: the sonar already has address " << hex(*old_address) << "\n";
      return kUsage;
    }
  }

  const std::string bus_path = bus_device(bus_text);
  std::string open_error;
  std::unique_ptr<I2cBus> bus = io.open_bus(bus_path, open_error);
  if (!bus) {
    err << "srf02-tool: " << open_error << "\n";
    return kRefused;
  }

  if (scan_cmd->parsed()) {
    const auto found = scan(*bus, io, true);
    if (json) {
      nlohmann::json list = nlohmann::json::array();
      for (const auto& s : found) list.push_back(to_json(s));
      out << nlohmann::json{{"bus", bus_path}, {"sonars", list}}.dump() << "\n";
    } else {
      out << "SRF02 sonars on " << bus_path << ": " << found.size() << "\n";
      for (const auto& s : found) {
        out << "  " << hex(s.address) << " (8-bit " << hex(s.address * 2U) << ")  revision "
            << static_cast<int>(s.revision) << "  " << describe_range(s.range_cm) << "\n";
      }
    }
    return kOk;
  }

  if (read_cmd->parsed()) {
    Srf02 sonar(*bus, *address);
    I2cResult probe_error;
    if (!sonar.revision(&probe_error)) {
      err << "srf02-tool: no SRF02 answers at " << hex(*address) << " on " << bus_path << " ("
          << describe_i2c_error(bus_path, *address, probe_error.error ? probe_error.error : ENXIO) << ")\n";
      return kRefused;
    }
    for (int i = 0; i < count; ++i) {
      if (i > 0) io.sleep_ms(interval_ms - srf02::kDefaultRangingMs);
      const auto cm = one_reading(sonar, io);
      if (json) {
        out << nlohmann::json{{"address", hex(*address)}, {"range_cm", cm ? nlohmann::json(*cm) : nullptr}}.dump()
            << "\n";
      } else {
        out << hex(*address) << ": " << describe_range(cm) << "\n";
      }
    }
    return kOk;
  }

  // set-address
  const auto found = scan(*bus, io, false);
  if (found.size() != 1) {
    err << "srf02-tool: refusing to change an address with " << found.size() << " sonars answering on " << bus_path
        << ": the change sequence would reach every sonar at that address; connect exactly one\n";
    return kRefused;
  }
  if (found[0].address != *old_address) {
    err << "srf02-tool: no SRF02 answers at " << hex(*old_address) << "; the only sonar on " << bus_path << " is at "
        << hex(found[0].address) << "\n";
    return kRefused;
  }
  if (!yes) {
    out << "Change the sonar at " << hex(*old_address) << " to " << hex(*new_address) << "? [y/N] " << std::flush;
    std::string answer;
    if (io.in == nullptr || !std::getline(*io.in, answer) || (answer != "y" && answer != "Y" && answer != "yes")) {
      err << "srf02-tool: not confirmed; nothing changed\n";
      return kRefused;
    }
  }
  Srf02 sonar(*bus, *old_address);
  if (const I2cResult r = sonar.change_address(*new_address); !r.ok()) {
    err << "srf02-tool: address change failed: " << describe_i2c_error(bus_path, *old_address, r.error) << "\n";
    return kRefused;
  }
  Srf02 moved(*bus, *new_address);
  if (!moved.revision()) {
    err << "srf02-tool: the sonar does not answer at " << hex(*new_address)
        << " after the change; power-cycle it and run scan\n";
    return kRefused;
  }
  if (json) {
    out << nlohmann::json{{"old", hex(*old_address)}, {"new", hex(*new_address)}, {"ok", true}}.dump() << "\n";
  } else {
    out << "sonar now at " << hex(*new_address) << " (8-bit " << hex(*new_address * 2U)
        << "); at power-up its LED flashes " << (*new_address * 2 - 0xE0) / 2 << " short times after the long one\n";
  }
  return kOk;
}

}  // namespace corvid
