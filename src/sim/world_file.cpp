// A world file (worlds/README.md) read into a World: each error names the
// file, the line and what was expected.
#include "corvid/sim/world.hpp"

#include "corvid/sim/sim_settings.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>

namespace corvid::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string where(const std::string& source, const toml::source_region& region) {
  return source + ":" + std::to_string(region.begin.line);
}

// A circle as the polygon of kCircleSides it collides as.
Polygon circle_polygon(std::string name, const Vec2& centre, double radius) {
  Polygon poly;
  poly.name = std::move(name);
  poly.round = true;
  poly.centre = centre;
  poly.radius = radius;
  for (int k = 0; k < kCircleSides; ++k) {
    const double a = 2.0 * kPi * k / kCircleSides;
    poly.points.push_back({centre.x + radius * std::cos(a), centre.y + radius * std::sin(a)});
  }
  return poly;
}

Result<Polygon> read_circle(const toml::table& entry, const std::string& source, const std::string& what) {
  const toml::array* centre = entry["centre"].as_array();
  const auto x = centre != nullptr && centre->size() == 2 ? (*centre)[0].value<double>() : std::nullopt;
  const auto y = centre != nullptr && centre->size() == 2 ? (*centre)[1].value<double>() : std::nullopt;
  const auto radius = entry["radius"].value<double>();
  if (!x || !y) return Error{where(source, entry.source()) + ": " + what + ": centre must be [x, y] in metres"};
  if (!radius || !(*radius > 0.0) || *radius > 100.0) {
    return Error{where(source, entry.source()) + ": " + what + ": a circle needs radius = r in metres (0 < r <= 100)"};
  }
  // value_or: all three are known present here (GCC cannot tell).
  return circle_polygon(entry["name"].value_or(std::string()), {x.value_or(0.0), y.value_or(0.0)},
                        radius.value_or(0.0));
}

Result<Polygon> read_polygon(const toml::table& entry, const std::string& source, const std::string& what) {
  for (const auto& [key, value] : entry) {
    const std::string k(key.str());
    if (k != "name" && k != "points" && k != "centre" && k != "radius") {
      return Error{where(source, value.source()) + ": " + what + ": unknown key '" + k +
                   "' (expected name and points, or name, centre and radius)"};
    }
  }
  if (entry.contains("centre") || entry.contains("radius")) {
    if (entry.contains("points")) {
      return Error{where(source, entry.source()) + ": " + what + " has both points and a centre: choose one"};
    }
    return read_circle(entry, source, what);
  }
  Polygon poly;
  if (auto name = entry["name"].value<std::string>()) poly.name = *name;
  const toml::array* points = entry["points"].as_array();
  if (points == nullptr) {
    return Error{where(source, entry.source()) + ": " + what +
                 " needs points = [[x, y], ...] or centre = [x, y] and radius = r (metres)"};
  }
  for (const auto& node : *points) {
    const toml::array* pair = node.as_array();
    const auto x = pair != nullptr && pair->size() == 2 ? (*pair)[0].value<double>() : std::nullopt;
    const auto y = pair != nullptr && pair->size() == 2 ? (*pair)[1].value<double>() : std::nullopt;
    if (!x || !y) return Error{where(source, node.source()) + ": " + what + ": a point must be [x, y] in metres"};
    poly.points.push_back({*x, *y});
  }
  if (poly.points.size() < 3) {
    return Error{where(source, points->source()) + ": " + what + " needs at least 3 points, has " +
                 std::to_string(poly.points.size())};
  }
  return poly;
}

Status read_polygons(const toml::table& root, const char* key, const std::string& source, std::vector<Polygon>& out) {
  const toml::node_view<const toml::node> node = root[key];
  if (!node) return success();
  const toml::array* list = node.as_array();
  if (list == nullptr)
    return Error{where(source, node.node()->source()) + ": " + key + " must be [[" + key + "]] tables"};
  for (const auto& item : *list) {
    const toml::table* entry = item.as_table();
    if (entry == nullptr) return Error{where(source, item.source()) + ": each entry of " + key + " must be a table"};
    auto poly = read_polygon(*entry, source, std::string(key) + " entry");
    if (!poly) return Error{poly.error()};
    out.push_back(std::move(*poly));
  }
  return success();
}

// [sonar] or [tracks]: each key a setting of that group, in its range.
Status read_settings(const toml::table& root, SettingGroup group, const std::string& source,
                     std::map<std::string, double>& out) {
  const char* name = group_name(group);
  const toml::node_view<const toml::node> node = root[name];
  if (!node) return success();
  const toml::table* table = node.as_table();
  if (table == nullptr)
    return Error{where(source, node.node()->source()) + ": " + name + " must be a [" + name + "] table"};
  for (const auto& [key, value] : *table) {
    const std::string k(key.str());
    const SimSetting* s = find_setting(group, k);
    if (s == nullptr) {
      std::string known;
      for (const SimSetting& each : sim_settings()) {
        if (each.group == group) known += std::string(known.empty() ? "" : ", ") + each.key;
      }
      return Error{where(source, value.source()) + ": [" + name + "]: unknown key '" + k + "' (expected " + known +
                   ")"};
    }
    const auto v = value.value<double>();
    if (!v) return Error{where(source, value.source()) + ": [" + name + "] " + k + " must be a number"};
    if (const std::string why = refusal(*s, *v); !why.empty()) {
      return Error{where(source, value.source()) + ": [" + name + "] " + k + ": " + why};
    }
    out[std::string(name) + "." + k] = *v;
  }
  return success();
}

// [[movers]]: a circle (name, radius) and the path it paces at speed_mps.
Status read_movers(const toml::table& root, const std::string& source, World& world) {
  const toml::node_view<const toml::node> node = root["movers"];
  if (!node) return success();
  const toml::array* list = node.as_array();
  if (list == nullptr) return Error{where(source, node.node()->source()) + ": movers must be [[movers]] tables"};
  for (const auto& item : *list) {
    const toml::table* entry = item.as_table();
    if (entry == nullptr) return Error{where(source, item.source()) + ": each entry of movers must be a table"};
    const std::string at = where(source, entry->source());
    for (const auto& [key, value] : *entry) {
      const std::string k(key.str());
      if (k != "name" && k != "radius" && k != "path" && k != "speed_mps") {
        return Error{where(source, value.source()) + ": movers entry: unknown key '" + k +
                     "' (expected name, radius, path, speed_mps)"};
      }
    }
    Mover m;
    m.name = (*entry)["name"].value_or(std::string("mover"));
    const toml::array* path = (*entry)["path"].as_array();
    if (path != nullptr) {
      for (const auto& point : *path) {
        const toml::array* pair = point.as_array();
        const auto x = pair != nullptr && pair->size() == 2 ? (*pair)[0].value<double>() : std::nullopt;
        const auto y = pair != nullptr && pair->size() == 2 ? (*pair)[1].value<double>() : std::nullopt;
        if (!x || !y) return Error{where(source, point.source()) + ": movers entry: a point must be [x, y] in metres"};
        m.path.push_back({*x, *y});
      }
    }
    if (m.path.size() < 2) return Error{at + ": movers entry needs path = [[x, y], [x, y], ...], two points or more"};
    for (std::size_t i = 1; i < m.path.size(); ++i) {
      m.path_m += std::hypot(m.path[i].x - m.path[i - 1].x, m.path[i].y - m.path[i - 1].y);
    }
    if (!(m.path_m > 0.0)) return Error{at + ": movers entry: the path has no length"};
    const auto speed = (*entry)["speed_mps"].value<double>();
    if (!speed || !(*speed > 0.0) || *speed > 3.0) {
      return Error{at + ": movers entry needs speed_mps = v in metres per second (0 < v <= 3)"};
    }
    m.speed_mps = *speed;
    const auto radius = (*entry)["radius"].value<double>();
    if (!radius || !(*radius > 0.0) || *radius > 2.0) {
      return Error{at + ": movers entry needs radius = r in metres (0 < r <= 2)"};
    }
    m.obstacle = world.obstacles.size();
    world.obstacles.push_back(circle_polygon(m.name, m.path.front(), *radius));
    world.movers.push_back(std::move(m));
  }
  return success();
}

}  // namespace

Result<World> parse_world(const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    return Error{where(source, e.source()) + ": " + std::string(e.description())};
  }
  World world;
  for (const auto& [key, value] : root) {
    const std::string k(key.str());
    if (k != "name" && k != "description" && k != "walls" && k != "obstacles" && k != "starts" && k != "sonar" &&
        k != "tracks" && k != "movers") {
      return Error{where(source, value.source()) + ": unknown key '" + k +
                   "' (expected name, description, walls, obstacles, movers, starts, sonar, tracks)"};
    }
  }
  const auto name = root["name"].value<std::string>();
  if (!name) return Error{source + ":1: missing name = \"...\""};
  world.name = *name;
  world.description = root["description"].value_or(std::string());
  if (auto s = read_polygons(root, "walls", source, world.walls); !s) return Error{s.error()};
  if (auto s = read_polygons(root, "obstacles", source, world.obstacles); !s) return Error{s.error()};
  if (auto s = read_movers(root, source, world); !s) return Error{s.error()};
  if (world.walls.empty()) return Error{source + ":1: a world needs at least one [[walls]] outline"};
  for (const SettingGroup group : {SettingGroup::sonar, SettingGroup::tracks}) {
    if (auto s = read_settings(root, group, source, world.settings); !s) return Error{s.error()};
  }
  world.build_segments();
  if (const toml::table* starts = root["starts"].as_table()) {
    for (const auto& [key, value] : *starts) {
      const toml::table* t = value.as_table();
      const auto x = t != nullptr ? (*t)["x"].value<double>() : std::nullopt;
      const auto y = t != nullptr ? (*t)["y"].value<double>() : std::nullopt;
      if (!x || !y) {
        return Error{where(source, value.source()) + ": start '" + std::string(key.str()) +
                     "' needs { x = ..., y = ..., heading_deg = ... }"};
      }
      const Pose pose{*x, *y, (*t)["heading_deg"].value_or(0.0) * kPi / 180.0};
      if (!world.free({pose.x, pose.y})) {
        return Error{where(source, value.source()) + ": start '" + std::string(key.str()) +
                     "' is not inside the walls and outside the obstacles"};
      }
      world.starts[std::string(key.str())] = pose;
    }
  } else if (root["starts"]) {
    return Error{where(source, root["starts"].node()->source()) + ": starts must be a table of poses"};
  }
  return world;
}

Result<World> load_world(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open world file"};
  std::stringstream text;
  text << in.rdbuf();
  return parse_world(text.str(), path);
}

}  // namespace corvid::sim
