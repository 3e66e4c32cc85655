#include "connection_pool.hpp"

#include <utility>

namespace corvid::dashboard {

namespace {

// The client the connection on this thread has been admitted for; one
// connection at a time runs on a thread, so the thread names it.
thread_local std::string t_admitted;
thread_local bool t_is_admitted = false;

}  // namespace

ConnectionPool::ConnectionPool(std::size_t threads, std::size_t per_client) : per_client_(per_client) {
  threads_.reserve(threads);
  for (std::size_t i = 0; i < threads; ++i) threads_.emplace_back([this] { serve(); });
}

ConnectionPool::~ConnectionPool() {
  shutdown();
}

void ConnectionPool::enqueue(std::function<void()> connection) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    waiting_.push_back(std::move(connection));
  }
  wake_.notify_one();
}

void ConnectionPool::shutdown() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& t : threads_) t.join();
  threads_.clear();
}

bool ConnectionPool::admit(const std::string& client, bool always) {
  if (t_is_admitted) return true;
  std::lock_guard<std::mutex> lock(mutex_);
  std::size_t& held = held_[client];
  if (held >= per_client_ && !always) return false;
  ++held;
  t_admitted = client;
  t_is_admitted = true;
  return true;
}

void ConnectionPool::serve() {
  for (;;) {
    std::function<void()> connection;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !waiting_.empty(); });
      // Connections accepted before the stop are still served (and closed)
      // by cpp-httplib's code, which owns their sockets.
      if (waiting_.empty()) return;
      connection = std::move(waiting_.front());
      waiting_.pop_front();
    }
    connection();
    if (!t_is_admitted) continue;
    std::lock_guard<std::mutex> lock(mutex_);
    if (const auto it = held_.find(t_admitted); it != held_.end() && --it->second == 0) held_.erase(it);
    t_is_admitted = false;
  }
}

}  // namespace corvid::dashboard
