// The serial port's waits have deadlines: a write returns once its bytes
// left (or fails at its deadline), a stalled adapter never replays stale
// commands, and draining gives up in time. Against a fake tty output queue
// that empties byte by byte at the line rate, or not at all when stalled.
#include "corvid/drivers/serial_deadline.hpp"

#include <catch2/catch.hpp>

#include <deque>
#include <vector>

using namespace corvid;

namespace {

class FakeQueue final : public OutputQueue {
 public:
  FakeQueue(const Clock& clock, int baud) : clock_(clock), byte_ns_(wire_time_ns(1, baud)) {}
  long put(const std::uint8_t* data, std::size_t size) override {
    advance();
    const std::size_t n = std::min(size, kCapacity - queued_.size());
    queued_.insert(queued_.end(), data, data + n);
    return static_cast<long>(n);
  }
  long waiting() override {
    advance();
    return static_cast<long>(queued_.size());
  }
  int discard() override {
    advance();
    discarded += queued_.size();
    queued_.clear();
    return 0;
  }
  // A USB adapter that stopped taking bytes (or a line held off).
  void set_stalled(bool stalled) {
    advance();
    stalled_ = stalled;
  }
  std::vector<std::uint8_t> wire;  // what reached the Sabertooth, in order
  std::size_t discarded = 0;

 private:
  static constexpr std::size_t kCapacity = 4096;
  void advance() {
    const std::int64_t now = clock_.now_ns();
    if (stalled_) {
      last_ns_ = now;
      return;
    }
    while (!queued_.empty() && now - last_ns_ >= byte_ns_) {
      wire.push_back(queued_.front());
      queued_.pop_front();
      last_ns_ += byte_ns_;
    }
    if (queued_.empty()) last_ns_ = now;
  }
  const Clock& clock_;
  std::int64_t byte_ns_;
  std::int64_t last_ns_ = 0;
  bool stalled_ = false;
  std::deque<std::uint8_t> queued_;
};

constexpr std::int64_t kMs = 1'000'000;

}  // namespace

TEST_CASE("a write returns once its bytes are on the wire, within their time at the line rate") {
  ManualClock clock;
  FakeQueue queue(clock, 9600);
  const std::uint8_t step[12] = {128, 14, 10, 24, 128, 0, 64, 64, 128, 4, 64, 68};
  const std::int64_t deadline = clock.now_ns() + wire_time_ns(12, 9600) + 50 * kMs;
  REQUIRE(send_within(queue, clock, step, sizeof step, deadline).ok());
  CHECK(queue.wire == std::vector<std::uint8_t>(step, step + 12));
  // 12 bytes at 9600 baud, 8N1: 12.5 ms, and at most one poll more.
  CHECK(clock.now_ns() >= wire_time_ns(12, 9600));
  CHECK(clock.now_ns() <= wire_time_ns(12, 9600) + kMs);
}

TEST_CASE("a stalled adapter fails the write at its deadline and never sends those bytes later") {
  ManualClock clock;
  FakeQueue queue(clock, 9600);
  const std::uint8_t old_command[4] = {128, 0, 127, 127};  // full forward
  const std::uint8_t new_command[4] = {128, 0, 0, 0};      // stop
  queue.set_stalled(true);
  const std::int64_t deadline = clock.now_ns() + 50 * kMs;
  const SerialResult r = send_within(queue, clock, old_command, 4, deadline);
  CHECK(r.error == ETIMEDOUT);
  CHECK(clock.now_ns() == deadline);
  CHECK(queue.wire.empty());
  CHECK(queue.discarded == 4);
  // The adapter comes back: only the newer command reaches the driver.
  queue.set_stalled(false);
  REQUIRE(send_within(queue, clock, new_command, 4, clock.now_ns() + 50 * kMs).ok());
  CHECK(queue.wire == std::vector<std::uint8_t>(new_command, new_command + 4));
}

TEST_CASE("output an earlier command left queued is discarded before the next one") {
  ManualClock clock;
  FakeQueue queue(clock, 9600);
  const std::uint8_t stale[4] = {128, 0, 127, 127};
  const std::uint8_t fresh[4] = {128, 0, 0, 0};
  // Queued behind the driver's back (a write that returned early).
  queue.set_stalled(true);
  queue.put(stale, 4);
  queue.set_stalled(false);
  REQUIRE(send_within(queue, clock, fresh, 4, clock.now_ns() + 50 * kMs).ok());
  CHECK(queue.wire == std::vector<std::uint8_t>(fresh, fresh + 4));
}

TEST_CASE("draining gives up at its deadline and leaves nothing for the tty's closing wait") {
  ManualClock clock;
  FakeQueue queue(clock, 9600);
  const std::uint8_t stop[8] = {128, 0, 0, 0, 128, 4, 0, 4};
  queue.set_stalled(true);
  queue.put(stop, 8);
  const std::int64_t deadline = clock.now_ns() + 50 * kMs;
  CHECK(drain_within(queue, clock, deadline).error == ETIMEDOUT);
  CHECK(clock.now_ns() == deadline);
  CHECK(queue.waiting() == 0);
  queue.set_stalled(false);
  queue.put(stop, 8);
  REQUIRE(drain_within(queue, clock, clock.now_ns() + 50 * kMs).ok());
  CHECK(queue.wire == std::vector<std::uint8_t>(stop, stop + 8));
}
