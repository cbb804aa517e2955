#pragma once
/// @file server.h
/// `vfkit serve`: a Controller answering a robot over UDP (docs/serve.md). The loop receives a
/// state, lets the ServeSession (serve_session.h) apply the failure policy and step the
/// controller, and sends the command back to the sender; between datagrams it runs the
/// watchdog. It runs in its own thread (start), optionally with its memory locked and under
/// SCHED_FIFO. Once started nothing on the loop allocates, throws or logs.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "vfkit/serve_session.h"
#include "vfkit/udp.h"

namespace vfkit {

struct ServerOptions {
  Endpoint bind{0x7F000001, 47000};  ///< where to listen (loopback unless told otherwise)
  /// The only sender answered: its address, and its port unless 0 (any port of that host).
  Endpoint robot{0x7F000001, 0};
  SessionOptions session;
  /// Lock the process's memory (mlockall) and run the loop under SCHED_FIFO at `priority`, if
  /// the system permits it (docs/serve.md says how to grant it); what happened is reported by
  /// realtime_report().
  bool realtime = false;
  int priority = 80;
  /// Called on the loop's thread after each answer (cycle: answers so far). For tests and
  /// instrumentation: it must be real-time safe. May be empty.
  std::function<void(std::uint64_t cycle)> on_answer;
};

/// Counters of the loop, readable from any thread while it runs.
struct ServerStats {
  std::uint64_t datagrams = 0;       ///< received from the robot
  std::uint64_t foreign = 0;         ///< received from another sender, ignored
  std::uint64_t answers = 0;         ///< commands sent
  std::uint64_t cycles = 0;          ///< controller cycles
  std::uint64_t max_compute_ns = 0;  ///< longest receipt-to-send time
};

class Server {
 public:
  /// Binds the socket. Throws InputError (`--bind`) if it cannot, or for the session's limits.
  Server(Controller& controller, const ServerOptions& options);
  ~Server();  ///< stops the loop
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// The bound address (the chosen port if ServerOptions::bind had port 0).
  const Endpoint& local() const noexcept;
  /// Starts the loop in its own thread (once).
  void start();
  /// Asks the loop to stop and joins it (within about one period).
  void stop();
  /// Runs the loop in the calling thread until stop() (or `stop_flag`) is set.
  void serve(const std::atomic<bool>& stop_flag) noexcept;
  /// What start() could set up: "SCHED_FIFO 80, memory locked", or the refusals.
  const std::string& realtime_report() const noexcept;
  ServerStats stats() const noexcept;
  /// The session, for its counters; read it only when the loop is stopped.
  const ServeSession& session() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vfkit
