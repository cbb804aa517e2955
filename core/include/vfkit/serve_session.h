#pragma once
/// @file serve_session.h
/// The failure policy of `vfkit serve` (docs/serve.md's table), apart from any socket: what the
/// server answers to each datagram from the robot, and when its watchdog fires. Time is the
/// caller's (CLOCK_MONOTONIC ns in the server, any clock in a test), so every row of the
/// policy is tested deterministically.
///
/// States:
///  - not synchronised (at start, and after a timeout): only a state with kFlagSync is used;
///    any other datagram is dropped without an answer (counted as not_synchronised), but for
///    another protocol version, which is answered with bad_version so a vendor sees why.
///  - synchronised: every datagram from the robot is answered. A state is used (the controller
///    steps) only if it is the next in sequence, on time, finite, of the controller's size and
///    its q is within `max_jump` of the last commanded q_next, and its fixture updates (poses
///    and margins, fixture_pose.h) can all be applied, which they then are, before the cycle;
///    otherwise the answer is a hold (dq = 0) whose link status says which check failed.
///  - the watchdog: `timeout_periods` periods without a used state give one hold with status
///    timeout, and the session is not synchronised again until the robot sends a sync.
///
/// on_datagram() and on_idle() are noexcept and allocate nothing.

#include <array>
#include <cstddef>
#include <cstdint>

#include "vfkit/controller.h"
#include "vfkit/protocol.h"

namespace vfkit {

/// The policy's limits (docs/serve.md). All positive.
struct SessionOptions {
  /// A state arriving later than late_factor * period after the previous in-sequence state is
  /// late (a hold). 1.5: half a period of jitter is tolerated.
  double late_factor = 1.5;
  /// Periods without a used state after which the watchdog holds and stops answering.
  int timeout_periods = 10;
  /// Largest |q_j - q_next_j| (rad or m, each joint) between a state's q and the q_next of the
  /// last command: the robot's tracking error the controller accepts.
  double max_jump = 1e-3;
};

/// The feedback wrench of a cycle for the command message ([F; T] in the input frame, N and
/// N m): CycleResult::feedback_wrench.
Vector6 feedback_wrench_of(const CycleResult& result) noexcept;

class ServeSession {
 public:
  /// `controller` must outlive the session. Throws InputError (path `serve`) if the
  /// controller's dof or fixture count exceed the protocol's limits, or an option is not
  /// positive.
  ServeSession(Controller& controller, const SessionOptions& options);

  /// A datagram from the robot arrived at `now_ns`. Returns the command to send back (owned by
  /// the session, valid until the next call; the caller completes stamp_ns and compute_ns), or
  /// nullptr for no answer.
  protocol::Command* on_datagram(const std::uint8_t* data, std::size_t size,
                                 std::int64_t now_ns) noexcept;
  /// Nothing arrived until `now_ns`: returns the timeout hold if the watchdog fires now, else
  /// nullptr.
  protocol::Command* on_idle(std::int64_t now_ns) noexcept;
  /// When the watchdog fires if nothing usable arrives (ns, the caller's clock); only
  /// meaningful while synchronised.
  std::int64_t watchdog_deadline_ns() const noexcept;

  bool synchronised() const noexcept { return synchronised_; }
  /// Datagrams by what was made of them, indexed by LinkStatus.
  const std::array<std::uint64_t, protocol::kLinkStatusCount>& counts() const noexcept {
    return counts_;
  }
  /// Cycles the controller ran.
  std::uint64_t cycles() const noexcept { return cycles_; }
  /// The last command made (a cycle's or a hold), valid until the next on_datagram() or
  /// on_idle(): read it on the loop's thread (ServerOptions::on_answer).
  const protocol::Command& last_command() const noexcept { return command_; }
  std::int64_t period_ns() const noexcept { return period_ns_; }

 private:
  protocol::Command* hold(protocol::LinkStatus status, std::uint64_t sequence,
                          std::uint64_t state_stamp_ns, bool from_state) noexcept;
  protocol::Command* run_cycle(bool sync) noexcept;
  bool apply_updates() noexcept;

  Controller& controller_;
  SessionOptions options_;
  std::int64_t period_ns_ = 0;
  int dof_ = 0;
  int fixtures_ = 0;
  bool synchronised_ = false;
  std::uint64_t last_sequence_ = 0;
  std::uint64_t last_stamp_ns_ = 0;
  std::int64_t last_arrival_ns_ = 0;  // of the last in-sequence state
  std::int64_t last_used_ns_ = 0;     // of the last state the controller stepped on (watchdog)
  VectorX q_, dq_;
  VectorX q_reference_;  // the last command's q_next: where the robot should be now
  Vector6 wrench_ = Vector6::Zero();
  protocol::State state_;
  std::array<FixturePose, protocol::kMaxFixtures> pending_{};  // updates checked, to apply
  protocol::Command command_;
  std::array<std::uint64_t, protocol::kLinkStatusCount> counts_{};
  std::uint64_t cycles_ = 0;
};

}  // namespace vfkit
