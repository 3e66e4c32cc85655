// corvidctl dashboard without a browser: its address checks, its refusals,
// what it passes to corvidd and what it shows when corvidd goes away.
// (tests/dashboard/browser_test.cjs looks at the page itself in chromium.)
#include "daemon_harness.hpp"
#include "listen_address.hpp"
#include "test_support.hpp"

#include <httplib.h>
#include <catch2/catch.hpp>

#include <netinet/in.h>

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
  args.insert(args.begin(), {CORVIDCTL_PATH, "--socket", (dir / "control.sock").string(), "dashboard"});
  Child c(args, {}, dir / "dashboard.err");
  const int code = c.wait(std::chrono::seconds(10));
  return {code, slurp(dir / "dashboard.err")};
}

// A port nobody listens on just now, for a dashboard to take.
int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  ::close(fd);
  return ntohs(a.sin_port);
}

// corvidctl dashboard on a free loopback port, answering.
struct Dashboard {
  Dashboard(const fs::path& dir, std::vector<std::string> extra) : port(free_port()), http("127.0.0.1", port) {
    std::vector<std::string> args{CORVIDCTL_PATH, "--socket", (dir / "control.sock").string(),
                                  "dashboard",    "--listen", "127.0.0.1:" + std::to_string(port)};
    args.insert(args.end(), extra.begin(), extra.end());
    child = std::make_unique<Child>(args, std::vector<std::string>{}, dir / ("dashboard-" + std::to_string(port)));
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!http.Get("/api/config") && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  httplib::Result post(const json& request) { return http.Post("/api/request", request.dump(), "application/json"); }
  // Reads /events until `needle` has come by or `timeout` passed.
  bool events_show(const std::string& needle, std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    std::string seen;
    httplib::Client stream("127.0.0.1", port);
    stream.Get("/events", [&](const char* data, std::size_t size) {
      seen.append(data, size);
      return seen.find(needle) == std::string::npos && std::chrono::steady_clock::now() < until;
    });
    return seen.find(needle) != std::string::npos;
  }
  int port;
  httplib::Client http;
  std::unique_ptr<Child> child;
};

TEST_CASE("corvidctl dashboard refuses bad input with a reason", "[dashboard]") {
  const auto dir = scratch_dir("dashboard_refusals");
  auto [code, err] = refused(dir, {"--listen", "0.0.0.0:8080"});
  CHECK(code == 2);
  CHECK_THAT(err, Catch::Contains("not a loopback address") && Catch::Contains("--listen-any"));
  // Allowed, with a warning, and then it still wants its daemon.
  std::tie(code, err) = refused(dir, {"--listen", "0.0.0.0:0", "--listen-any"});
  CHECK(code == 1);
  CHECK_THAT(err, Catch::Contains("WARNING") && Catch::Contains("without authentication"));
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

}  // namespace
}  // namespace corvid::test
