// corvidctl dashboard without a browser (tests/dashboard/browser_test.cjs has one): its
// address checks, its refusals, what it passes to corvidd and what it shows when corvidd goes away.
#include "daemon_harness.hpp"
#include "listen_address.hpp"
#include "real_time_bounds.hpp"
#include "request_guard.hpp"
#include "test_paths.hpp"
#include "test_support.hpp"

#include <httplib.h>
#include <catch2/catch.hpp>

#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <iostream>
#include <thread>

namespace corvid::test {
namespace {

using dashboard::parse_listen_address;

TEST_CASE("listen addresses: loopback is recognised, anything else is named", "[dashboard]") {
  auto a = parse_listen_address("127.0.0.1:8080");
  REQUIRE(a);
  CHECK(a->host == "127.0.0.1");
  CHECK(a->port == 8080);
  CHECK(a->loopback);
  CHECK(parse_listen_address("127.3.2.1:1")->loopback);
  CHECK(parse_listen_address("localhost:0")->host == "127.0.0.1");
  CHECK(parse_listen_address("[::1]:8080")->loopback);
  CHECK_FALSE(parse_listen_address("0.0.0.0:8080")->loopback);
  CHECK_FALSE(parse_listen_address("192.168.1.5:8080")->loopback);
  CHECK_FALSE(parse_listen_address("[::]:8080")->loopback);
  CHECK_THAT(parse_listen_address("8080").error(), Catch::Contains("HOST:PORT"));
  CHECK_THAT(parse_listen_address("127.0.0.1:").error(), Catch::Contains("HOST:PORT"));
  CHECK_THAT(parse_listen_address("127.0.0.1:65536").error(), Catch::Contains("not a port"));
  CHECK_THAT(parse_listen_address("127.0.0.1:80x").error(), Catch::Contains("not a port"));
  CHECK_THAT(parse_listen_address("robot.local:8080").error(), Catch::Contains("not an IPv4 address"));
  CHECK_THAT(parse_listen_address("[fe80::zz]:8080").error(), Catch::Contains("not an IPv6 address"));
}

// The exit code and what corvidctl dashboard said on stderr.
std::pair<int, std::string> refused(const fs::path& dir, std::vector<std::string> args) {
  args.insert(args.begin(), {corvid::test::corvidctl_path(), "--socket", (dir / "control.sock").string(), "dashboard"});
  Child c(args, {}, dir / "dashboard.err");
  const int code = c.wait(std::chrono::seconds(10));
  return {code, slurp(dir / "dashboard.err")};
}

// corvidctl dashboard on a loopback port it picks itself (port 0, so that
// no other test can take a port found free first), answering, with the
// port and the token it printed in its address.
struct StartedDashboard {
  int port = 0;
  std::string token;
  std::unique_ptr<Child> child;
};

StartedDashboard start_dashboard(const fs::path& dir, std::vector<std::string> extra) {
  static int started = 0;
  const std::string name = "dashboard-" + std::to_string(++started);
  std::vector<std::string> args{corvid::test::corvidctl_path(),
                                "--socket",
                                (dir / "control.sock").string(),
                                "dashboard",
                                "--listen",
                                "127.0.0.1:0"};
  args.insert(args.end(), extra.begin(), extra.end());
  const fs::path out = dir / (name + ".out");
  StartedDashboard d;
  d.child = std::make_unique<Child>(args, std::vector<std::string>{}, dir / name, out);
  const std::string address = "http://127.0.0.1:";
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (d.token.empty() && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const std::string said = slurp(out);
    const auto at = said.find("/#token=");
    const auto host = said.find(address);
    if (at == std::string::npos || host == std::string::npos) continue;
    d.port = std::stoi(said.substr(host + address.size()));
    d.token = said.substr(at + 8, 32);
  }
  REQUIRE(d.token.size() == 32);
  REQUIRE(d.port > 0);
  return d;
}

struct Dashboard {
  Dashboard(const fs::path& dir, std::vector<std::string> extra) : Dashboard(start_dashboard(dir, std::move(extra))) {}
  explicit Dashboard(StartedDashboard started)
      : port(started.port), http("127.0.0.1", port), token(std::move(started.token)), child(std::move(started.child)) {
    http.set_default_headers({{"X-Corvid-Token", token}});
  }
  httplib::Result post(const json& request) { return http.Post("/api/request", request.dump(), "application/json"); }
  // Reads /events until `needle` has come by or `timeout` passed.
  bool events_show(const std::string& needle, std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    std::string seen;
    httplib::Client stream("127.0.0.1", port);
    stream.set_default_headers({{"X-Corvid-Token", token}});
    stream.Get("/events", [&](const char* data, std::size_t size) {
      seen.append(data, size);
      return seen.find(needle) == std::string::npos && std::chrono::steady_clock::now() < until;
    });
    return seen.find(needle) != std::string::npos;
  }
  int port;
  httplib::Client http;
  std::string token;
  std::unique_ptr<Child> child;
};

// One TCP connection to a dashboard, spoken to byte by byte as a browser or
// a stray client would, without cpp-httplib's client: many of those in one
// process share its regexes, which ThreadSanitizer cannot see synchronised
// inside the uninstrumented library.
struct RawConnection {
  explicit RawConnection(int port) : fd(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0)) {
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected = ::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
  }
  ~RawConnection() { ::close(fd); }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;
  bool send(const std::string& request) const {
    return connected &&
           ::send(fd, request.data(), request.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(request.size());
  }
  // Reads until `ends` is in what came, the peer closed or `timeout` passed;
  // all that came.
  std::string read_until(const std::string& ends, std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (received.find(ends) == std::string::npos && !closed) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
      pollfd p{fd, POLLIN, 0};
      if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
      char buffer[4096];
      const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
      if (n <= 0) closed = true;
      if (n > 0) received.append(buffer, static_cast<std::size_t>(n));
    }
    return received;
  }
  int fd;
  bool connected = false;
  bool closed = false;
  std::string received;
};

std::string get_request(const std::string& path, int port, const std::string& headers = "") {
  return "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n" + headers + "\r\n";
}

TEST_CASE("corvidctl dashboard refuses bad input with a reason", "[dashboard]") {
  const auto dir = scratch_dir("dashboard_refusals");
  auto [code, err] = refused(dir, {"--listen", "0.0.0.0:8080"});
  CHECK(code == 2);
  CHECK_THAT(err, Catch::Contains("not a loopback address") && Catch::Contains("--listen-any"));
  // Allowed, with a warning, and then it still wants its daemon.
  std::tie(code, err) = refused(dir, {"--listen", "0.0.0.0:0", "--listen-any"});
  CHECK(code == 1);
  CHECK_THAT(err, Catch::Contains("WARNING") && Catch::Contains("plain HTTP"));
  std::tie(code, err) = refused(dir, {"--listen", "localhost"});
  CHECK(code == 2);
  CHECK_THAT(err, Catch::Contains("HOST:PORT"));
  std::tie(code, err) = refused(dir, {"--listen", "127.0.0.1:0"});
  CHECK(code == 1);
  CHECK_THAT(err, Catch::Contains("cannot connect") && Catch::Contains("is corvidd running?"));
  { std::ofstream(dir / "bad.toml") << "name = \"x\"\n[[walls]]\npoints = [[0.0, 0.0]]\n"; }
  std::tie(code, err) = refused(dir, {"--world", (dir / "bad.toml").string()});
  CHECK(code == 2);
  CHECK_THAT(err, Catch::Contains("bad.toml"));
  std::tie(code, err) = refused(dir, {"--world", (dir / "missing.toml").string()});
  CHECK(code == 2);
  CHECK_THAT(err, Catch::Contains("missing.toml"));
}

TEST_CASE("corvidctl dashboard passes the buttons' requests on and shows a lost daemon", "[dashboard]") {
  const auto dir = scratch_dir("dashboard_bridge");
  auto daemon = std::make_unique<SimDaemon>(dir, shipped_config());
  REQUIRE(daemon->ask(R"({"request":"set_mode","mode":"goal"})")["ok"] == true);

  Dashboard watching(dir, {"--read-only"});
  auto r = watching.post({{"request", "set_goal"}, {"goal", "maximize_distances"}});
  REQUIRE(r);
  CHECK(r->status == 403);
  CHECK_THAT(r->body, Catch::Contains("read-only"));
  CHECK(daemon->status()["goal"] == "hold_distance");
  r = watching.post({{"request", "model_info"}});
  REQUIRE(r);
  CHECK(json::parse(r->body)["hidden"].is_number());

  Dashboard driving(dir, {});
  r = driving.post({{"request", "set_goal"}, {"goal", "maximize_distances"}});
  REQUIRE(r);
  CHECK(r->status == 200);
  CHECK(json::parse(r->body) == json{{"ok", true}});
  CHECK(daemon->status()["goal"] == "maximize_distances");
  // The daemon's own words come back.
  r = driving.post({{"request", "set_mode"}, {"mode", "sideways"}});
  REQUIRE(r);
  CHECK_THAT(r->body, Catch::Contains("set_mode needs \\\"mode\\\""));
  r = driving.post({{"request", "fault"}, {"device", "bus"}, {"fault", "stuck"}});
  REQUIRE(r);
  CHECK(r->status == 400);
  // Its "forget the room" button reaches the daemon, which says who asked.
  r = driving.post({{"request", "forget"}});
  REQUIRE(r);
  CHECK(r->status == 200);
  CHECK(daemon->log_shows("to forget what the governor remembers of the room"));

  // Its port is taken: said so, and the first dashboard keeps serving.
  auto [code, err] = refused(dir, {"--listen", "127.0.0.1:" + std::to_string(driving.port)});
  CHECK(code == 1);
  CHECK_THAT(err, Catch::Contains("cannot listen on 127.0.0.1:" + std::to_string(driving.port)));

  CHECK(driving.events_show(R"("event":"step")", std::chrono::seconds(10)));
  CHECK(driving.events_show(R"({"connected":true,"error":""})", std::chrono::seconds(10)));
  REQUIRE(daemon->stop() == 0);
  daemon.reset();
  CHECK(driving.events_show(R"("connected":false)", std::chrono::seconds(10)));
  r = driving.post({{"request", "pause"}});
  REQUIRE(r);
  CHECK(r->status == 502);
  CHECK_THAT(r->body, Catch::Contains("is corvidd running?"));
  // Back again: the dashboard finds it without being restarted.
  daemon = std::make_unique<SimDaemon>(dir, shipped_config());
  CHECK(driving.events_show(R"({"connected":true,"error":""})", std::chrono::seconds(10)));
}

TEST_CASE("request guard: loopback and named hosts, same origin, the exact token", "[dashboard]") {
  const dashboard::RequestGuard guard{"0123456789abcdef0123456789abcdef", {"robot.local"}};
  CHECK(guard.check_host("127.0.0.1:8080").empty());
  CHECK(guard.check_host("localhost:9000").empty());  // ssh -L from another local port
  CHECK(guard.check_host("[::1]:8080").empty());
  CHECK(guard.check_host("ROBOT.local:8080").empty());
  CHECK_THAT(guard.check_host("attacker.example:8080"), Catch::Contains("attacker.example"));
  CHECK_FALSE(guard.check_host("127.0.0.1.attacker.example").empty());
  CHECK_FALSE(guard.check_host("").empty());
  CHECK(guard.check_origin("", "127.0.0.1:8080").empty());
  CHECK(guard.check_origin("http://127.0.0.1:8080", "127.0.0.1:8080").empty());
  CHECK_THAT(guard.check_origin("http://127.0.0.1:8081", "127.0.0.1:8080"), Catch::Contains("127.0.0.1:8081"));
  CHECK_FALSE(guard.check_origin("null", "127.0.0.1:8080").empty());
  CHECK(guard.check_token("0123456789abcdef0123456789abcdef").empty());
  CHECK_THAT(guard.check_token(""), Catch::Contains("no token"));
  CHECK_THAT(guard.check_token("0123456789abcdef0123456789abcdee"), Catch::Contains("wrong token"));
  CHECK_THAT(guard.check_token("0123456789abcdef0123456789abcdef0"), Catch::Contains("wrong token"));
  const auto a = dashboard::new_token(), b = dashboard::new_token();
  REQUIRE((a && b));
  CHECK(a->size() == 32);
  CHECK(*a != *b);
}

TEST_CASE("the dashboard refuses what a page of another origin can send, and its own page still drives",
          "[dashboard]") {
  const auto dir = scratch_dir("dashboard_guard");
  SimDaemon daemon(dir, shipped_config());
  REQUIRE(daemon.ask(R"({"request":"set_mode","mode":"goal"})")["ok"] == true);
  Dashboard d(dir, {});
  const std::string explore = R"({"request":"set_mode","mode":"explore"})";
  const std::string here = "127.0.0.1:" + std::to_string(d.port);
  auto status_of = [&](const httplib::Result& r) { return r ? r->status : -1; };

  // What a page elsewhere can send without a preflight: text/plain or a
  // form, no custom header.
  httplib::Client bare("127.0.0.1", d.port);
  CHECK(status_of(bare.Post("/api/request", explore, "text/plain")) == 415);
  CHECK(status_of(bare.Post("/api/request", "request=set_mode&mode=explore", "application/x-www-form-urlencoded")) ==
        415);
  CHECK(status_of(d.http.Post("/api/request", explore, "text/plain")) == 415);
  auto r = bare.Post("/api/request", explore, "application/json");
  CHECK(status_of(r) == 403);
  CHECK_THAT(r->body, Catch::Contains("no token"));
  CHECK(status_of(bare.Post("/api/request", {{"X-Corvid-Token", std::string(32, '0')}}, explore, "application/json")) ==
        403);
  // A page of another origin that has the token still may not.
  CHECK(status_of(d.http.Post("/api/request", {{"Origin", "http://127.0.0.1:1"}}, explore, "application/json")) == 403);
  // A DNS-rebinding name reads nothing and sends nothing.
  const httplib::Headers rebound{{"Host", "attacker.example:" + std::to_string(d.port)}};
  CHECK(status_of(d.http.Post("/api/request", rebound, explore, "application/json")) == 403);
  CHECK(status_of(d.http.Get("/events", rebound)) == 403);
  CHECK(status_of(d.http.Get("/", rebound)) == 403);
  CHECK(status_of(bare.Get("/events")) == 403);
  // A body no button sends is not read.
  CHECK(status_of(d.http.Post("/api/request", std::string(64 * 1024, ' '), "application/json")) == 413);
  CHECK(daemon.status()["mode"] == "goal");

  // The dashboard's own page: its origin, the token, JSON.
  r = d.http.Post("/api/request", {{"Origin", "http://" + here}}, explore, "application/json");
  CHECK(status_of(r) == 200);
  CHECK(daemon.status()["mode"] == "explore");
}

TEST_CASE("open pages cannot take the threads the buttons need", "[dashboard][alone][dashboard_streams]") {
  // Its answers are timed (pages answered within 10 s, a pause within 3 s),
  // and under ThreadSanitizer on 2 cores the capped pages were not turned
  // away in time (twice, 2026-12-17): judged natively and under ASan only,
  // a skip that tests/allowed-skips must name (its own ctest entry).
  if (kSanitized && !kAddressSanitized) {
    std::cout << "SKIPPED: stream cap: its answers are timed, not judged under ThreadSanitizer\n";
    SUCCEED("skipped");
    return;
  }
  const auto dir = scratch_dir("dashboard_streams");
  SimDaemon daemon(dir, shipped_config());
  REQUIRE(daemon.ask(R"({"request":"set_mode","mode":"goal"})")["ok"] == true);
  Dashboard d(dir, {});
  std::atomic<bool> done{false};
  std::atomic<int> streaming{0}, turned_away{0};
  std::vector<std::thread> pages;
  // Eight tabs, all from 127.0.0.1 as through ssh -L: four stream, the
  // others are turned away by the stream cap or the per-client limit.
  for (int i = 0; i < 8; ++i) {
    pages.emplace_back([&] {
      RawConnection page(d.port);
      page.send(get_request("/events", d.port, "X-Corvid-Token: " + d.token + "\r\nAccept: text/event-stream\r\n"));
      // The status line, then hold the stream open as a tab would.
      const std::string answer = page.read_until("\r\n", std::chrono::seconds(10));
      const bool ok = answer.rfind("HTTP/1.1 200", 0) == 0;
      if (ok) ++streaming;
      // Counted once the dashboard has closed it, so the pause below does
      // not race a connection that is still going away.
      if (answer.rfind("HTTP/1.1 503", 0) == 0 && page.read_until("never sent", std::chrono::seconds(10)).size() > 0 &&
          page.closed) {
        ++turned_away;
      }
      while (ok && !done.load()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    });
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (streaming + turned_away < 8 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  CHECK(streaming == 4);
  CHECK(turned_away == 4);
  d.http.set_read_timeout(3, 0);
  const auto r = d.post({{"request", "pause"}});
  CHECK((r && r->status == 200));
  CHECK(daemon.status()["mode"] == "paused");
  done = true;
  for (auto& p : pages) p.join();
}

TEST_CASE("every route but the page needs the token or the session it is traded for", "[dashboard]") {
  const auto dir = scratch_dir("dashboard_session");
  SimDaemon daemon(dir, shipped_config());
  Dashboard d(dir, {});
  httplib::Client bare("127.0.0.1", d.port);
  auto status_of = [](const httplib::Result& r) { return r ? r->status : -1; };
  auto r = bare.Get("/");
  REQUIRE(status_of(r) == 200);
  CHECK_THAT(r->body, Catch::Contains("/api/session"));
  for (const char* path : {"/dashboard.js", "/dashboard.css", "/api/config", "/events"}) {
    r = bare.Get(path);
    CHECK(status_of(r) == 403);
    CHECK_THAT(r->body, Catch::Contains("no session"));
  }
  // The token no longer opens anything from a URL.
  CHECK(status_of(bare.Get("/events?token=" + d.token)) == 403);
  CHECK(status_of(bare.Post("/api/session", "", "application/json")) == 403);
  CHECK(status_of(bare.Post("/api/session", {{"X-Corvid-Token", std::string(32, '0')}}, "", "application/json")) ==
        403);

  r = d.http.Post("/api/session", "", "application/json");
  REQUIRE(status_of(r) == 200);
  const std::string set = r->get_header_value("Set-Cookie");
  const std::string name = "corvid_session_" + std::to_string(d.port) + "=";
  REQUIRE(set.rfind(name, 0) == 0);
  const std::string session = set.substr(name.size(), 32);
  CHECK(set == name + session + "; Path=/; HttpOnly; SameSite=Strict");
  CHECK(session != d.token);
  // Named for the port the browser used: another forward, another cookie.
  r = d.http.Post("/api/session", {{"Host", "localhost:9001"}}, "", "application/json");
  REQUIRE(status_of(r) == 200);
  CHECK(r->get_header_value("Set-Cookie").rfind("corvid_session_9001=" + session + ";", 0) == 0);
  const httplib::Headers cookie{{"Cookie", "other=1; " + name + session}};
  r = bare.Get("/api/config", cookie);
  REQUIRE(status_of(r) == 200);
  CHECK(json::parse(r->body)["read_only"] == false);
  CHECK(status_of(bare.Get("/dashboard.js", cookie)) == 200);
  std::string streamed;
  bare.Get("/events", cookie, [&](const char* data, std::size_t size) {
    streamed.append(data, size);
    return streamed.find("event: history") == std::string::npos;
  });
  CHECK_THAT(streamed, Catch::Contains("event: history"));
  // Another dashboard's cookie on the same host, or an old one, opens nothing.
  r = bare.Get("/api/config", {{"Cookie", "corvid_session_1=" + session}});
  CHECK(status_of(r) == 403);
  r = bare.Get("/api/config", {{"Cookie", name + std::string(32, '0')}});
  CHECK(status_of(r) == 403);
  CHECK_THAT(r->body, Catch::Contains("restarted since"));
  // A command needs the token's header, which no other page can send; the
  // cookie, which the browser adds by itself, is not enough.
  r = bare.Post("/api/request", cookie, R"({"request":"pause"})", "application/json");
  CHECK(status_of(r) == 403);
  CHECK(daemon.status()["mode"] != "paused");
}

TEST_CASE("idle connections give their thread back, and one client holds at most six", "[dashboard]") {
  const auto dir = scratch_dir("dashboard_clients");
  SimDaemon daemon(dir, shipped_config());
  REQUIRE(daemon.ask(R"({"request":"set_mode","mode":"goal"})")["ok"] == true);
  Dashboard d(dir, {});
  {
    // Connected, never a byte sent: closed by the dashboard, not held.
    RawConnection idle(d.port);
    REQUIRE(idle.connected);
    const auto since = std::chrono::steady_clock::now();
    idle.read_until("never sent", std::chrono::seconds(10));
    const auto held_ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - since).count();
    CHECK(idle.closed);
    CHECK(held_ms >= 1500);
    CHECK(held_ms < 4000);
    std::cout << "idle connection closed by the dashboard after " << held_ms << " ms\n";
  }
  // Six kept-alive connections with a request each: a seventh is refused,
  // the operator's pause is not.
  std::vector<std::unique_ptr<RawConnection>> held;
  for (int i = 0; i < 6; ++i) {
    held.push_back(std::make_unique<RawConnection>(d.port));
    REQUIRE(held.back()->send(get_request("/", d.port)));
    CHECK(held.back()->read_until("</html>", std::chrono::seconds(5)).rfind("HTTP/1.1 200", 0) == 0);
  }
  RawConnection seventh(d.port);
  REQUIRE(seventh.send(get_request("/", d.port)));
  const std::string refused = seventh.read_until("close a page", std::chrono::seconds(5));
  CHECK(refused.rfind("HTTP/1.1 503", 0) == 0);
  CHECK_THAT(refused, Catch::Contains("127.0.0.1 already holds 6 connections"));
  const auto r = d.post({{"request", "pause"}});
  CHECK((r && r->status == 200));
  CHECK(daemon.status()["mode"] == "paused");
  // Once they idle out, the client is welcome again.
  for (auto& c : held) c->read_until("never sent", std::chrono::seconds(10));
  RawConnection later(d.port);
  REQUIRE(later.send(get_request("/", d.port)));
  CHECK(later.read_until("\r\n", std::chrono::seconds(5)).rfind("HTTP/1.1 200", 0) == 0);
}

}  // namespace
}  // namespace corvid::test
