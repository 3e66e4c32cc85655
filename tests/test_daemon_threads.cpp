// How corvidd's threads end, share the model and feed subscribers: an exception
// escaping a thread stops the tracks and exits non-zero, pipelined rollbacks
// never free the loop's model, and a subscriber that cannot keep up is cut
// off at a line boundary.
#include "fault_support.hpp"
#include "test_support.hpp"

#include "corvid/model_file.hpp"
#include "corvid/rng.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <future>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

using namespace corvid;
using namespace corvid::test;

TEST_CASE("an exception escaping the training thread stops the tracks, says so and exits non-zero") {
  const auto dir = scratch_dir("threads_crash");
  SimDaemon d(dir, explore_config());
  d.status_when([](const json& s) { return s.value("steps", 0) > 5; });
  CHECK(d.ask(R"({"request":"fault","device":"trainer","fault":"crash"})")["ok"] == true);
  const int code = d.child->wait(std::chrono::seconds(20));
  CHECK(code == 1);
  const std::string log = d.log();
  CHECK_THAT(log, Catch::Contains("training thread: uncaught exception: injected fault: trainer crash"));
  CHECK_THAT(log, Catch::Contains("tracks stopped"));
  // The simulated Sabertooth's last packet is the stop.
  CHECK_THAT(log, Catch::Contains("motors 0.00 0.00"));
}

TEST_CASE("a subscriber that does not keep up is cut off between lines, never in the middle of one") {
  const auto dir = scratch_dir("threads_subscriber");
  SimDaemon d(dir, explore_config());
  Client client(dir / "control.sock", false, 4096);
  REQUIRE(client.connected());
  REQUIRE(client.send("{\"request\":\"subscribe\"}\n"));
  // 3000 status requests, megabytes of replies, and not reading them:
  // more than the socket buffers and the daemon's backlog for one client.
  std::string burst;
  for (int i = 0; i < 3000; ++i) burst += "{\"request\":\"status\"}\n";
  REQUIRE(client.send(burst));
  const json s = d.status_when([](const json& j) { return j["control"]["clients_cut_off"].get<int>() >= 1; });
  REQUIRE(s["control"]["clients_cut_off"].get<int>() >= 1);
  const std::string received = client.received_until_closed(std::chrono::seconds(20));
  const bool closed = client.closed();
  CHECK(closed);
  INFO("received " << received.size() << " bytes");
  REQUIRE(received.size() > 1000);
  CHECK(received.back() == '\n');
  std::size_t lines = 0, begin = 0;
  for (std::size_t end; (end = received.find('\n', begin)) != std::string::npos; begin = end + 1) {
    const std::string line = received.substr(begin, end - begin);
    INFO(line);
    CHECK_NOTHROW(json::parse(line));
    ++lines;
  }
  CHECK(lines > 10);
  CHECK(d.stop() == 0);
}

TEST_CASE("pipelined rollbacks and training requests from several clients never take the model from the loop") {
  const auto dir = with_two_models("threads_model_hammer", 5);
  SimDaemon d(dir, explore_config(), {}, {}, "max");
  const std::int64_t start = d.status().value("steps", std::int64_t{0});
  std::vector<std::thread> clients;
  std::mutex replies_mutex;
  std::vector<json> replies;
  for (int c = 0; c < 3; ++c) {
    clients.emplace_back([&] {
      Client client(dir / "control.sock");
      if (!client.connected()) return;
      for (int round = 0; round < 30; ++round) {
        // Three rollbacks and a training request in one write: one socket read.
        const auto answers = client.ask_pipelined(
            "{\"request\":\"model_rollback\"}\n{\"request\":\"model_rollback\"}\n"
            "{\"request\":\"train_now\"}\n{\"request\":\"model_rollback\"}",
            4);
        const std::lock_guard<std::mutex> hold(replies_mutex);
        replies.insert(replies.end(), answers.begin(), answers.end());
      }
    });
  }
  for (auto& t : clients) t.join();
  REQUIRE(replies.size() == 360);
  // Each answered, in order: done, or turned away while a rollback runs
  // (the worker does one at a time) with a word to ask again.
  int done = 0;
  for (const auto& r : replies) {
    INFO(r.dump());
    if (r.value("ok", false)) {
      ++done;
    } else {
      CHECK(r.value("error", std::string{}).rfind("busy: a model rollback", 0) == 0);
    }
  }
  CHECK(done > 0);
  const json s = d.status_when([&](const json& j) { return j.value("steps", std::int64_t{0}) > start + 200; });
  CHECK(s.value("steps", std::int64_t{0}) > start + 200);
  CHECK(d.stop() == 0);
  CHECK_THAT(d.log(), Catch::Contains("rolled back to the previous model"));
}

TEST_CASE("a pause is answered at once while a rollback waits for the trainer's model gate") {
  const auto dir = with_two_models("threads_pause_rollback", 7);
  SimDaemon d(dir, explore_config());
  constexpr int kGateHeldMs = 4000;
  REQUIRE(d.ask(R"({"request":"fault","device":"trainer","fault":"stall","ms":)" + std::to_string(kGateHeldMs) +
                "}")["ok"] == true);
  REQUIRE(d.status_when([](const json& s) {
             return s["training"]["state"].get<std::string>().find("injected stall") != std::string::npos;
           })["training"]["state"]
              .get<std::string>()
              .find("injected stall") != std::string::npos);
  // The rollback on a client of its own: it waits for the gate.
  const auto asked = std::chrono::steady_clock::now();
  auto rollback = std::async(std::launch::async, [&] {
    Client client(dir / "control.sock");
    const json reply = client.ask(R"({"request":"model_rollback"})");
    return std::make_pair(reply, std::chrono::steady_clock::now() - asked);
  });
  // Pauses and resumes from another client while it waits: each answered
  // long before the gate is given back.
  Client operator_client(dir / "control.sock");
  std::chrono::steady_clock::duration slowest{};
  int asked_while_waiting = 0;
  while (rollback.wait_for(std::chrono::milliseconds(100)) == std::future_status::timeout) {
    const auto t0 = std::chrono::steady_clock::now();
    const json reply =
        operator_client.ask(asked_while_waiting % 2 == 0 ? R"({"request":"pause"})" : R"({"request":"resume"})");
    slowest = std::max(slowest, std::chrono::steady_clock::now() - t0);
    CHECK(reply["ok"] == true);
    ++asked_while_waiting;
  }
  const auto [reply, waited] = rollback.get();
  CHECK(reply["ok"] == true);
  const auto ms = [](std::chrono::steady_clock::duration t) {
    return std::chrono::duration_cast<std::chrono::milliseconds>(t).count();
  };
  // The rollback did wait for the gate, so the pauses were asked while it did.
  CHECK(ms(waited) >= kGateHeldMs / 2);
  CHECK(asked_while_waiting >= 10);
  CHECK(ms(slowest) < 1000);
  std::cout << "pause/resume while a rollback waited " << ms(waited) << " ms for the gate: " << asked_while_waiting
            << " answered, slowest " << ms(slowest) << " ms\n";
  CHECK(d.stop() == 0);
}
