// The dashboard's side of corvidd's control socket: one subscription that
// follows the step stream, the status polled beside it, and a reconnect
// whenever the daemon goes away, so the page can say so instead of freezing.
#pragma once

#include "corvid/result.hpp"

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <thread>

namespace corvid::dashboard {

// A UNIX stream socket speaking one JSON object per line, with timeouts.
class LineSocket {
 public:
  static Result<LineSocket> connect(const std::string& path);
  LineSocket(LineSocket&& other) noexcept;
  LineSocket& operator=(LineSocket&&) = delete;
  LineSocket(const LineSocket&) = delete;
  LineSocket& operator=(const LineSocket&) = delete;
  ~LineSocket();

  bool send_line(const std::string& line);
  enum class Read { line, timeout, closed };
  Read read_line(std::string& line, std::chrono::milliseconds timeout);

 private:
  explicit LineSocket(int fd) : fd_(fd) {}
  int fd_ = -1;
  std::string buffer_;
};

// One request and its reply on a connection of its own.
Result<std::string> exchange(const std::string& socket, const std::string& request, std::chrono::milliseconds timeout);

// What the page is sent; each part has a sequence number so a reader can
// tell what changed since it last looked.
struct Snapshot {
  std::uint64_t step_seq = 0, status_seq = 0, link_seq = 0;
  std::string step, status;  // JSON text exactly as corvidd sent it
  bool connected = false;
  std::string link_error;
};

class DaemonLink {
 public:
  explicit DaemonLink(std::string socket);
  ~DaemonLink();
  DaemonLink(const DaemonLink&) = delete;
  DaemonLink& operator=(const DaemonLink&) = delete;

  // The current snapshot as soon as any part is newer than `seen`, or after
  // `timeout`, or at once when stopping.
  Snapshot wait_newer(const Snapshot& seen, std::chrono::milliseconds timeout);
  // The last minutes of reward and (simulated robot) pose, so a page that
  // has just opened draws a history straight away.
  std::string history_json();
  void stop();
  bool stopping();

 private:
  void run();
  void follow(LineSocket& steps, LineSocket& side);
  void set_link(bool connected, const std::string& error);
  void set_step(const std::string& line);
  void set_status(const std::string& line);

  std::string socket_;
  std::mutex mutex_;
  std::condition_variable changed_;
  bool stop_ = false;
  Snapshot now_;
  struct Sample {
    double t_s, reward, predicted;
  };
  struct Place {
    double x, y, heading;
  };
  std::deque<Sample> rewards_;
  std::deque<Place> path_;
  std::thread thread_;
};

}  // namespace corvid::dashboard
