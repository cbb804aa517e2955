#include "vfkit/udp.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <ctime>

#include "vfkit/sdk/errors.h"

namespace vfkit {

namespace {

sockaddr_in to_sockaddr(const Endpoint& e) noexcept {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(e.address);
  a.sin_port = htons(e.port);
  return a;
}

}  // namespace

Endpoint parse_endpoint(const std::string& text, const std::string& option) {
  const auto fail = [&]() -> InputError {
    return InputError(option,
                      "expected ADDR:PORT with an IPv4 address and a port 0-65535 (e.g. "
                      "127.0.0.1:47000), got '" +
                          text + "'");
  };
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos) throw fail();
  const std::string host = text.substr(0, colon);
  const std::string port = text.substr(colon + 1);
  in_addr addr{};
  if (inet_pton(AF_INET, host.c_str(), &addr) != 1) throw fail();
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || value > 65535) {
    throw fail();
  }
  return {ntohl(addr.s_addr), static_cast<std::uint16_t>(value)};
}

std::string to_string(const Endpoint& e) {
  return std::to_string(e.address >> 24) + "." + std::to_string((e.address >> 16) & 0xFF) + "." +
         std::to_string((e.address >> 8) & 0xFF) + "." + std::to_string(e.address & 0xFF) + ":" +
         std::to_string(e.port);
}

UdpSocket::UdpSocket(const Endpoint& local, const std::string& option) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0)
    throw InputError(option, std::string("cannot open a UDP socket: ") + std::strerror(errno));
  const sockaddr_in a = to_sockaddr(local);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    throw InputError(option, "cannot bind " + to_string(local) + ": " + std::strerror(err));
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  local_ = {ntohl(bound.sin_addr.s_addr), ntohs(bound.sin_port)};
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpSocket::send_to(const std::uint8_t* data, std::size_t size, const Endpoint& to) noexcept {
  const sockaddr_in a = to_sockaddr(to);
  const ssize_t n = ::sendto(fd_, data, size, 0, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  return n == static_cast<ssize_t>(size);
}

long UdpSocket::receive(std::uint8_t* data, std::size_t capacity, Endpoint& from,
                        std::int64_t timeout_ns) noexcept {
  pollfd p{fd_, POLLIN, 0};
  if (timeout_ns < 0) timeout_ns = 0;
  const timespec ts{static_cast<time_t>(timeout_ns / 1000000000),
                    static_cast<long>(timeout_ns % 1000000000)};
  const int ready = ::ppoll(&p, 1, &ts, nullptr);
  if (ready < 0) return errno == EINTR ? 0 : -1;
  if (ready == 0) return 0;
  sockaddr_in a{};
  socklen_t len = sizeof a;
  const ssize_t n = ::recvfrom(fd_, data, capacity, 0, reinterpret_cast<sockaddr*>(&a), &len);
  if (n < 0) return errno == EAGAIN || errno == EINTR ? 0 : -1;
  from = {ntohl(a.sin_addr.s_addr), ntohs(a.sin_port)};
  // An empty datagram is reported as one byte long: 0 means "nothing came". A 1-byte read of
  // an empty buffer fails the protocol's checks all the same.
  return n == 0 ? 1 : static_cast<long>(n);
}

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace vfkit
