#include "vfkit/protocol.h"

#include <bit>
#include <cstring>

namespace vfkit::protocol {

// The wire is little-endian and the codec copies fields with memcpy: a big-endian host would
// need byte swaps here, and nowhere else.
static_assert(std::endian::native == std::endian::little, "the codec assumes a little-endian host");
static_assert(sizeof(double) == 8);

const char* to_string(LinkStatus status) noexcept {
  switch (status) {
    case LinkStatus::ok:
      return "ok";
    case LinkStatus::late:
      return "late";
    case LinkStatus::missing:
      return "missing";
    case LinkStatus::duplicate:
      return "duplicate";
    case LinkStatus::out_of_order:
      return "out_of_order";
    case LinkStatus::stale:
      return "stale";
    case LinkStatus::q_jump:
      return "q_jump";
    case LinkStatus::non_finite:
      return "non_finite";
    case LinkStatus::corrupt:
      return "corrupt";
    case LinkStatus::bad_version:
      return "bad_version";
    case LinkStatus::bad_size:
      return "bad_size";
    case LinkStatus::timeout:
      return "timeout";
    case LinkStatus::bad_update:
      return "bad_update";
    case LinkStatus::not_synchronised:
      return "not_synchronised";
  }
  return "unknown";
}

const char* to_string(DecodeError error) noexcept {
  switch (error) {
    case DecodeError::none:
      return "none";
    case DecodeError::too_short:
      return "too_short";
    case DecodeError::bad_magic:
      return "bad_magic";
    case DecodeError::bad_version:
      return "bad_version";
    case DecodeError::bad_type:
      return "bad_type";
    case DecodeError::bad_length:
      return "bad_length";
    case DecodeError::bad_crc:
      return "bad_crc";
    case DecodeError::too_large:
      return "too_large";
  }
  return "unknown";
}

namespace {

constexpr std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[n] = c;
  }
  return table;
}
constexpr std::array<std::uint32_t, 256> kCrcTable = make_crc_table();

// A cursor over a buffer whose size the caller has checked.
struct Writer {
  std::uint8_t* p;
  template <class T>
  void put(T v) noexcept {
    std::memcpy(p, &v, sizeof v);
    p += sizeof v;
  }
};
struct Reader {
  const std::uint8_t* p;
  template <class T>
  T get() noexcept {
    T v;
    std::memcpy(&v, p, sizeof v);
    p += sizeof v;
    return v;
  }
};

void put_header(Writer& w, MessageType type, std::size_t length, std::uint32_t flags,
                std::uint64_t sequence, std::uint64_t stamp_ns) noexcept {
  w.put(kMagic);
  w.put(kVersion);
  w.put(static_cast<std::uint16_t>(type));
  w.put(static_cast<std::uint32_t>(length));
  w.put(flags);
  w.put(sequence);
  w.put(stamp_ns);
}

void put_crc(std::uint8_t* out, std::size_t length) noexcept {
  const std::uint32_t crc = crc32(out, length - kCrcSize);
  std::memcpy(out + length - kCrcSize, &crc, sizeof crc);
}

struct Header {
  std::uint32_t length = 0, flags = 0;
  std::uint64_t sequence = 0, stamp_ns = 0;
};

// Checks what every message shares, in an order that never reads past `size`: the header
// fields, the length against the datagram, then the CRC.
DecodeError check_header(const std::uint8_t* data, std::size_t size, MessageType type,
                         Header& h) noexcept {
  if (data == nullptr || size < kHeaderSize + kCrcSize) return DecodeError::too_short;
  Reader r{data};
  if (r.get<std::uint32_t>() != kMagic) return DecodeError::bad_magic;
  if (r.get<std::uint16_t>() != kVersion) return DecodeError::bad_version;
  if (r.get<std::uint16_t>() != static_cast<std::uint16_t>(type)) return DecodeError::bad_type;
  h.length = r.get<std::uint32_t>();
  if (h.length != size) return DecodeError::bad_length;
  std::uint32_t crc;
  std::memcpy(&crc, data + size - kCrcSize, sizeof crc);
  if (crc != crc32(data, size - kCrcSize)) return DecodeError::bad_crc;
  h.flags = r.get<std::uint32_t>();
  h.sequence = r.get<std::uint64_t>();
  h.stamp_ns = r.get<std::uint64_t>();
  return DecodeError::none;
}

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) c = kCrcTable[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::uint16_t header_version(const std::uint8_t* data, std::size_t size) noexcept {
  if (data == nullptr || size < 6) return 0;
  std::uint16_t v;
  std::memcpy(&v, data + 4, sizeof v);
  return v;
}

std::size_t encode(const State& s, std::uint8_t* out, std::size_t capacity) noexcept {
  if (s.dof < 0 || s.dof > kMaxDof || s.update_count < 0 || s.update_count > kMaxFixtures) {
    return 0;
  }
  const std::size_t length = state_size(s.dof, s.update_count);
  if (out == nullptr || capacity < length) return 0;
  Writer w{out};
  put_header(w, MessageType::state, length, s.flags, s.sequence, s.stamp_ns);
  w.put(static_cast<std::uint16_t>(s.dof));
  w.put(static_cast<std::uint16_t>(s.update_count));
  w.put(std::uint32_t{0});
  for (int j = 0; j < s.dof; ++j) w.put(s.q[static_cast<std::size_t>(j)]);
  for (double v : s.wrench) w.put(v);
  for (int k = 0; k < s.update_count; ++k) {
    const FixtureUpdate& u = s.updates[static_cast<std::size_t>(k)];
    w.put(u.fixture);
    w.put(u.flags);
    w.put(std::uint32_t{0});
    for (double v : u.p_base_fixture) w.put(v);
    for (double v : u.quat_base_fixture) w.put(v);
    w.put(u.margin);
  }
  put_crc(out, length);
  return length;
}

std::size_t encode(const Command& c, std::uint8_t* out, std::size_t capacity) noexcept {
  if (c.dof < 0 || c.dof > kMaxDof || c.fixture_count < 0 || c.fixture_count > kMaxFixtures) {
    return 0;
  }
  const std::size_t length = command_size(c.dof, c.fixture_count);
  if (out == nullptr || capacity < length) return 0;
  Writer w{out};
  put_header(w, MessageType::command, length, c.flags, c.sequence, c.stamp_ns);
  w.put(static_cast<std::uint16_t>(c.dof));
  w.put(static_cast<std::uint16_t>(c.fixture_count));
  w.put(static_cast<std::uint8_t>(c.link));
  w.put(c.cycle_status);
  w.put(c.culprit);
  w.put(c.state_stamp_ns);
  w.put(c.compute_ns);
  w.put(std::uint32_t{0});
  for (int j = 0; j < c.dof; ++j) w.put(c.dq[static_cast<std::size_t>(j)]);
  for (int j = 0; j < c.dof; ++j) w.put(c.q_next[static_cast<std::size_t>(j)]);
  for (double v : c.feedback_wrench) w.put(v);
  for (int k = 0; k < c.fixture_count; ++k) {
    const FixtureStatus& f = c.fixtures[static_cast<std::size_t>(k)];
    w.put(f.nominal_error);
    w.put(f.error_after);
    w.put(f.true_error);
    w.put(f.slack);
  }
  put_crc(out, length);
  return length;
}

DecodeError decode(const std::uint8_t* data, std::size_t size, State& s) noexcept {
  Header h;
  if (const DecodeError e = check_header(data, size, MessageType::state, h);
      e != DecodeError::none) {
    return e;
  }
  if (size < kHeaderSize + 8 + kCrcSize) return DecodeError::bad_length;
  Reader r{data + kHeaderSize};
  const int dof = r.get<std::uint16_t>();
  const int updates = r.get<std::uint16_t>();
  r.get<std::uint32_t>();
  if (dof > kMaxDof || updates > kMaxFixtures) return DecodeError::too_large;
  if (size != state_size(dof, updates)) return DecodeError::bad_length;
  s.sequence = h.sequence;
  s.stamp_ns = h.stamp_ns;
  s.flags = h.flags;
  s.dof = dof;
  s.update_count = updates;
  for (int j = 0; j < dof; ++j) s.q[static_cast<std::size_t>(j)] = r.get<double>();
  for (double& v : s.wrench) v = r.get<double>();
  for (int k = 0; k < updates; ++k) {
    FixtureUpdate& u = s.updates[static_cast<std::size_t>(k)];
    u.fixture = r.get<std::uint16_t>();
    u.flags = r.get<std::uint16_t>();
    r.get<std::uint32_t>();
    for (double& v : u.p_base_fixture) v = r.get<double>();
    for (double& v : u.quat_base_fixture) v = r.get<double>();
    u.margin = r.get<double>();
  }
  return DecodeError::none;
}

DecodeError decode(const std::uint8_t* data, std::size_t size, Command& c) noexcept {
  Header h;
  if (const DecodeError e = check_header(data, size, MessageType::command, h);
      e != DecodeError::none) {
    return e;
  }
  if (size < kHeaderSize + 24 + kCrcSize) return DecodeError::bad_length;
  Reader r{data + kHeaderSize};
  const int dof = r.get<std::uint16_t>();
  const int fixtures = r.get<std::uint16_t>();
  if (dof > kMaxDof || fixtures > kMaxFixtures) return DecodeError::too_large;
  if (size != command_size(dof, fixtures)) return DecodeError::bad_length;
  c.sequence = h.sequence;
  c.stamp_ns = h.stamp_ns;
  c.flags = h.flags;
  c.dof = dof;
  c.fixture_count = fixtures;
  c.link = static_cast<LinkStatus>(r.get<std::uint8_t>());
  c.cycle_status = r.get<std::uint8_t>();
  c.culprit = r.get<std::int16_t>();
  c.state_stamp_ns = r.get<std::uint64_t>();
  c.compute_ns = r.get<std::uint32_t>();
  r.get<std::uint32_t>();
  for (int j = 0; j < dof; ++j) c.dq[static_cast<std::size_t>(j)] = r.get<double>();
  for (int j = 0; j < dof; ++j) c.q_next[static_cast<std::size_t>(j)] = r.get<double>();
  for (double& v : c.feedback_wrench) v = r.get<double>();
  for (int k = 0; k < fixtures; ++k) {
    FixtureStatus& f = c.fixtures[static_cast<std::size_t>(k)];
    f.nominal_error = r.get<double>();
    f.error_after = r.get<double>();
    f.true_error = r.get<double>();
    f.slack = r.get<double>();
  }
  return DecodeError::none;
}

}  // namespace vfkit::protocol
