#pragma once
/// @file protocol.h
/// The wire protocol of `vfkit serve` (docs/protocol.md is the normative description, with
/// every byte offset): one UDP datagram per message, little-endian, fixed layout for a given
/// number of joints and fixtures.
///
///   offset  size  field
///   0       4     magic "VFKP" (0x56 0x46 0x4B 0x50)
///   4       2     version (kVersion)
///   6       2     type (MessageType)
///   8       4     length: bytes of the whole datagram, CRC included
///   12      4     flags (kFlagSync, kFlagSynchronised)
///   16      8     sequence number (set by the robot; a command echoes its state's)
///   24      8     timestamp (ns, the sender's monotonic clock)
///   32      ...   body (State or Command)
///   length-4 4    CRC-32 (IEEE 802.3, as zlib's crc32) of bytes [0, length - 4)
///
/// The codec is real-time safe: decode() and encode() are noexcept, allocate nothing and
/// write only into the caller's fixed-capacity structures and buffer. It depends on the
/// standard library only, so a client needs nothing else (and no Eigen).

#include <array>
#include <cstddef>
#include <cstdint>

namespace vfkit::protocol {

inline constexpr std::uint32_t kMagic = 0x504B4656;  ///< "VFKP" read as a little-endian u32
inline constexpr std::uint16_t kVersion = 1;
inline constexpr int kMaxDof = 32;       ///< most joints a message carries
inline constexpr int kMaxFixtures = 32;  ///< most fixtures (updates or reports) a message carries
inline constexpr std::size_t kHeaderSize = 32;
inline constexpr std::size_t kCrcSize = 4;

enum class MessageType : std::uint16_t { state = 1, command = 2 };

/// Header flag of a state: the robot (re)synchronises. The server accepts any sequence number
/// and timestamp, takes q as the new reference (no jump check) and forgets the warm start.
inline constexpr std::uint32_t kFlagSync = 1u << 0;
/// Header flag of a command: the answer to a synchronising state (the link is up).
inline constexpr std::uint32_t kFlagSynchronised = 1u << 0;

/// Flags of a fixture update (FixtureUpdate::flags).
inline constexpr std::uint16_t kUpdatePose = 1u << 0;    ///< p and quaternion are valid
inline constexpr std::uint16_t kUpdateMargin = 1u << 1;  ///< margin is valid

/// What the server made of the state it answers: `ok`, or why it commands a hold (dq = 0).
/// The wire value is the enumerator's number (one byte); docs/protocol.md has the policy.
enum class LinkStatus : std::uint8_t {
  ok = 0,                 ///< the state was used: dq is the controller's (see cycle_status)
  late = 1,               ///< the state arrived later than the late limit after the previous one
  missing = 2,            ///< sequence numbers were skipped (states lost)
  duplicate = 3,          ///< the sequence number of the previous state, again
  out_of_order = 4,       ///< a sequence number older than the previous state's
  stale = 5,              ///< the robot's timestamp did not advance past the previous state's
  q_jump = 6,             ///< q is further from the last commanded q_next than allowed
  non_finite = 7,         ///< NaN or infinity in q, the wrench or a fixture update
  corrupt = 8,            ///< bad magic, type, length or CRC
  bad_version = 9,        ///< a protocol version this server does not speak
  bad_size = 10,          ///< dof or a fixture index that does not match the controller
  timeout = 11,           ///< no usable state for the watchdog's periods: hold, then silence
  bad_update = 12,        ///< a fixture update that cannot be applied (docs/serve.md)
  not_synchronised = 13,  ///< never sent: states before a sync are dropped (server statistics)
};
inline constexpr int kLinkStatusCount = 14;
/// The status as a word ("ok", "q_jump", ...).
const char* to_string(LinkStatus status) noexcept;

/// A registration update of one fixture (docs/protocol.md): 72 bytes on the wire.
struct FixtureUpdate {
  std::uint16_t fixture = 0;               ///< fixture index (assembly order)
  std::uint16_t flags = 0;                 ///< kUpdatePose | kUpdateMargin
  std::array<double, 3> p_base_fixture{};  ///< m: origin of the fixture frame in the base frame
  std::array<double, 4> quat_base_fixture{1.0, 0.0, 0.0, 0.0};  ///< unit quaternion w, x, y, z
  double margin = 0.0;  ///< region units (m or rad): registration uncertainty, >= 0
};

/// Robot -> vfkit, each cycle.
struct State {
  std::uint64_t sequence = 0;
  std::uint64_t stamp_ns = 0;  ///< robot's monotonic clock when q was measured
  std::uint32_t flags = 0;     ///< kFlagSync
  int dof = 0;
  std::array<double, kMaxDof> q{};  ///< measured joints (rad or m), dof of them
  /// The user's input [Fx Fy Fz Tx Ty Tz] in the assembly's input frame (N, N m).
  std::array<double, 6> wrench{};
  int update_count = 0;
  std::array<FixtureUpdate, kMaxFixtures> updates{};
};

/// What a command reports per fixture (assembly order): 32 bytes on the wire.
struct FixtureStatus {
  double nominal_error = 0.0;  ///< Table I's error at q (region units)
  double error_after = 0.0;    ///< on the linearised state after dq
  double true_error = 0.0;     ///< on the true kinematics at q + dq (0 if unconstrained)
  double slack = 0.0;          ///< largest slack used (region units)
};

/// vfkit -> robot, one per state answered.
struct Command {
  std::uint64_t sequence = 0;        ///< the state's sequence number
  std::uint64_t stamp_ns = 0;        ///< server's monotonic clock when the command was made
  std::uint32_t flags = 0;           ///< kFlagSynchronised
  LinkStatus link = LinkStatus::ok;  ///< anything but ok: dq = 0, q_next = q
  std::uint8_t cycle_status = 0;     ///< vfkit::CycleStatus of the cycle (0 ok), if one ran
  std::int16_t culprit = -1;         ///< fixture at fault, or -1
  std::uint64_t state_stamp_ns = 0;  ///< the answered state's stamp_ns, echoed
  std::uint32_t compute_ns = 0;      ///< server time from receiving the state to sending this
  int dof = 0;
  std::array<double, kMaxDof> dq{};      ///< joint increment to command (rad or m)
  std::array<double, kMaxDof> q_next{};  ///< q + dq
  /// Feedback wrench [F; T] for the user in the input frame (N, N m).
  std::array<double, 6> feedback_wrench{};
  int fixture_count = 0;
  std::array<FixtureStatus, kMaxFixtures> fixtures{};
};

/// Why decode() refused a datagram.
enum class DecodeError : std::uint8_t {
  none = 0,
  too_short,    ///< shorter than a header and a CRC, or than its own length says
  bad_magic,    ///< the first four bytes are not "VFKP"
  bad_version,  ///< another protocol version (the header is still readable)
  bad_type,     ///< not the expected message type
  bad_length,   ///< length differs from the datagram's size or from what the counts imply
  bad_crc,      ///< the CRC does not match
  too_large,    ///< dof or a count beyond kMaxDof / kMaxFixtures
};
const char* to_string(DecodeError error) noexcept;

/// Bytes of a state with `dof` joints and `updates` fixture updates.
constexpr std::size_t state_size(int dof, int updates) noexcept {
  return kHeaderSize + 8 + 8 * static_cast<std::size_t>(dof) + 48 +
         72 * static_cast<std::size_t>(updates) + kCrcSize;
}
/// Bytes of a command with `dof` joints and `fixtures` fixture reports.
constexpr std::size_t command_size(int dof, int fixtures) noexcept {
  return kHeaderSize + 24 + 16 * static_cast<std::size_t>(dof) + 48 +
         32 * static_cast<std::size_t>(fixtures) + kCrcSize;
}
/// Room enough for any message.
inline constexpr std::size_t kMaxMessageSize = state_size(kMaxDof, kMaxFixtures) >
                                                       command_size(kMaxDof, kMaxFixtures)
                                                   ? state_size(kMaxDof, kMaxFixtures)
                                                   : command_size(kMaxDof, kMaxFixtures);

/// CRC-32 (reflected polynomial 0xEDB88320, initial value and final xor 0xFFFFFFFF).
std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept;

/// Writes `state` into `out` (capacity bytes). Returns the bytes written, or 0 if the state's
/// counts exceed the limits or the buffer is too small.
std::size_t encode(const State& state, std::uint8_t* out, std::size_t capacity) noexcept;
std::size_t encode(const Command& command, std::uint8_t* out, std::size_t capacity) noexcept;

/// Reads one datagram. On DecodeError::none `out` holds the message; otherwise `out` may be
/// partly written and must not be used (but for bad_version, see header_sequence()).
DecodeError decode(const std::uint8_t* data, std::size_t size, State& out) noexcept;
DecodeError decode(const std::uint8_t* data, std::size_t size, Command& out) noexcept;

/// The version field of a datagram at least 6 bytes long (0 if shorter).
std::uint16_t header_version(const std::uint8_t* data, std::size_t size) noexcept;

}  // namespace vfkit::protocol
