// What corvidctl shows a person of corvidd's status: the summary of
// `corvidctl status` and the live view of `corvidctl watch`.
#include "corvidctl_views.hpp"

#include "blocked_reports.hpp"

#include <cstdio>
#include <initializer_list>
#include <iostream>
#include <type_traits>
#include <vector>

namespace corvidctl {

using nlohmann::json;

namespace {

const char* kStatusGlyph(const std::string& status) {
  if (status == "ok") return "";
  if (status == "no_echo") return " (no echo)";
  if (status == "below_minimum") return " (too close)";
  return " (!)";
}

// A value at `path` inside `j`, or `fallback` when any part is missing (a
// daemon of another version): the summary never throws on its input.
template <typename T>
T at(const json& j, std::initializer_list<const char*> path, T fallback) {
  const json* node = &j;
  for (const char* key : path) {
    if (!node->is_object() || !node->contains(key)) return fallback;
    node = &(*node)[key];
  }
  if constexpr (std::is_same_v<T, std::string>) {
    return node->is_string() ? node->get<std::string>() : fallback;
  } else if constexpr (std::is_same_v<T, bool>) {
    return node->is_boolean() ? node->get<bool>() : fallback;
  } else {
    return node->is_number() ? node->get<T>() : fallback;
  }
}

std::string us_text(long long us) {
  char text[32];
  if (us >= 10000) {
    std::snprintf(text, sizeof text, "%.1f ms", static_cast<double>(us) / 1000.0);
  } else {
    std::snprintf(text, sizeof text, "%lld us", us);
  }
  return text;
}

std::string quantiles(const json& q) {
  return "p50 " + us_text(at<long long>(q, {"p50"}, 0)) + ", p99 " + us_text(at<long long>(q, {"p99"}, 0)) + ", max " +
         us_text(at<long long>(q, {"max"}, 0));
}

}  // namespace

// A live view for a terminal over SSH: plain ANSI, one screen per step.
void draw(const json& s, const json& status) {
  auto d = [&](int i) {
    char text[32];
    std::snprintf(text, sizeof text, "%4.2f%s", s["distances_m"][i].get<double>(),
                  kStatusGlyph(s["status"][i].get<std::string>()));
    return std::string(text);
  };
  std::printf("\x1b[H\x1b[2J");
  const std::string goal =
      s.contains("taught_goal") ? s["taught_goal"].get<std::string>() + " (taught)" : s["goal"].get<std::string>();
  std::printf("corvid  step %llu  mode %s  goal %s  %s\n\n", s["step"].get<unsigned long long>(),
              s["mode"].get<std::string>().c_str(), goal.c_str(),
              s["halted"].get<bool>() ? "HALTED: no usable sonar" : "");
  std::printf("              7:%-18s 0:%s\n", d(7).c_str(), d(0).c_str());
  std::printf("                   +-----------+\n");
  std::printf("  6:%-14s |   front   | 1:%s\n", d(6).c_str(), d(1).c_str());
  std::printf("  5:%-14s |           | 2:%s\n", d(5).c_str(), d(2).c_str());
  std::printf("                   +-----------+\n");
  std::printf("              4:%-18s 3:%s\n\n", d(4).c_str(), d(3).c_str());
  std::printf("motors forward %+.2f turn %+.2f   action %s%s\n", s["motors"][0].get<double>(),
              s["motors"][1].get<double>(), s["action"].get<std::string>().c_str(),
              s["explored"].get<bool>() ? " (exploring)" : "");
  std::printf("reward %.3f   predicted %.3f\n", s["reward"].get<double>(), s["predicted_reward"].get<double>());
  std::printf("predicted next:");
  for (const auto& v : s["predicted_next_m"]) std::printf(" %.2f", v.get<double>());
  std::printf("\n");
  // The governor's obstacle memory (absent from a daemon without one).
  if (const auto m = s.find("memory"); m != s.end() && m->is_object()) {
    const json& limits = m->value("turn_limits", json::array({1.0, 1.0}));
    std::printf("memory: %d points", m->value("count", 0));
    if (m->contains("nearest_m") && (*m)["nearest_m"].is_number())
      std::printf(", nearest %.2f m from the body", (*m)["nearest_m"].get<double>());
    std::printf("   turn allowed left %.2f right %.2f   back %.2f\n", limits[0].get<double>(), limits[1].get<double>(),
                m->value("back_limit", 1.0));
  }
  if (!status.is_null()) {
    const auto& loop = status["loop"];
    std::printf("loop: jitter p50 %lld us p99 %lld us max %lld us, overruns %llu\n",
                loop["jitter_us"]["p50"].get<long long>(), loop["jitter_us"]["p99"].get<long long>(),
                loop["jitter_us"]["max"].get<long long>(), loop["overruns"].get<unsigned long long>());
    std::printf("model: hidden %d x %d (%s)   training: %s\n", status["model"]["hidden"].get<int>(),
                status["model"].value("members", 1), status["model"]["origin"].get<std::string>().c_str(),
                status["training"]["state"].get<std::string>().c_str());
  }
  std::fflush(stdout);
}

// `corvidctl status` for a person, in the manner of `systemctl status`: one
// headline, then one labelled line per concern, faults last.
void print_status(const json& s, std::ostream& out) {
  const json& devices = s.contains("devices") ? s["devices"] : json::object();
  std::vector<std::string> faults;
  const bool halted = at<bool>(s, {"last_step", "halted"}, false);
  out << (halted ? "x" : "*") << " corvidd: " << (halted ? "halted (tracks stopped)" : "running")
      << (at<bool>(s, {"simulated"}, false) ? " on the simulated robot" : "") << "\n";
  auto line = [&](const char* label, const std::string& text) {
    char head[16];
    std::snprintf(head, sizeof head, *label != '\0' ? "%11s: " : "%11s  ", label);
    out << head << text << "\n";
  };
  char text[160];
  std::snprintf(text, sizeof text, "%s, goal %s, epsilon %.2f", at<std::string>(s, {"mode"}, "?").c_str(),
                at<std::string>(s, {"goal"}, "?").c_str(), at<double>(s, {"epsilon"}, 0.0));
  line("Mode", text);
  // Disarmed, the mode is what it will do once armed: say that first.
  line("Armed", at<bool>(s, {"armed"}, false) ? std::string("yes")
                                              : "no, " + at<std::string>(s, {"disarmed_reason"}, "not armed"));
  // A daemon before ensembles has no member count: it ran one model.
  const int members = at<int>(s, {"model", "members"}, 1);
  line("Model", std::to_string(at<int>(s, {"model", "hidden"}, 0)) + " hidden units, " + std::to_string(members) +
                    (members == 1 ? " member (" : " members (") + at<std::string>(s, {"model", "origin"}, "?") + ")");
  std::snprintf(text, sizeof text, "%llu steps of %d ms, %llu halted, %llu overruns",
                at<unsigned long long>(s, {"steps"}, 0), at<int>(s, {"loop", "period_ms"}, 0),
                at<unsigned long long>(s, {"halted_steps"}, 0), at<unsigned long long>(s, {"loop", "overruns"}, 0));
  line("Loop", text);
  if (at<bool>(s, {"escaping"}, false)) line("Escaping", "moving away by itself (a deadlock or a stall)");
  if (const int stalled = at<int>(s, {"stalled"}, 0); stalled != 0) {
    line("Stalled", stalled > 0 ? "driving forward: forward refused for now" : "backing: backing refused for now");
  }
  if (const double blocked_s = at<double>(s, {"blocked_s"}, 0.0); blocked_s > 0.0) {
    std::snprintf(text, sizeof text,
                  "%.1f s without an advance allowed (corvidctl forget clears the governor's memory)", blocked_s);
    line("Blocked", text);
    if (blocked_s * 1000.0 >= static_cast<double>(corvid::BlockedReports::kBlockedReportMs)) {
      faults.push_back("blocked for " + std::to_string(static_cast<int>(blocked_s)) + " s");
    }
  }
  line("Jitter", quantiles(s.value("loop", json::object()).value("jitter_us", json::object())));
  line("Step time", quantiles(s.value("loop", json::object()).value("duration_us", json::object())));
  line("Real-time", at<std::string>(s, {"loop", "realtime"}, "?"));
  const json sonars = devices.value("sonars", json::array());
  for (const auto& sonar : sonars) {
    // The drivers' status, unless the model's residuals doubt the readings.
    const std::string status =
        at<bool>(sonar, {"suspect"}, false) ? "suspect" : at<std::string>(sonar, {"status"}, "?");
    const std::string fault = at<std::string>(sonar, {"fault"}, "none");
    std::snprintf(text, sizeof text, "%d at 0x%02x: %-13s %5.2f m  %llu readings, %llu errors%s",
                  at<int>(sonar, {"position"}, 0), at<unsigned>(sonar, {"address"}, 0), status.c_str(),
                  at<double>(sonar, {"distance_m"}, 0.0), at<unsigned long long>(sonar, {"readings"}, 0),
                  at<unsigned long long>(sonar, {"errors"}, 0),
                  fault == "none" ? "" : ("  [injected: " + fault + "]").c_str());
    line(&sonar == &sonars.front() ? "Sonars" : "", text);
    if (status != "ok" && status != "no_echo") {
      faults.push_back("sonar " + std::to_string(at<int>(sonar, {"position"}, 0)) + " " + status);
    }
  }
  const bool bus_down = at<bool>(devices, {"bus", "down"}, false);
  line("I2C bus", at<std::string>(devices, {"bus", "name"}, "?") + (bus_down ? ": DOWN" : ": up") + ", " +
                      std::to_string(at<unsigned long long>(devices, {"bus", "reopens"}, 0)) + " reopens");
  if (bus_down) faults.push_back("I2C bus down");
  const bool motor_up = at<bool>(devices, {"motor_driver", "open"}, false);
  std::snprintf(text, sizeof text, "%s: %s, %llu connections, %llu reconnect attempts, %llu write errors",
                at<std::string>(devices, {"motor_driver", "port"}, "?").c_str(),
                motor_up ? "connected" : "NOT CONNECTED",
                at<unsigned long long>(devices, {"motor_driver", "connection"}, 0),
                at<unsigned long long>(devices, {"motor_driver", "reconnect_attempts"}, 0),
                at<unsigned long long>(devices, {"motor_driver", "write_errors"}, 0));
  line("Motors", text);
  if (!motor_up) faults.push_back("motor driver not connected");
  const std::string kind = at<std::string>(s, {"training", "kind"}, "");
  line("Training", at<std::string>(s, {"training", "state"}, "?") + "; " +
                       (kind.empty() ? std::string() : "the last a " + kind + "; ") +
                       std::to_string(at<unsigned long long>(s, {"training", "accepted"}, 0)) + " models accepted, " +
                       std::to_string(at<unsigned long long>(s, {"training", "rejected"}, 0)) + " rejected");
  const bool degraded = at<bool>(s, {"experience_log", "degraded"}, false);
  line("Log", std::to_string(at<unsigned long long>(s, {"experience_log", "frames"}, 0)) + " frames, " +
                  std::to_string(at<unsigned long long>(s, {"experience_log", "errors"}, 0)) + " errors" +
                  (degraded ? ", DEGRADED" : ""));
  if (degraded) faults.push_back("experience log degraded");
  for (const char* device : {"bus", "motor_driver"}) {
    const std::string fault = at<std::string>(devices, {device, "fault"}, "none");
    if (fault != "none") faults.push_back(std::string("injected: ") + device + " " + fault);
  }
  std::string all;
  for (const auto& f : faults) all += (all.empty() ? "" : "; ") + f;
  line("Faults", all.empty() ? "none" : all);
}

void print_taught(const json& reply, std::ostream& out) {
  auto describe = [&](const json& g) {
    out << g.value("name", "?") << ": " << g.value("examples", 0) << " example(s), " << g.value("frames", 0)
        << " frames; sonar weights";
    for (const auto& w : g.value("weights", json::array())) out << " " << w.get<double>();
    out << "\n";
  };
  if (reply.contains("taught")) {
    out << "programmed:";
    for (const auto& p : reply.value("programmed", json::array())) out << " " << p.get<std::string>();
    out << "\ntaught:" << (reply["taught"].empty() ? " none (corvidctl goal teach NAME)\n" : "\n");
    for (const auto& g : reply["taught"]) {
      out << "  ";
      describe(g);
    }
  } else if (reply.contains("name")) {
    out << "taught ";
    describe(reply);
  } else {
    out << "ok\n";
  }
}

}  // namespace corvidctl
