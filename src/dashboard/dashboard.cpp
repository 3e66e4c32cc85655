#include "dashboard.hpp"

#include "assets.hpp"
#include "connection_pool.hpp"
#include "daemon_link.hpp"
#include "listen_address.hpp"
#include "page_data.hpp"
#include "request_guard.hpp"

#include <httplib.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <pthread.h>
#include <sys/socket.h>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <iostream>
#include <memory>
#include <set>

namespace corvid::dashboard {

namespace {

using nlohmann::json;
using std::chrono::milliseconds;

// What the page's buttons may ask; faults and epsilon stay with corvidctl.
const std::set<std::string> kCommands{"set_goal", "set_mode",  "pause",          "resume", "arm",
                                      "disarm",   "train_now", "model_rollback", "forget", "drive"};
// Read-only requests, allowed with --read-only too.
const std::set<std::string> kQueries{"model_info"};
// A browser that has gone away is noticed at the next write at the latest.
constexpr milliseconds kKeepAlive{10000};
constexpr milliseconds kCommandTimeout{5000};
// Each open page holds one event stream and, while it streams, one of the
// server's threads; beyond this many a page is told to close a tab. A client
// (an address: every page through ssh -L is 127.0.0.1) may hold as many
// connections as a browser opens to one host; the operator's commands, which
// carry the token, are admitted beyond that. An idle connection gives its
// thread back after kIdleSeconds. So the threads left over answer the
// buttons, and a pause always gets through.
constexpr int kMaxEventStreams = 4;
constexpr int kButtonThreads = 8;
constexpr std::size_t kConnectionsPerClient = 6;
constexpr time_t kIdleSeconds = 2;
// The page's requests are a few dozen bytes; anything near this is not one.
constexpr std::size_t kMaxBodyBytes = 4096;

std::string sse(const char* event, const std::string& data) {
  return std::string("event: ") + event + "\ndata: " + data + "\n\n";
}

void reply_json(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(body.dump(), "application/json");
}

// The page's request, checked, passed to corvidd, its reply passed back
// unchanged so the page shows the daemon's own words.
void forward(const Options& options, const RequestGuard& guard, const httplib::Request& req, httplib::Response& res) {
  if (req.get_header_value("Content-Type").rfind("application/json", 0) != 0) {
    reply_json(res, 415, {{"ok", false}, {"error", "the dashboard takes application/json only"}});
    return;
  }
  if (const std::string refused = guard.check_token(req.get_header_value(kTokenHeader)); !refused.empty()) {
    reply_json(res, 403, {{"ok", false}, {"error", refused}});
    return;
  }
  const json body = json::parse(req.body, nullptr, false);
  const std::string name = body.is_object() ? body.value("request", "") : "";
  if (kCommands.count(name) == 0 && kQueries.count(name) == 0) {
    reply_json(res, 400, {{"ok", false}, {"error", "the dashboard does not pass on \"" + name + "\""}});
    return;
  }
  if (options.read_only && kQueries.count(name) == 0) {
    reply_json(res, 403, {{"ok", false}, {"error", "this dashboard is read-only (corvidctl dashboard --read-only)"}});
    return;
  }
  const auto reply = exchange(options.socket, body.dump(), kCommandTimeout);
  if (!reply) {
    reply_json(res, 502, {{"ok", false}, {"error", reply.error()}});
    return;
  }
  res.set_content(*reply, "application/json");
}

// What the page loads by itself: the session cookie, or the token's header.
bool in_session(const RequestGuard& guard, const httplib::Request& req, httplib::Response& res) {
  const std::string refused = guard.check_session(req.get_header_value("Host"), req.get_header_value("Cookie"),
                                                  req.get_header_value(kTokenHeader));
  if (refused.empty()) return true;
  reply_json(res, 403, {{"ok", false}, {"error", refused}});
  return false;
}

void serve_events(DaemonLink& link, const RequestGuard& guard, std::atomic<int>& streams, const httplib::Request& req,
                  httplib::Response& res) {
  if (!in_session(guard, req, res)) return;
  if (streams.fetch_add(1) >= kMaxEventStreams) {
    --streams;
    reply_json(res, 503,
               {{"ok", false},
                {"error", "already " + std::to_string(kMaxEventStreams) + " pages open on this dashboard; close one"}});
    return;
  }
  res.set_header("Cache-Control", "no-store");
  auto seen = std::make_shared<Snapshot>();
  auto first = std::make_shared<bool>(true);
  res.set_chunked_content_provider(
      "text/event-stream",
      [&link, seen, first](std::size_t, httplib::DataSink& sink) {
        std::string out;
        if (*first) {
          out = sse("history", link.history_json());
          *first = false;
        }
        const Snapshot now = link.wait_newer(*seen, kKeepAlive);
        if (now.link_seq != seen->link_seq) {
          out += sse("link", json{{"connected", now.connected}, {"error", now.link_error}}.dump());
        }
        if (now.status_seq != seen->status_seq && !now.status.empty()) out += sse("status", now.status);
        if (now.step_seq != seen->step_seq && !now.step.empty()) out += sse("step", now.step);
        if (out.empty()) out = ": keep-alive\n\n";
        *seen = now;
        return !link.stopping() && sink.write(out.data(), out.size());
      },
      [&streams](bool) { --streams; });
}

std::string url_of(const ListenAddress& a, int port) {
  const bool v6 = a.host.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + a.host + "]" : a.host) + ":" + std::to_string(port) + "/";
}

}  // namespace

CLI::App* add_subcommand(CLI::App& app, Options& options) {
  auto* sub = app.add_subcommand("dashboard", "serve a live web page of the robot, bridged to the control socket");
  sub->add_option("--listen", options.listen, "HOST:PORT to serve on (port 0: any free port)")->capture_default_str();
  sub->add_flag("--listen-any", options.listen_any,
                "allow a --listen address other than loopback (plain HTTP: the token can be read off the network)");
  sub->add_flag("--read-only", options.read_only, "show the robot, offer no buttons");
  sub->add_option("--allow-host", options.allow_hosts,
                  "a name the page may be reached by besides loopback and --listen's address (repeatable)");
  sub->add_option("--world", options.world, "the simulated robot's world file, to draw the room and its pose");
  return sub;
}

int run(const Options& options) {
  auto address = parse_listen_address(options.listen);
  if (!address) {
    std::cerr << "corvidctl dashboard: " << address.error() << "\n";
    return 2;
  }
  if (!address->loopback && !options.listen_any) {
    std::cerr << "corvidctl dashboard: refusing to listen on " << options.listen
              << ": not a loopback address, and the dashboard speaks plain HTTP, so its token could be read off "
                 "the network. Reach it through SSH "
                 "(ssh -L 8080:localhost:8080 robot corvidctl dashboard), or give --listen-any.\n";
    return 2;
  }
  if (!address->loopback) {
    std::cerr << "corvidctl dashboard: WARNING: listening on " << options.listen
              << " over plain HTTP: anyone who can watch the network can read the token and "
              << (options.read_only ? "watch the robot" : "drive the robot") << "\n";
  }
  json world = nullptr;
  if (!options.world.empty()) {
    auto loaded = sim::load_world(options.world);
    if (!loaded) {
      std::cerr << "corvidctl dashboard: " << loaded.error() << "\n";
      return 2;
    }
    world = world_json(*loaded);
  }
  // A daemon that is not there at all is a mistake to report now; one that
  // goes away later is shown on the page and retried.
  if (const auto probe = exchange(options.socket, R"({"request":"status"})", kCommandTimeout); !probe) {
    std::cerr << "corvidctl dashboard: " << probe.error() << "\n";
    return 1;
  }

  // Every thread started from here on inherits the mask, so only sigwait
  // below sees SIGINT and SIGTERM.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  auto token = new_token();
  if (!token) {
    std::cerr << "corvidctl dashboard: " << token.error() << "\n";
    return 1;
  }
  auto session = new_token();
  if (!session) {
    std::cerr << "corvidctl dashboard: " << session.error() << "\n";
    return 1;
  }
  RequestGuard guard{*token, options.allow_hosts, *session};
  guard.hosts.push_back(address->host);
  DaemonLink link(options.socket);
  httplib::Server server;
  // Made by the listening thread before it accepts; read by the handlers.
  std::atomic<ConnectionPool*> pool{nullptr};
  server.new_task_queue = [&pool] {
    auto* made = new ConnectionPool(kMaxEventStreams + kButtonThreads, kConnectionsPerClient);
    pool = made;
    return made;
  };
  server.set_payload_max_length(kMaxBodyBytes);
  server.set_keep_alive_timeout(kIdleSeconds);
  server.set_read_timeout(kIdleSeconds, 0);
  server.set_pre_routing_handler([&guard, &pool](const httplib::Request& req, httplib::Response& res) {
    const std::string host = req.get_header_value("Host");
    std::string refused = guard.check_host(host);
    if (refused.empty()) refused = guard.check_origin(req.get_header_value("Origin"), host);
    if (!refused.empty()) {
      reply_json(res, 403, {{"ok", false}, {"error", refused}});
      return httplib::Server::HandlerResponse::Handled;
    }
    const bool command = req.method == "POST" && req.path == "/api/request" &&
                         guard.check_token(req.get_header_value(kTokenHeader)).empty();
    if (pool.load()->admit(req.remote_addr, command)) return httplib::Server::HandlerResponse::Unhandled;
    reply_json(res, 503,
               {{"ok", false},
                {"error", req.remote_addr + " already holds " + std::to_string(kConnectionsPerClient) +
                              " connections to this dashboard; close a page"}});
    return httplib::Server::HandlerResponse::Handled;
  });
  const json config{{"read_only", options.read_only}, {"robot", robot_json()}, {"world", world}};
  for (std::size_t i = 0; i < kAssetCount; ++i) {
    const Asset& a = kAssets[i];
    // The page itself is open to all: it holds nothing but the code that
    // trades the token for a session.
    const bool open = std::strcmp(a.path, "/") == 0;
    server.Get(a.path, [&a, &guard, open](const httplib::Request& req, httplib::Response& res) {
      if (!open && !in_session(guard, req, res)) return;
      res.set_header("Cache-Control", "no-store");
      res.set_content(reinterpret_cast<const char*>(a.data), a.size, a.content_type);
    });
  }
  server.Get("/api/config", [&config, &guard](const httplib::Request& req, httplib::Response& res) {
    if (in_session(guard, req, res)) res.set_content(config.dump(), "application/json");
  });
  server.Post("/api/session", [&guard](const httplib::Request& req, httplib::Response& res) {
    if (const std::string refused = guard.check_token(req.get_header_value(kTokenHeader)); !refused.empty()) {
      reply_json(res, 403, {{"ok", false}, {"error", refused}});
      return;
    }
    res.set_header("Set-Cookie", guard.session_set_cookie(req.get_header_value("Host")));
    res.set_header("Cache-Control", "no-store");
    reply_json(res, 200, {{"ok", true}});
  });
  std::atomic<int> streams{0};
  server.Get("/events", [&](const httplib::Request& req, httplib::Response& res) {
    serve_events(link, guard, streams, req, res);
  });
  server.Post("/api/request",
              [&](const httplib::Request& req, httplib::Response& res) { forward(options, guard, req, res); });

  // cpp-httplib's default is SO_REUSEPORT, which lets a second dashboard
  // bind the same port and silently take half of the connections;
  // SO_REUSEADDR alone still allows a restart while old connections linger.
  server.set_socket_options([](int fd) {
    const int yes = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  int port = address->port;
  errno = 0;
  if (port == 0) {
    port = server.bind_to_any_port(address->host);
  } else if (!server.bind_to_port(address->host, port)) {
    port = -1;
  }
  if (port <= 0) {
    std::cerr << "corvidctl dashboard: cannot listen on " << options.listen << ": "
              << (errno != 0 ? std::strerror(errno) : "bind failed") << "\n";
    return 1;
  }
  // The token goes in the fragment, which the browser keeps to itself: it
  // reaches neither a proxy's log nor another site as a Referer.
  std::cout << "corvidctl dashboard: " << url_of(*address, port) << "#token=" << guard.token << " bridging "
            << options.socket << (options.read_only ? " (read-only)" : "") << std::endl;
  std::thread serving([&server] { server.listen_after_bind(); });
  int received = 0;
  sigwait(&stop_signals, &received);
  link.stop();
  server.stop();
  serving.join();
  return 0;
}

}  // namespace corvid::dashboard
