// The dashboard's threads: cpp-httplib serves each connection on one thread
// for as long as it stays open, so a few idle or greedy connections could
// hold every thread and a pause would wait behind them. This pool bounds
// what one client may hold; the server's keep-alive timeout bounds how long
// an idle connection holds a thread (dashboard.cpp).
#pragma once

#include <httplib.h>

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace corvid::dashboard {

class ConnectionPool final : public httplib::TaskQueue {
 public:
  ConnectionPool(std::size_t threads, std::size_t per_client);
  ~ConnectionPool() override;
  ConnectionPool(const ConnectionPool&) = delete;
  ConnectionPool& operator=(const ConnectionPool&) = delete;

  void enqueue(std::function<void()> connection) override;
  void shutdown() override;

  // Called from a request handler, on the thread serving that connection:
  // the connection counts against `client` (its address) from its first
  // request until it closes. False when the client already holds
  // `per_client` connections and `always` is not set; the caller refuses
  // the request. `always` is for the operator's own commands (they carry the
  // token), so that a pause is never turned away.
  bool admit(const std::string& client, bool always);
  std::size_t per_client() const { return per_client_; }

 private:
  void serve();

  const std::size_t per_client_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> waiting_;
  std::map<std::string, std::size_t> held_;  // admitted connections by client address
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace corvid::dashboard
