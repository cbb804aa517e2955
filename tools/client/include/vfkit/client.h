#pragma once
/// @file client.h
/// The robot side of `vfkit serve` (docs/serve.md): `vfkit::client`, installed with the SDK.
/// Each cycle the robot sends its measured q and the user's wrench and waits for the command;
/// the client numbers the states, stamps them with CLOCK_MONOTONIC and performs the handshake
/// (a sync state first, and again after a lost answer or the server's timeout hold).
///
/// @code
/// vfkit::Client client({.server = vfkit::parse_endpoint("127.0.0.1:47000", "server")});
/// vfkit::protocol::Command command;
/// if (client.cycle(q.data(), dof, wrench, command) == vfkit::ExchangeResult::ok &&
///     command.link == vfkit::protocol::LinkStatus::ok) {
///   // move by command.dq (to command.q_next)
/// } else {
///   // hold
/// }
/// @endcode
///
/// Construction throws InputError; cycle(), send() and receive() are noexcept and allocate
/// nothing.

#include <array>
#include <cstddef>
#include <cstdint>

#include "vfkit/protocol.h"
#include "vfkit/udp.h"

namespace vfkit {

struct ClientOptions {
  Endpoint server{0x7F000001, 47000};   ///< where `vfkit serve` listens
  Endpoint bind{0x7F000001, 0};         ///< the client's own address (port 0: any)
  std::int64_t timeout_ns = 100000000;  ///< how long cycle() waits for its answer (ns)
};

enum class ExchangeResult {
  ok,       ///< `command` holds the answer (check its link status)
  timeout,  ///< no answer in time: hold; the next cycle synchronises again
  error,    ///< the system refused to send or receive
};

class Client {
 public:
  /// Binds the client's socket. Throws InputError (path `bind`).
  explicit Client(const ClientOptions& options);

  /// One cycle: sends `q` (`dof` values, rad or m) and `wrench` ([F; T] in the input frame, N
  /// and N m) as the next state and waits for its command. `command` is written only on ok.
  ExchangeResult cycle(const double* q, int dof, const std::array<double, 6>& wrench,
                       protocol::Command& command) noexcept;

  /// Sends `state` as it is (sequence, stamp and flags the caller's): for tests and tools that
  /// drive the protocol by hand.
  bool send(const protocol::State& state) noexcept;
  /// Sends raw bytes (fault injection).
  bool send_bytes(const std::uint8_t* data, std::size_t size) noexcept;
  /// Waits up to `timeout_ns` for the command answering `sequence` (or a timeout hold, which
  /// answers any); other commands are dropped.
  ExchangeResult receive(std::uint64_t sequence, protocol::Command& command,
                         std::int64_t timeout_ns) noexcept;
  /// Waits up to `timeout_ns` for any command from the server.
  ExchangeResult receive_any(protocol::Command& command, std::int64_t timeout_ns) noexcept;

  /// The next cycle sends a sync state.
  void resynchronise() noexcept { need_sync_ = true; }
  /// The sequence number the next cycle uses.
  std::uint64_t next_sequence() const noexcept { return sequence_; }
  const Endpoint& local() const noexcept { return socket_.local(); }

 private:
  ClientOptions options_;
  UdpSocket socket_;
  std::uint64_t sequence_ = 1;
  bool need_sync_ = true;
  protocol::State state_;
  std::uint8_t out_[protocol::kMaxMessageSize] = {};
  std::uint8_t in_[protocol::kMaxMessageSize + 1] = {};
};

}  // namespace vfkit
