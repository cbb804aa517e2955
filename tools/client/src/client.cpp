#include "vfkit/client.h"

#include <algorithm>

namespace vfkit {

Client::Client(const ClientOptions& options) : options_(options), socket_(options.bind, "bind") {}

bool Client::send(const protocol::State& state) noexcept {
  const std::size_t n = protocol::encode(state, out_, sizeof out_);
  return n > 0 && socket_.send_to(out_, n, options_.server);
}

bool Client::send_bytes(const std::uint8_t* data, std::size_t size) noexcept {
  return socket_.send_to(data, size, options_.server);
}

ExchangeResult Client::receive_any(protocol::Command& command, std::int64_t timeout_ns) noexcept {
  const std::int64_t deadline = monotonic_ns() + timeout_ns;
  for (;;) {
    Endpoint from;
    const long n = socket_.receive(in_, sizeof in_, from, deadline - monotonic_ns());
    if (n < 0) return ExchangeResult::error;
    if (n == 0) return ExchangeResult::timeout;
    if (from == options_.server && protocol::decode(in_, static_cast<std::size_t>(n), command) ==
                                       protocol::DecodeError::none) {
      return ExchangeResult::ok;
    }
  }
}

ExchangeResult Client::receive(std::uint64_t sequence, protocol::Command& command,
                               std::int64_t timeout_ns) noexcept {
  const std::int64_t deadline = monotonic_ns() + timeout_ns;
  for (;;) {
    const ExchangeResult r =
        receive_any(command, std::max<std::int64_t>(0, deadline - monotonic_ns()));
    if (r != ExchangeResult::ok) return r;
    // A timeout hold answers whatever was sent: the server stopped listening.
    if (command.sequence == sequence || command.link == protocol::LinkStatus::timeout) return r;
  }
}

ExchangeResult Client::cycle(const double* q, int dof, const std::array<double, 6>& wrench,
                             protocol::Command& command) noexcept {
  if (dof < 0 || dof > protocol::kMaxDof) return ExchangeResult::error;
  protocol::State& s = state_;
  s.sequence = sequence_++;
  s.stamp_ns = static_cast<std::uint64_t>(monotonic_ns());
  const bool sync = need_sync_;
  s.flags = sync ? protocol::kFlagSync : 0u;
  s.dof = dof;
  std::copy(q, q + dof, s.q.begin());
  s.wrench = wrench;
  s.update_count = 0;
  if (!send(s)) return ExchangeResult::error;
  const ExchangeResult r = receive(s.sequence, command, options_.timeout_ns);
  if (r != ExchangeResult::ok) {
    need_sync_ = true;
    return r;
  }
  if (command.link == protocol::LinkStatus::timeout ||
      (sync && (command.flags & protocol::kFlagSynchronised) == 0)) {
    need_sync_ = true;
  } else if (sync) {
    need_sync_ = false;
  }
  return r;
}

}  // namespace vfkit
