// The control socket's thread: its clients, their slots and idle timeout,
// and the slow worker that runs model_load and reload beside it.
//
// Slots: 32 ordinary ones, each closed once its client has gone
// control.idle_timeout_s without a whole request line (a subscriber, or a
// client waiting for a slow answer, is not idle). Over the cap a new
// connection is still taken, into one of a few spare slots: it gets one
// request answered at once (pause, status, mode, ...; not subscribe,
// model_load or reload, which would hold the slot), then is closed. A
// spare slot lasts kSpareLineTimeout at most, and a newcomer takes the
// oldest one when all are in use, so no number of silent or slow clients
// stands between a `corvidctl pause` and its answer.
#include "daemon.hpp"

#include <poll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>

namespace corvid {

namespace {

constexpr std::size_t kMaxClients = 32;
constexpr std::size_t kSpareSlots = 4;
// A local client (corvidctl, a script) sends its line within milliseconds
// of connecting.
constexpr auto kSpareLineTimeout = std::chrono::seconds(2);
// A subscriber more than this behind is dropped: 64 KiB is some 100 step
// lines, half a minute at the real period.
constexpr std::size_t kMaxBacklogBytes = 64 * 1024;
// What a closing client has left of a line; after this it is cut off.
constexpr auto kClosingGrace = std::chrono::seconds(2);

// Off the socket thread: they read files or take the model gate, which the
// idle-priority trainer holds through a verification and its fsyncs, and a
// pause must never wait behind them.
bool is_slow(RequestKind kind) {
  return kind == RequestKind::model_load || kind == RequestKind::reload || kind == RequestKind::model_rollback ||
         kind == RequestKind::teach_goal || kind == RequestKind::forget_goal;
}

const char* slow_name(RequestKind kind) {
  if (kind == RequestKind::model_rollback) return "a model rollback";
  if (kind == RequestKind::teach_goal) return "a teaching";
  if (kind == RequestKind::forget_goal) return "a goal's forgetting";
  return kind == RequestKind::model_load ? "a model load" : "a reload";
}

}  // namespace

bool Daemon::submit_slow(std::uint64_t client, const Request& request) {
  {
    std::lock_guard<std::mutex> lock(slow_mutex_);
    if (slow_busy_) return false;
    slow_busy_ = true;
    slow_running_ = std::string(slow_name(request.kind)) + " asked for by " + request.asked_by;
    slow_job_ = SlowJob{client, request};
  }
  slow_cv_.notify_one();
  return true;
}

void Daemon::slow_worker_thread() {
  // Below the socket thread, so that its pause is answered while a gate
  // verification computes; above the SCHED_IDLE trainer, so that a model
  // load is not starved by a training (corvidctl waits 30 s).
  ::setpriority(PRIO_PROCESS, 0, 10);
  while (true) {
    SlowJob job;
    {
      std::unique_lock<std::mutex> lock(slow_mutex_);
      // A timeout as well: fatal() may notify between the check and the wait.
      slow_cv_.wait_for(lock, std::chrono::milliseconds(100), [&] { return stopping_.load() || slow_job_; });
      if (stopping_.load()) return;
      if (!slow_job_) continue;
      job = std::move(*slow_job_);
      slow_job_.reset();
    }
    bool subscribe = false;
    std::string reply = handle(job.request, subscribe);
    {
      std::lock_guard<std::mutex> lock(slow_mutex_);
      slow_busy_ = false;
      if (job.client != 0) slow_done_.emplace_back(job.client, std::move(reply));
    }
    const std::uint64_t one = 1;
    (void)!::write(wake_fd_, &one, sizeof one);
  }
}

void Daemon::socket_thread() {
  using Steady = std::chrono::steady_clock;
  struct Client {
    int fd = -1;
    std::uint64_t id = 0;
    std::string peer;          // "uid U pid P", for the journal
    Steady::time_point heard;  // connected, or last answered: the idle timeout counts from here
    bool spare = false;        // over the cap: one quick request, then closed
    std::string in;
    std::string out;  // whole lines not yet taken by the client
    bool subscribed = false;
    bool waiting = false;  // its slow request is on the worker; not read meanwhile
    bool closing = false;  // sends what it has of a line, then is closed
    Steady::time_point closing_since{};
  };
  std::vector<Client> clients;
  std::uint64_t next_id = 1;
  const auto idle_timeout = std::chrono::seconds(config_.idle_timeout_s);
  const auto spare_timeout = kSpareLineTimeout;
  std::uint64_t sent_seq = latest_seq_.load();
  auto close_client = [](Client& c) {
    ::close(c.fd);
    c.fd = -1;
  };
  auto flush = [&](Client& c) {
    while (!c.out.empty()) {
      const ssize_t n = ::send(c.fd, c.out.data(), c.out.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n < 0) {
        if (errno != EAGAIN && errno != EWOULDBLOCK) close_client(c);
        return;
      }
      c.out.erase(0, static_cast<std::size_t>(n));
    }
    if (c.closing) close_client(c);
  };
  auto start_closing = [&](Client& c, Steady::time_point now) {
    c.closing = true;
    c.closing_since = now;
    flush(c);
  };
  // Only whole lines are queued; a client that cannot keep up gets the rest
  // of the line it is in the middle of, then is closed.
  auto send_line = [&](Client& c, const std::string& line) {
    if (c.closing) return;
    if (c.out.size() + line.size() + 1 > kMaxBacklogBytes) {
      c.out.resize(c.out.find('\n') + 1);
      clients_cut_off_.fetch_add(1, std::memory_order_relaxed);
      start_closing(c, Steady::now());
      return;
    }
    c.out += line;
    c.out += '\n';
    flush(c);
  };
  // The client's whole lines, in order; one with a slow request in flight
  // keeps the rest until that is answered.
  auto serve = [&](Client& c) {
    std::size_t newline;
    while (c.fd >= 0 && !c.closing && !c.waiting && (newline = c.in.find('\n')) != std::string::npos) {
      const std::string line = c.in.substr(0, newline);
      c.in.erase(0, newline + 1);
      auto request = parse_request(line);
      c.heard = Steady::now();
      if (!request) {
        send_line(c, error_reply(request.error()));
      } else {
        request->asked_by = c.peer;
        if (c.spare && (is_slow(request->kind) || request->kind == RequestKind::subscribe)) {
          send_line(c, error_reply("all " + std::to_string(kMaxClients) +
                                   " control slots are taken: only a request answered at once (pause, status, "
                                   "mode, ...) is served until one is free"));
        } else if (is_slow(request->kind)) {
          if (submit_slow(c.id, *request)) {
            c.waiting = true;
          } else {
            std::lock_guard<std::mutex> lock(slow_mutex_);
            send_line(c, error_reply("busy: " + slow_running_ + " is still running; ask again once it has answered"));
          }
        } else {
          bool subscribe = false;
          send_line(c, handle(*request, subscribe));
          if (subscribe) c.subscribed = true;
        }
      }
      if (c.spare && !c.waiting) start_closing(c, Steady::now());
    }
  };
  auto accept_all = [&] {
    while (true) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) return;
      std::size_t spares = 0, ordinary = 0;
      for (const Client& c : clients) {
        if (c.fd >= 0) ++(c.spare ? spares : ordinary);
      }
      const bool spare = ordinary >= kMaxClients;
      if (spare && spares >= kSpareSlots) {
        // The oldest spare has had the longest to send its line.
        for (Client& c : clients) {
          if (c.spare && c.fd >= 0) {
            close_client(c);
            break;
          }
        }
      }
      ucred cred{};
      socklen_t size = sizeof cred;
      const bool known = ::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &size) == 0;
      Client c;
      c.fd = fd;
      c.id = next_id++;
      c.peer =
          known ? "uid " + std::to_string(cred.uid) + " pid " + std::to_string(cred.pid) : std::string("unknown peer");
      c.heard = Steady::now();
      c.spare = spare;
      clients.push_back(std::move(c));
    }
  };
  std::vector<pollfd> fds;
  const MonotonicClock wall;
  while (!stopping_.load()) {
    socket_beat_ns_.store(wall.now_ns(), std::memory_order_relaxed);
    if (g_reload_signal.load()) {
      // SIGHUP's reload waits for the worker to be free; no one is answered.
      Request r;
      r.kind = RequestKind::reload;
      r.asked_by = "SIGHUP";
      if (submit_slow(0, r)) g_reload_signal = false;
    }
    fds.clear();
    fds.push_back({listen_fd_, POLLIN, 0});
    fds.push_back({wake_fd_, POLLIN, 0});
    for (const auto& c : clients) {
      // One waiting for its answer is read again once answered: what it
      // sends meanwhile (its end included) waits in the kernel's buffer,
      // so memory stays bounded; POLLHUP still says when it has gone.
      const short in = c.waiting ? 0 : POLLIN;
      fds.push_back({c.fd, static_cast<short>(in | (c.out.empty() ? 0 : POLLOUT)), 0});
    }
    ::poll(fds.data(), fds.size(), 50);
    constexpr std::size_t kFirstClient = 2;
    const std::size_t polled = fds.size() - kFirstClient;  // accept_all may add clients after these
    if ((fds[1].revents & POLLIN) != 0) {
      std::uint64_t count = 0;
      (void)!::read(wake_fd_, &count, sizeof count);
    }
    {
      std::vector<std::pair<std::uint64_t, std::string>> done;
      {
        std::lock_guard<std::mutex> lock(slow_mutex_);
        done.swap(slow_done_);
      }
      for (auto& [id, reply] : done) {
        // A client that went away meanwhile is not told; the journal was.
        for (Client& c : clients) {
          if (c.id != id || c.fd < 0) continue;
          c.waiting = false;
          c.heard = Steady::now();
          send_line(c, reply);
          serve(c);
        }
      }
    }
    const auto now = Steady::now();
    for (std::size_t i = 0; i < polled; ++i) {
      Client& c = clients[i];
      const short revents = fds[i + kFirstClient].revents;
      if (c.fd >= 0 && (revents & POLLOUT) != 0) flush(c);
      if (c.fd >= 0 && c.closing && now - c.closing_since > kClosingGrace) close_client(c);
      if (c.fd >= 0 && !c.closing && !c.subscribed && !c.waiting &&
          now - c.heard > (c.spare ? spare_timeout : idle_timeout)) {
        send_line(c, error_reply(c.spare ? "no whole request line within " + std::to_string(spare_timeout.count()) +
                                               " s on a spare slot: closed"
                                         : "no whole request line within " + std::to_string(idle_timeout.count()) +
                                               " s (control.idle_timeout_s): closed"));
        start_closing(c, now);
      }
      if (c.fd < 0) continue;
      if (c.waiting) {
        if ((revents & (POLLHUP | POLLERR)) != 0) close_client(c);  // gone: its answer is dropped
        continue;
      }
      if ((revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      char buffer[4096];
      const ssize_t n = ::recv(c.fd, buffer, sizeof buffer, MSG_DONTWAIT);
      if (n <= 0) {
        if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK)) close_client(c);
        continue;
      }
      c.in.append(buffer, static_cast<std::size_t>(n));
      serve(c);
      if (c.fd >= 0 && !c.closing && !c.waiting && c.in.size() > kMaxRequestBytes) {
        // An endless line: answer once and hang up, memory stays bounded.
        send_line(c, error_reply("request longer than " + std::to_string(kMaxRequestBytes) + " bytes"));
        if (c.fd >= 0) start_closing(c, now);
      }
    }
    // Newcomers after the hang-ups: a client that has gone frees its slot
    // for one that connected in the same wakeup (a script that reconnects at
    // once, a flood's next wave), which would otherwise count it as taken
    // and be given a spare slot, one answer, and the door.
    if ((fds[0].revents & POLLIN) != 0) accept_all();
    const std::uint64_t seq = latest_seq_.load(std::memory_order_acquire);
    if (seq != sent_seq) {
      sent_seq = seq;
      std::string line;
      for (auto& c : clients) {
        if (c.fd < 0 || !c.subscribed) continue;
        if (line.empty()) line = latest_step_line();
        send_line(c, line);
      }
    }
    clients.erase(std::remove_if(clients.begin(), clients.end(), [](const Client& c) { return c.fd < 0; }),
                  clients.end());
  }
  for (auto& c : clients) ::close(c.fd);
}

}  // namespace corvid
