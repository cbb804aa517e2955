#include "vfkit/server.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace vfkit {

struct Server::Impl {
  Impl(Controller& controller, const ServerOptions& o)
      : options(o), session(controller, o.session), socket(o.bind, "--bind") {}
  ServerOptions options;
  ServeSession session;
  UdpSocket socket;
  std::thread thread;
  std::atomic<bool> stop{false};
  std::string realtime_report = "not requested";
  std::atomic<std::uint64_t> datagrams{0}, foreign{0}, answers{0}, cycles{0}, max_compute_ns{0};
  // The loop's buffers, sized once.
  std::uint8_t in[protocol::kMaxMessageSize + 1] = {};
  std::uint8_t out[protocol::kMaxMessageSize] = {};

  bool from_robot(const Endpoint& from) const noexcept {
    return from.address == options.robot.address &&
           (options.robot.port == 0 || from.port == options.robot.port);
  }
  void send(protocol::Command* command, std::int64_t received_ns, const Endpoint& to) noexcept;
};

void Server::Impl::send(protocol::Command* command, std::int64_t received_ns,
                        const Endpoint& to) noexcept {
  // The session's command is completed with the times only the loop knows.
  protocol::Command* c = command;
  const std::int64_t now = monotonic_ns();
  c->stamp_ns = static_cast<std::uint64_t>(now);
  const std::int64_t compute = std::max<std::int64_t>(0, now - received_ns);
  c->compute_ns = static_cast<std::uint32_t>(std::min<std::int64_t>(compute, 0xFFFFFFFF));
  const std::size_t n = protocol::encode(*c, out, sizeof out);
  if (n > 0 && socket.send_to(out, n, to)) {
    const std::uint64_t k = answers.fetch_add(1, std::memory_order_relaxed) + 1;
    if (static_cast<std::uint64_t>(compute) > max_compute_ns.load(std::memory_order_relaxed)) {
      max_compute_ns.store(static_cast<std::uint64_t>(compute), std::memory_order_relaxed);
    }
    if (options.on_answer) options.on_answer(k);
  }
}

Server::Server(Controller& controller, const ServerOptions& options)
    : impl_(std::make_unique<Impl>(controller, options)) {}

Server::~Server() { stop(); }

const Endpoint& Server::local() const noexcept { return impl_->socket.local(); }
const std::string& Server::realtime_report() const noexcept { return impl_->realtime_report; }
const ServeSession& Server::session() const noexcept { return impl_->session; }

ServerStats Server::stats() const noexcept {
  const Impl& s = *impl_;
  return {s.datagrams.load(), s.foreign.load(), s.answers.load(), s.cycles.load(),
          s.max_compute_ns.load()};
}

void Server::start() {
  Impl& s = *impl_;
  if (s.thread.joinable()) return;
  s.stop = false;
  std::string report;
  if (s.options.realtime) {
    // Locked memory: no page fault on the loop once its pages are touched.
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      report = "memory locked";
    } else {
      report = std::string("mlockall refused (") + std::strerror(errno) + ")";
    }
  }
  s.thread = std::thread([this] { serve(impl_->stop); });
  if (s.options.realtime) {
    sched_param param{};
    param.sched_priority = s.options.priority;
    const int rc = pthread_setschedparam(s.thread.native_handle(), SCHED_FIFO, &param);
    report += rc == 0 ? ", SCHED_FIFO " + std::to_string(s.options.priority)
                      : std::string(", SCHED_FIFO refused (") + std::strerror(rc) + ")";
    s.realtime_report = report;
  }
}

void Server::stop() {
  Impl& s = *impl_;
  s.stop = true;
  if (s.thread.joinable()) s.thread.join();
}

void Server::serve(const std::atomic<bool>& stop_flag) noexcept {
  Impl& s = *impl_;
  ServeSession& session = s.session;
  Endpoint peer = s.options.robot;  // where the last datagram from the robot came from
  // Waits are bounded so that stop() is seen within a few ms even with the watchdog idle.
  const std::int64_t max_wait_ns = std::max<std::int64_t>(session.period_ns(), 5000000);
  while (!stop_flag.load(std::memory_order_relaxed) && !s.stop.load(std::memory_order_relaxed)) {
    const std::int64_t now = monotonic_ns();
    std::int64_t wait = max_wait_ns;
    if (session.synchronised()) {
      wait = std::clamp<std::int64_t>(session.watchdog_deadline_ns() - now + 1, 0, max_wait_ns);
    }
    Endpoint from;
    const long n = s.socket.receive(s.in, sizeof s.in, from, wait);
    const std::int64_t received = monotonic_ns();
    protocol::Command* command = nullptr;
    if (n > 0) {
      if (!s.from_robot(from)) {
        s.foreign.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      s.datagrams.fetch_add(1, std::memory_order_relaxed);
      peer = from;
      command = session.on_datagram(s.in, static_cast<std::size_t>(n), received);
    } else {
      command = session.on_idle(received);
    }
    s.cycles.store(session.cycles(), std::memory_order_relaxed);
    if (command != nullptr && peer.port != 0) s.send(command, received, peer);
  }
}

}  // namespace vfkit
