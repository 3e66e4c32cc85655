// The rows of corvid.toml's table of keys (config_keys.cpp) and the kinds of
// row: a key's type decides how it is read, checked, printed and copied.
// Only the config_*.cpp files include this.
#pragma once

#include "config.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

namespace corvid::config_table {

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
inline double decimal(float v) {
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
  return std::strtod(std::string(buffer, end).c_str(), nullptr);
}

inline std::string number_text(double v) {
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

inline std::string range_text(std::int64_t lo, std::int64_t hi) {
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

// An array of 1 to N numbers in [lo, hi] for a std::array<float, N>: item
// k sets element k, the elements past those written keep their defaults
// (the planner's level weights, of which a shallower plan uses fewer).
template <typename Access>
Row numbers(const char* name, Access at, double lo, double hi, const char* units, const char* doc, Reload when) {
  Row r = base(name, at, units, doc, when);
  constexpr std::size_t n = std::tuple_size<MemberOf<Access>>::value;
  const std::string range = "each at least " + number_text(lo) + ", at most " + number_text(hi);
  r.type = "array of 1 to " + std::to_string(n) + " numbers, " + range;
  const std::string expected = "expected an array of 1 to " + std::to_string(n) + " numbers, " + range;
  r.read = [at, lo, hi, expected](const toml::node& node, DaemonConfig& c, std::uint32_t& line) -> std::string {
    const toml::array* a = node.as_array();
    if (a == nullptr || a->empty() || a->size() > n) return expected;
    MemberOf<Access> out = at(c);
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& item = *a->get(i);
      line = item.source().begin.line;
      const std::optional<double> v = item.value<double>();
      // Written so that NaN fails the comparisons.
      if (!v || !(item.is_floating_point() || item.is_integer())) return expected;
      if (!(*v >= lo && *v <= hi)) return expected + "; item " + std::to_string(i) + " is " + number_text(*v);
      out[i] = static_cast<float>(*v);
    }
    at(c) = out;
    line = node.source().begin.line;
    return {};
  };
  r.value = [at](const DaemonConfig& c) {
    json a = json::array();
    for (float v : at_const(at, c)) a.push_back(decimal(v));
    return a;
  };
  return r;
}

// The table, in the order printed (config_keys.cpp).
const std::vector<Row>& rows();
// Its [safety] rows, appended in their place (config_keys_safety.cpp).
void add_safety_rows(std::vector<Row>& t);
// A key's row; rows().size() if there is none.
std::size_t row_index(const std::string& name);
inline std::string table_of(const std::string& name) {
  return name.substr(0, name.rfind('.'));
}
inline std::string key_of(const std::string& name) {
  return name.substr(name.rfind('.') + 1);
}
inline KeyOrigin origin_of(const DaemonConfig& c, std::size_t row) {
  return row < c.origins.size() ? c.origins[row] : KeyOrigin::file;
}

}  // namespace corvid::config_table
