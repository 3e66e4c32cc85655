// The effective configuration as text: TOML for --check-config, JSON for
// the status reply, and corvid.toml(5) for scdoc.
#include "config_rows.hpp"

#include <cstring>
#include <sstream>

namespace corvid {

using namespace config_table;

namespace {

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
