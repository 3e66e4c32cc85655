// Deadlines around a tty's output queue. The kernel takes a write as soon
// as the bytes are queued, so a stalled adapter would keep them and send
// them later: stale commands after newer ones. tcdrain() and close() (the
// tty's closing wait, 30 s by default) wait for the queue with no deadline
// of ours. These poll the queue against a deadline instead and discard
// what is left at it; LibSerialPort runs them on libserialport, the tests
// on a stalled fake.
#pragma once

#include "corvid/clock.hpp"
#include "corvid/drivers/serial_port.hpp"

#include <cstddef>
#include <cstdint>

namespace corvid {

class OutputQueue {
 public:
  virtual ~OutputQueue() = default;
  // Queues what fits without blocking: bytes taken (0 when full), or -errno.
  virtual long put(const std::uint8_t* data, std::size_t size) = 0;
  // Bytes not yet on the wire, or -errno.
  virtual long waiting() = 0;
  // Discards them; 0 or -errno.
  virtual int discard() = 0;
};

// Discards what an earlier command left queued (this one supersedes it),
// queues `data` and waits until the queue is empty, polling every
// `poll_ns`; at `deadline_ns` the rest is discarded and ETIMEDOUT returned.
// Allocation-free: the control loop calls it.
SerialResult send_within(OutputQueue& queue, Clock& clock, const std::uint8_t* data, std::size_t size,
                         std::int64_t deadline_ns, std::int64_t poll_ns = 1'000'000);

// Waits until the queue is empty; at `deadline_ns` discards it (ETIMEDOUT).
SerialResult drain_within(OutputQueue& queue, Clock& clock, std::int64_t deadline_ns, std::int64_t poll_ns = 1'000'000);

// The time `bytes` take on the wire at `baud`, 8N1 (10 bits a byte).
inline std::int64_t wire_time_ns(std::size_t bytes, int baud) {
  return static_cast<std::int64_t>(bytes) * 10 * 1'000'000'000LL / (baud > 0 ? baud : 1);
}

}  // namespace corvid
