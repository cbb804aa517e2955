#pragma once
/// @file udp.h
/// A UDP/IPv4 socket for the serve link (server and client): RAII, non-throwing send and
/// receive on the loop, a deadline-bounded wait. Configuration (parsing, binding) throws
/// InputError; the loop's calls are noexcept and allocate nothing.

#include <cstddef>
#include <cstdint>
#include <string>

namespace vfkit {

/// An IPv4 address and port, in host byte order. Port 0 in a bind address: any free port; in
/// an allowed-peer address: any port of that host.
struct Endpoint {
  std::uint32_t address = 0x7F000001;  ///< 127.0.0.1
  std::uint16_t port = 0;
  bool operator==(const Endpoint&) const = default;
};

/// Parses "A.B.C.D:PORT". Throws InputError naming `option` (`--bind: expected ADDR:PORT ...`).
Endpoint parse_endpoint(const std::string& text, const std::string& option);
/// "A.B.C.D:PORT".
std::string to_string(const Endpoint& endpoint);

/// A bound UDP socket.
class UdpSocket {
 public:
  /// Opens and binds to `local`. Throws InputError (path `option`) with the system's reason.
  UdpSocket(const Endpoint& local, const std::string& option);
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  /// The bound address (with the port the system chose for port 0).
  const Endpoint& local() const noexcept { return local_; }
  /// Sends one datagram. False if the system refused it.
  bool send_to(const std::uint8_t* data, std::size_t size, const Endpoint& to) noexcept;
  /// Waits at most `timeout_ns` (<= 0: does not wait) for one datagram. Returns its size, 0 if
  /// none came in time, -1 on error; `from` is its sender. Datagrams longer than `capacity`
  /// are truncated (and then fail the protocol's length check).
  long receive(std::uint8_t* data, std::size_t capacity, Endpoint& from,
               std::int64_t timeout_ns) noexcept;
  int fd() const noexcept { return fd_; }

 private:
  int fd_ = -1;
  Endpoint local_;
};

/// CLOCK_MONOTONIC in ns: the clock of every timestamp the server writes.
std::int64_t monotonic_ns() noexcept;

}  // namespace vfkit
