// The wire protocol of `vfkit serve` (docs/protocol.md): byte offsets as documented, round
// trips, every refusal, and a codec that allocates nothing.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <vfkit/protocol.h>

#include "allocation_counter.h"

namespace vfkit::protocol {
namespace {

template <class T>
T at(const std::vector<std::uint8_t>& b, std::size_t offset) {
  T v;
  std::memcpy(&v, b.data() + offset, sizeof v);
  return v;
}

State sample_state() {
  State s;
  s.sequence = 0x0102030405060708ull;
  s.stamp_ns = 123456789012345ull;
  s.flags = kFlagSync;
  s.dof = 3;
  s.q[0] = 0.1;
  s.q[1] = -0.2;
  s.q[2] = 0.3;
  s.wrench = {1, 2, 3, 4, 5, 6};
  s.update_count = 1;
  s.updates[0].fixture = 2;
  s.updates[0].flags = kUpdatePose | kUpdateMargin;
  s.updates[0].p_base_fixture = {0.01, 0.02, 0.03};
  s.updates[0].quat_base_fixture = {0.0, 1.0, 0.0, 0.0};
  s.updates[0].margin = 5e-4;
  return s;
}

Command sample_command() {
  Command c;
  c.sequence = 77;
  c.stamp_ns = 99;
  c.flags = kFlagSynchronised;
  c.link = LinkStatus::q_jump;
  c.cycle_status = 3;
  c.culprit = 1;
  c.state_stamp_ns = 55;
  c.compute_ns = 4321;
  c.dof = 2;
  c.dq[0] = 1e-4;
  c.dq[1] = -2e-4;
  c.q_next[0] = 0.5;
  c.q_next[1] = 0.6;
  c.feedback_wrench = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  c.fixture_count = 2;
  c.fixtures[0] = {1, 2, 3, 4};
  c.fixtures[1] = {5, 6, 7, 8};
  return c;
}

std::vector<std::uint8_t> encoded(const State& s) {
  std::vector<std::uint8_t> b(kMaxMessageSize);
  b.resize(encode(s, b.data(), b.size()));
  return b;
}
std::vector<std::uint8_t> encoded(const Command& c) {
  std::vector<std::uint8_t> b(kMaxMessageSize);
  b.resize(encode(c, b.data(), b.size()));
  return b;
}

TEST(Protocol, Crc32IsTheIeeeCrcOfZlib) {
  const char* check = "123456789";
  EXPECT_EQ(crc32(reinterpret_cast<const std::uint8_t*>(check), 9), 0xCBF43926u);
  EXPECT_EQ(crc32(nullptr, 0), 0u);
}

TEST(Protocol, AStateHasTheDocumentedByteOffsets) {
  const std::vector<std::uint8_t> b = encoded(sample_state());
  ASSERT_EQ(b.size(), 32u + 8 + 24 + 48 + 72 + 4);
  EXPECT_EQ(b.size(), state_size(3, 1));
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "VFKP");
  EXPECT_EQ(at<std::uint16_t>(b, 4), 1);     // version
  EXPECT_EQ(at<std::uint16_t>(b, 6), 1);     // type: state
  EXPECT_EQ(at<std::uint32_t>(b, 8), 188u);  // length
  EXPECT_EQ(at<std::uint32_t>(b, 12), kFlagSync);
  EXPECT_EQ(at<std::uint64_t>(b, 16), 0x0102030405060708ull);
  EXPECT_EQ(b[16], 0x08) << "little-endian";
  EXPECT_EQ(at<std::uint64_t>(b, 24), 123456789012345ull);
  EXPECT_EQ(at<std::uint16_t>(b, 32), 3);  // dof
  EXPECT_EQ(at<std::uint16_t>(b, 34), 1);  // updates
  EXPECT_EQ(at<std::uint32_t>(b, 36), 0u);
  EXPECT_EQ(at<double>(b, 40), 0.1);
  EXPECT_EQ(at<double>(b, 56), 0.3);
  EXPECT_EQ(at<double>(b, 64), 1.0);  // Fx at 40 + 8 dof
  EXPECT_EQ(at<double>(b, 104), 6.0);
  const std::size_t u = 112;  // the first update: 40 + 8 dof + 48
  EXPECT_EQ(at<std::uint16_t>(b, u), 2);
  EXPECT_EQ(at<std::uint16_t>(b, u + 2), kUpdatePose | kUpdateMargin);
  EXPECT_EQ(at<double>(b, u + 8), 0.01);
  EXPECT_EQ(at<double>(b, u + 32), 0.0);  // w
  EXPECT_EQ(at<double>(b, u + 40), 1.0);  // x
  EXPECT_EQ(at<double>(b, u + 64), 5e-4);
  EXPECT_EQ(at<std::uint32_t>(b, 184), crc32(b.data(), 184));
}

TEST(Protocol, ACommandHasTheDocumentedByteOffsets) {
  const std::vector<std::uint8_t> b = encoded(sample_command());
  ASSERT_EQ(b.size(), 32u + 24 + 32 + 48 + 64 + 4);
  EXPECT_EQ(b.size(), command_size(2, 2));
  EXPECT_EQ(at<std::uint16_t>(b, 6), 2);  // type: command
  EXPECT_EQ(at<std::uint32_t>(b, 8), b.size());
  EXPECT_EQ(at<std::uint32_t>(b, 12), kFlagSynchronised);
  EXPECT_EQ(at<std::uint64_t>(b, 16), 77u);
  EXPECT_EQ(at<std::uint64_t>(b, 24), 99u);
  EXPECT_EQ(at<std::uint16_t>(b, 32), 2);  // dof
  EXPECT_EQ(at<std::uint16_t>(b, 34), 2);  // fixtures
  EXPECT_EQ(b[36], 6) << "link status q_jump";
  EXPECT_EQ(b[37], 3) << "cycle status";
  EXPECT_EQ(at<std::int16_t>(b, 38), 1);
  EXPECT_EQ(at<std::uint64_t>(b, 40), 55u);
  EXPECT_EQ(at<std::uint32_t>(b, 48), 4321u);
  EXPECT_EQ(at<double>(b, 56), 1e-4);  // dq[0]
  EXPECT_EQ(at<double>(b, 72), 0.5);   // q_next[0] at 56 + 8 dof
  EXPECT_EQ(at<double>(b, 88), 0.1);   // feedback Fx at 56 + 16 dof
  EXPECT_EQ(at<double>(b, 136), 1.0);  // fixture 0 nominal error at 56 + 16 dof + 48
  EXPECT_EQ(at<double>(b, 160), 4.0);  // fixture 0 slack
  EXPECT_EQ(at<double>(b, 192), 8.0);  // fixture 1 slack
}

TEST(Protocol, MessagesRoundTrip) {
  State s;
  const std::vector<std::uint8_t> sb = encoded(sample_state());
  ASSERT_EQ(decode(sb.data(), sb.size(), s), DecodeError::none);
  const State e = sample_state();
  EXPECT_EQ(s.sequence, e.sequence);
  EXPECT_EQ(s.stamp_ns, e.stamp_ns);
  EXPECT_EQ(s.flags, e.flags);
  EXPECT_EQ(s.dof, 3);
  EXPECT_EQ(s.q[2], 0.3);
  EXPECT_EQ(s.wrench, e.wrench);
  EXPECT_EQ(s.update_count, 1);
  EXPECT_EQ(s.updates[0].margin, 5e-4);
  EXPECT_EQ(s.updates[0].quat_base_fixture, e.updates[0].quat_base_fixture);

  Command c;
  const std::vector<std::uint8_t> cb = encoded(sample_command());
  ASSERT_EQ(decode(cb.data(), cb.size(), c), DecodeError::none);
  EXPECT_EQ(c.link, LinkStatus::q_jump);
  EXPECT_EQ(c.culprit, 1);
  EXPECT_EQ(c.compute_ns, 4321u);
  EXPECT_EQ(c.q_next[1], 0.6);
  EXPECT_EQ(c.feedback_wrench[5], 0.6);
  EXPECT_EQ(c.fixtures[1].error_after, 6.0);
}

TEST(Protocol, NaNTravelsAsItIs) {
  State s = sample_state();
  s.q[1] = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::uint8_t> b = encoded(s);
  State out;
  ASSERT_EQ(decode(b.data(), b.size(), out), DecodeError::none);
  EXPECT_TRUE(std::isnan(out.q[1])) << "the codec carries values; the server judges them";
}

TEST(Protocol, EveryMalformedDatagramIsRefusedWithItsReason) {
  const std::vector<std::uint8_t> good = encoded(sample_state());
  State s;
  auto refuse = [&](std::vector<std::uint8_t> b) { return decode(b.data(), b.size(), s); };
  EXPECT_EQ(decode(nullptr, 0, s), DecodeError::too_short);
  EXPECT_EQ(refuse({good.begin(), good.begin() + 35}), DecodeError::too_short);
  std::vector<std::uint8_t> b = good;
  b[0] = 'X';
  EXPECT_EQ(refuse(b), DecodeError::bad_magic);
  b = good;
  b[4] = 2;
  EXPECT_EQ(refuse(b), DecodeError::bad_version);
  EXPECT_EQ(header_version(b.data(), b.size()), 2);
  b = good;
  b[6] = 2;
  EXPECT_EQ(refuse(b), DecodeError::bad_type) << "a command is not a state";
  EXPECT_EQ(refuse({good.begin(), good.end() - 1}), DecodeError::bad_length);
  b = good;
  b.push_back(0);
  EXPECT_EQ(refuse(b), DecodeError::bad_length);
  b = good;
  b[60] ^= 1;
  EXPECT_EQ(refuse(b), DecodeError::bad_crc);
  // Counts that disagree with the length, behind a valid CRC.
  auto recrc = [](std::vector<std::uint8_t>& v) {
    const std::uint32_t crc = crc32(v.data(), v.size() - 4);
    std::memcpy(v.data() + v.size() - 4, &crc, 4);
  };
  b = good;
  b[32] = 4;  // dof 4 in a message sized for 3
  recrc(b);
  EXPECT_EQ(refuse(b), DecodeError::bad_length);
  b = good;
  b[32] = static_cast<std::uint8_t>(kMaxDof + 1);
  recrc(b);
  EXPECT_EQ(refuse(b), DecodeError::too_large);
  b = good;
  b[35] = 1;  // 257 updates
  recrc(b);
  EXPECT_EQ(refuse(b), DecodeError::too_large);
}

TEST(Protocol, EncodeRefusesCountsBeyondTheLimitsAndSmallBuffers) {
  std::vector<std::uint8_t> b(kMaxMessageSize);
  State s = sample_state();
  EXPECT_EQ(encode(s, b.data(), state_size(3, 1) - 1), 0u);
  s.dof = kMaxDof + 1;
  EXPECT_EQ(encode(s, b.data(), b.size()), 0u);
  Command c = sample_command();
  c.fixture_count = -1;
  EXPECT_EQ(encode(c, b.data(), b.size()), 0u);
  EXPECT_GE(kMaxMessageSize, state_size(kMaxDof, kMaxFixtures));
  EXPECT_GE(kMaxMessageSize, command_size(kMaxDof, kMaxFixtures));
}

TEST(Protocol, TheCodecAllocatesNothing) {
  std::vector<std::uint8_t> b(kMaxMessageSize);
  const State s = sample_state();
  const Command c = sample_command();
  State s2;
  Command c2;
  vfkit::testing::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    std::size_t n = encode(s, b.data(), b.size());
    EXPECT_EQ(decode(b.data(), n, s2), DecodeError::none);
    n = encode(c, b.data(), b.size());
    EXPECT_EQ(decode(b.data(), n, c2), DecodeError::none);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(Protocol, StatusesHaveNames) {
  EXPECT_STREQ(to_string(LinkStatus::q_jump), "q_jump");
  EXPECT_STREQ(to_string(LinkStatus::timeout), "timeout");
  EXPECT_STREQ(to_string(DecodeError::bad_crc), "bad_crc");
}

}  // namespace
}  // namespace vfkit::protocol
