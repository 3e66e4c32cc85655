// corvidd's control socket under load: what a request line may carry, who
// keeps a slot, and what the journal says about who asked.
#include "control_protocol.hpp"

#include "corvid/base64.hpp"
#include "corvid/ensemble.hpp"
#include "corvid/model_file.hpp"

#include "daemon_harness.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

namespace corvid::test {
namespace {

TEST_CASE("model load carries the largest ensemble the key table allows", "[control]") {
  // 8 members of 16 hidden units, each 8 + 4 * (16*22 + 16 + 8*16 + 8) bytes,
  // behind the 48-byte header and before the CRC.
  CHECK(kMaxModelFileBytes == 48 + 8 * (8 + 4 * 504) + 4);
  CHECK(kMaxModelFileBytes == 16244);
  Rng rng(24);
  ForwardEnsemble largest;
  for (int k = 0; k < kMaxEnsemble; ++k) largest.add(ForwardModel::random(kMaxHidden, rng));
  const auto bytes = serialize_model(largest, {});
  REQUIRE(bytes.size() == kMaxModelFileBytes);

  // Its request line, as corvidctl model load builds it, parses whole.
  const std::string line = json{{"request", "model_load"},
                                {"name", std::string(200, 'm')},
                                {"model", base64_encode(bytes.data(), bytes.size())}}
                               .dump();
  CHECK(line.size() > 21000);
  const auto parsed = parse_request(line);
  REQUIRE(parsed);
  CHECK(parsed->model_file == bytes);
  CHECK_THAT(parse_request(std::string(kMaxRequestBytes + 1, ' ')).error(),
             Catch::Contains("longer than " + std::to_string(kMaxRequestBytes)));

  // To a running daemon: the gate judges it (the figures it names are set
  // before the gate), which it can only do once the whole file has arrived.
  const auto dir = scratch_dir("control_largest_model");
  SimDaemon daemon(dir, shipped_config());
  const json reply = daemon.ask(line);
  INFO(reply.dump());
  CHECK(reply["members"] == kMaxEnsemble);
  CHECK(reply["hidden"] == kMaxHidden);

  // And through corvidctl model load, as scripts/deploy --model hands it over.
  {
    std::ofstream out(dir / "largest.bin", std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  Child load(
      {CORVIDCTL_PATH, "--socket", (dir / "control.sock").string(), "model", "load", (dir / "largest.bin").string()},
      {}, dir / "load.err", dir / "load.out");
  load.wait(std::chrono::seconds(20));
  const std::string said = slurp(dir / "load.out") + slurp(dir / "load.err");
  INFO(said);
  CHECK_THAT(said, Catch::Contains("largest.bin") && !Catch::Contains("longer than"));
  CHECK_THAT(said, Catch::Contains("usable pairs") || Catch::Contains("direction accuracy"));
}

TEST_CASE("corvidctl gives up on a daemon that does not answer", "[control]") {
  const auto dir = scratch_dir("control_silent_daemon");
  // Takes the connection and the request, never answers: a socket thread
  // stuck behind something slow.
  const int silent = bound_socket(SOCK_STREAM, dir / "control.sock");
  REQUIRE(::listen(silent, 4) == 0);
  Child ctl({CORVIDCTL_PATH, "--socket", (dir / "control.sock").string(), "--timeout", "0.5", "pause"}, {},
            dir / "ctl.err");
  CHECK(ctl.wait(std::chrono::seconds(10)) == 1);
  CHECK_THAT(slurp(dir / "ctl.err"), Catch::Contains("did not answer within 0.5 s"));
  ::close(silent);
}

TEST_CASE("the journal names who moved the robot or changed its model", "[control]") {
  const auto dir = scratch_dir("control_who_asked");
  SimDaemon daemon(dir, shipped_config());
  REQUIRE(daemon.ask(R"({"request":"set_mode","mode":"explore"})")["ok"] == true);
  REQUIRE(daemon.ask(R"({"request":"pause"})")["ok"] == true);
  daemon.ask(R"({"request":"model_rollback"})");
  const std::string me = "by uid " + std::to_string(::getuid()) + " pid " + std::to_string(::getpid());
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (daemon.log().find("paused " + me) == std::string::npos && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const std::string log = daemon.log();
  CHECK_THAT(log, Catch::Contains("mode set to explore " + me));
  CHECK_THAT(log, Catch::Contains("paused " + me));
}

}  // namespace
}  // namespace corvid::test
