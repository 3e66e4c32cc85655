// corvidd's control socket under load: what a request line may carry, who
// keeps a slot, and what the journal says about who asked.
#include "control_protocol.hpp"

#include "corvid/base64.hpp"
#include "corvid/ensemble.hpp"
#include "corvid/model_file.hpp"

#include "daemon_harness.hpp"
#include "test_paths.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <memory>
#include <thread>
#include <vector>

namespace corvid::test {
namespace {

TEST_CASE("model load carries the largest ensemble the key table allows", "[control]") {
  // 8 members of 32 hidden units with the change inputs and three frames
  // (version 3, 40 inputs), each 8 + 4 * (32*40 + 32 + 8*32 + 8) bytes,
  // behind the 56-byte header and before the CRC.
  CHECK(kMaxModelFileBytes == 56 + 8 * (8 + 4 * 1576) + 4);
  CHECK(kMaxModelFileBytes == 50556);
  Rng rng(24);
  ForwardEnsemble largest;
  for (int k = 0; k < kMaxEnsemble; ++k) largest.add(ForwardModel::random(kMaxHidden, rng, 0.5F, InputLayout{true, 3}));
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
  Child load({corvid::test::corvidctl_path(), "--socket", (dir / "control.sock").string(), "model", "load",
              (dir / "largest.bin").string()},
             {}, dir / "load.err", dir / "load.out");
  const int code = load.wait(std::chrono::seconds(20));
  const std::string said = slurp(dir / "load.out") + slurp(dir / "load.err");
  INFO(said);
  // Read whole and put to the gate, which a fresh daemon cannot pass: it
  // has no frames to verify on. A line too long would be refused before.
  CHECK(code == 1);
  CHECK_THAT(said, Catch::Contains("largest.bin: refused: the experience log has 0 usable pairs"));
  CHECK_THAT(said, !Catch::Contains("longer than"));
}

TEST_CASE("corvidctl gives up on a daemon that does not answer", "[control]") {
  const auto dir = scratch_dir("control_silent_daemon");
  // Takes the connection and the request, never answers: a socket thread
  // stuck behind something slow.
  const int silent = bound_socket(SOCK_STREAM, dir / "control.sock");
  REQUIRE(::listen(silent, 4) == 0);
  Child ctl({corvid::test::corvidctl_path(), "--socket", (dir / "control.sock").string(), "--timeout", "0.5", "pause"},
            {}, dir / "ctl.err");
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
  CHECK(daemon.log_shows("paused " + me));
  const std::string log = daemon.log();
  CHECK_THAT(log, Catch::Contains("mode set to explore " + me));
  CHECK_THAT(log, Catch::Contains("paused " + me));
}

std::string idle_timeout(int seconds) {
  return replace(shipped_config(), "idle_timeout_s = 10", "idle_timeout_s = " + std::to_string(seconds));
}

using std::chrono::milliseconds;
using std::chrono::seconds;
using std::chrono::steady_clock;

TEST_CASE("a client without a whole line for control.idle_timeout_s loses its slot", "[control]") {
  const auto dir = scratch_dir("control_idle");
  const fs::path socket = dir / "control.sock";
  SimDaemon daemon(dir, idle_timeout(1));  // its own client is the 32nd slot
  std::vector<std::unique_ptr<Client>> silent;
  for (int i = 0; i < 29; ++i) silent.push_back(std::make_unique<Client>(socket));
  Client partial(socket);
  partial.send(R"({"request":"sta)");
  Client answered(socket);
  REQUIRE(answered.ask(R"({"request":"status"})")["ok"] == true);
  const auto answered_at = steady_clock::now();

  // One deadline for all: the timeout is 1 s, the rest is a loaded machine's.
  const auto until = steady_clock::now() + seconds(20);
  auto left = [&] { return std::chrono::duration_cast<milliseconds>(until - steady_clock::now()); };
  CHECK(answered.closed_within(left()));
  const auto answered_closed_at = steady_clock::now();
  CHECK(partial.closed_within(left()));
  CHECK_THAT(partial.said, Catch::Contains("within 1 s (control.idle_timeout_s): closed"));
  int closed = 0;
  for (auto& c : silent) closed += c->closed_within(left()) ? 1 : 0;
  CHECK(closed == 29);
  // Counted from its last answer, not from the connection: not closed early.
  CHECK(answered_closed_at - answered_at >= milliseconds(900));

  // The slots are free again: a subscriber is taken (a spare slot would
  // refuse it), and a subscriber, never idle, keeps its slot.
  Client watcher(socket);
  REQUIRE(watcher.ask(R"({"request":"subscribe"})")["ok"] == true);
  const auto watching_until = steady_clock::now() + seconds(2);
  while (steady_clock::now() < watching_until) CHECK_FALSE(watcher.line(seconds(5)).empty());
}

TEST_CASE("with all 32 slots held, a pause is still answered on a spare one", "[control]") {
  const auto dir = scratch_dir("control_spare");
  const fs::path socket = dir / "control.sock";
  SimDaemon daemon(dir, idle_timeout(3600));
  REQUIRE(daemon.ask(R"({"request":"set_mode","mode":"explore"})")["ok"] == true);
  // The harness's client, 30 silent ones and one answered: 32, all taken
  // by the time the answer comes (the daemon accepts in order).
  std::vector<std::unique_ptr<Client>> holders;
  for (int i = 0; i < 31; ++i) holders.push_back(std::make_unique<Client>(socket));
  REQUIRE(holders.back()->ask(R"({"request":"status"})")["ok"] == true);

  Client pauser(socket);
  REQUIRE(pauser.connected());
  const auto asked = steady_clock::now();
  const json paused = pauser.ask(R"({"request":"pause"})", seconds(5));
  INFO(paused.dump());
  CHECK(paused["ok"] == true);
  CHECK(steady_clock::now() - asked < seconds(5));
  // A spare slot serves one request and is closed (an ordinary one would
  // wait an hour).
  CHECK(pauser.closed_within(seconds(5)));
  CHECK(Client(socket).ask(R"({"request":"status"})")["mode"] == "paused");
  CHECK_THAT(daemon.log(), Catch::Contains("paused by uid"));

  // What would hold a spare slot is refused there, with the reason.
  const json refused = Client(socket).ask(R"({"request":"subscribe"})");
  CHECK(refused["ok"] == false);
  CHECK_THAT(refused.value("error", ""), Catch::Contains("all 32 control slots are taken"));

  // Silent clients in every spare slot too: a newcomer takes the oldest's.
  std::vector<std::unique_ptr<Client>> squatters;
  for (int i = 0; i < 6; ++i) squatters.push_back(std::make_unique<Client>(socket));
  Client again(socket);
  CHECK(again.ask(R"({"request":"pause"})", seconds(5))["ok"] == true);
  // A silent spare is closed after its 2 s.
  CHECK(squatters.back()->closed_within(seconds(20)));

  // An ordinary slot once a holder leaves.
  holders.front().reset();
  const auto until = steady_clock::now() + seconds(20);
  json subscribed;
  while (steady_clock::now() < until) {
    subscribed = Client(socket).ask(R"({"request":"subscribe"})");
    if (subscribed["ok"] == true) break;
    std::this_thread::sleep_for(milliseconds(20));
  }
  CHECK(subscribed["ok"] == true);
}

TEST_CASE("a pause is answered while a slow model load is being verified", "[control]") {
  const auto dir = scratch_dir("control_slow_load");
  const fs::path socket = dir / "control.sock";
  // A long log and a gate over nearly all of it, and the largest ensemble:
  // the verification takes a while on any machine.
  constexpr int kFrames = 60000;
  constexpr int kVerify = kFrames - 2000;
  corvid::test::write_corridor_log(dir / "state" / "experience", kFrames, 9);
  std::string text = replace(shipped_config(), "verify_pairs = 300", "verify_pairs = " + std::to_string(kVerify));
  text = replace(text, "max_frames = 20000", "max_frames = " + std::to_string(kFrames + 1000));
  SimDaemon daemon(dir, text);
  Rng rng(11);
  ForwardEnsemble largest;
  for (int k = 0; k < kMaxEnsemble; ++k) largest.add(ForwardModel::random(kMaxHidden, rng));
  const auto bytes = serialize_model(largest, {});
  const std::string load =
      json{{"request", "model_load"}, {"name", "slow.bin"}, {"model", base64_encode(bytes.data(), bytes.size())}}
          .dump();

  Client loader(socket);
  const auto load_asked = steady_clock::now();
  loader.send(load + "\n");
  // The daemon has begun reading the log and verifying.
  REQUIRE(daemon.log_shows("model slow.bin offered by", seconds(30)));

  Client pauser(socket);
  const auto pause_asked = steady_clock::now();
  const json paused = pauser.ask(R"({"request":"pause"})", seconds(120));
  const auto pause_took = steady_clock::now() - pause_asked;
  CHECK(paused["ok"] == true);
  // Answered while the load still verifies: its answer is not there yet.
  CHECK_FALSE(loader.readable(milliseconds(0)));
  // A second load or a reload meanwhile is told what runs, not queued.
  const json busy = Client(socket).ask(load, seconds(120));
  CHECK_THAT(busy.value("error", ""), Catch::Contains("busy: a model load asked for by uid"));
  const json reload_busy = Client(socket).ask(R"({"request":"reload"})", seconds(120));
  CHECK_THAT(reload_busy.value("error", ""), Catch::Contains("busy: a model load"));
  CHECK(Client(socket).ask(R"({"request":"status"})")["mode"] == "paused");

  // The load's own answer still comes, with the gate's figures.
  const json loaded = json::parse(loader.line(seconds(300)), nullptr, false);
  const auto load_took = steady_clock::now() - load_asked;
  INFO(loaded.dump());
  CHECK(loaded["verified_on_pairs"] == kVerify);
  CHECK(loaded.contains("direction_accuracy"));
  const auto ms = [](auto d) { return std::chrono::duration_cast<milliseconds>(d).count(); };
  INFO("pause answered in " << ms(pause_took) << " ms, the load in " << ms(load_took) << " ms");
  CHECK(pause_took < seconds(2));
  CHECK(pause_took * 4 < load_took);
  // Once it has answered, the worker takes the next one.
  CHECK(Client(socket).ask(R"({"request":"reload"})", seconds(60))["ok"] == true);
}

}  // namespace
}  // namespace corvid::test
