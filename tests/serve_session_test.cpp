// The failure policy of `vfkit serve` (docs/serve.md's table), one test per row, on the
// ServeSession alone with an injected clock: every datagram's answer is checked without a
// socket or a timing assumption.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include <vfkit/serve_session.h>

#include "allocation_counter.h"

namespace vfkit {
namespace {

using protocol::Command;
using protocol::LinkStatus;

constexpr std::int64_t kPeriod = 1000000;  // ns: the assembly's 1 ms
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A 3-link planar arm whose tip must stay within 2 mm of where it starts (soft from 1 mm),
// pulled by the user.
Json arm_assembly() {
  const double links[] = {0.4, 0.3, 0.2}, q0[] = {0.3, 0.5, 0.4};
  double angle = 0, x = 0, y = 0;
  for (int i = 0; i < 3; ++i) {
    angle += q0[i];
    x += links[i] * std::cos(angle);
    y += links[i] * std::sin(angle);
  }
  return Json{
      {"robot",
       {{"plugin", "planar_nlink"},
        {"params", {{"links", {0.4, 0.3, 0.2}}}},
        {"q0", {0.3, 0.5, 0.4}}}},
      {"frames", {{{"name", "tip"}, {"link", "tip"}}}},
      {"fixtures",
       {{{"name", "point"},
         {"primitive", "stay_on_point"},
         {"frame", "tip"},
         {"weight", 0.0},
         {"params", {{"point", {x, y, 0.0}}}},
         {"constraint",
          {{"form", "linear"},
           {"hyperplanes", 8},
           {"preferred", 0.001},
           {"limit", 0.002},
           {"slack_weight", 1e-3}}}},
        {{"name", "hand"},
         {"primitive", "follow_input"},
         {"frame", "tip"},
         {"params", {{"rotation", false}}}}}},
      {"solver", {{"plugin", "qp"}}},
      {"input", {{"force_gain", 1.0}, {"max_translation", 0.01}}},
      {"bounds", {{"max_joint_step", {0.05}}}},
      {"period", 0.001},
  };
}

struct Fixture : ::testing::Test {
  PluginRegistry registry;
  Assembly assembly = parse_assembly(arm_assembly(), ".", "arm.json");
  Controller controller{assembly, registry};
  ServeSession session{controller, SessionOptions{}};
  std::uint64_t sequence = 1;
  std::int64_t now = 1000000000;
  VectorX q = controller.initial_configuration();
  std::array<double, 6> wrench{0.5, 0.2, 0, 0, 0, 0};

  protocol::State state(std::uint32_t flags = 0) const {
    protocol::State s;
    s.sequence = sequence;
    s.stamp_ns = static_cast<std::uint64_t>(now);
    s.flags = flags;
    s.dof = 3;
    for (int j = 0; j < 3; ++j) s.q[static_cast<std::size_t>(j)] = q[j];
    s.wrench = wrench;
    return s;
  }
  std::vector<std::uint8_t> bytes(const protocol::State& s) const {
    std::vector<std::uint8_t> b(protocol::kMaxMessageSize);
    b.resize(protocol::encode(s, b.data(), b.size()));
    return b;
  }
  const Command* deliver(const protocol::State& s) {
    const std::vector<std::uint8_t> b = bytes(s);
    return session.on_datagram(b.data(), b.size(), now);
  }
  // The next state of a well-behaved robot one period later, at the commanded q_next.
  const Command* next(std::uint32_t flags = 0) {
    now += kPeriod;
    ++sequence;
    return deliver(state(flags));
  }
  void follow(const Command& c) {
    for (int j = 0; j < 3; ++j) q[j] = c.q_next[static_cast<std::size_t>(j)];
  }
  // Synchronises and runs `cycles` good cycles.
  void run(int cycles) {
    const Command* c = deliver(state(protocol::kFlagSync));
    ASSERT_NE(c, nullptr);
    ASSERT_EQ(c->link, LinkStatus::ok);
    follow(*c);
    for (int k = 0; k < cycles; ++k) {
      c = next();
      ASSERT_NE(c, nullptr);
      ASSERT_EQ(c->link, LinkStatus::ok) << protocol::to_string(c->link);
      follow(*c);
    }
  }
};

void expect_hold(const Command* c, LinkStatus status) {
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->link, status) << protocol::to_string(c->link);
  EXPECT_EQ(c->cycle_status, 0xFF) << "no controller cycle ran";
  for (int j = 0; j < c->dof; ++j) EXPECT_EQ(c->dq[static_cast<std::size_t>(j)], 0.0);
}

TEST_F(Fixture, StatesBeforeASyncAreDroppedAndTheSyncIsAnsweredByACycle) {
  EXPECT_EQ(deliver(state()), nullptr);
  EXPECT_EQ(session.counts()[static_cast<std::size_t>(LinkStatus::not_synchronised)], 1u);
  const Command* c = deliver(state(protocol::kFlagSync));
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->link, LinkStatus::ok);
  EXPECT_EQ(c->cycle_status, 0);
  EXPECT_NE(c->flags & protocol::kFlagSynchronised, 0u);
  EXPECT_EQ(c->sequence, sequence);
  EXPECT_EQ(c->state_stamp_ns, static_cast<std::uint64_t>(now));
  EXPECT_TRUE(session.synchronised());
}

TEST_F(Fixture, AGoodStateGetsTheControllersCommand) {
  PluginRegistry registry2;
  Controller reference(assembly, registry2);
  VectorX q_ref = q, dq(3);
  Vector6 w = Eigen::Map<const Vector6>(wrench.data());
  const Command* c = deliver(state(protocol::kFlagSync));
  for (int k = 0; k < 20; ++k) {
    ASSERT_EQ(c->link, LinkStatus::ok);
    reference.step(q_ref, w, dq);
    for (int j = 0; j < 3; ++j) {
      EXPECT_EQ(c->dq[static_cast<std::size_t>(j)], dq[j]);
      EXPECT_EQ(c->q_next[static_cast<std::size_t>(j)], q_ref[j] + dq[j]);
    }
    EXPECT_EQ(c->fixture_count, 2);
    EXPECT_EQ(c->fixtures[0].slack, reference.fixture_reports()[0].slack);
    EXPECT_EQ(c->fixtures[0].true_error, reference.fixture_reports()[0].true_error);
    q_ref += dq;
    follow(*c);
    c = next();
  }
  EXPECT_EQ(session.cycles(), 21u);
}

TEST_F(Fixture, ADuplicateIsHeldAndForgotten) {
  run(3);
  const Command* c = deliver(state());  // the last state again
  expect_hold(c, LinkStatus::duplicate);
  EXPECT_EQ(c->sequence, sequence);
  for (int j = 0; j < 3; ++j) EXPECT_EQ(c->q_next[static_cast<std::size_t>(j)], q[j]);
  EXPECT_EQ(next()->link, LinkStatus::ok);
}

TEST_F(Fixture, AnOlderStateIsHeldAsOutOfOrder) {
  run(3);
  protocol::State old = state();
  old.sequence -= 2;
  expect_hold(deliver(old), LinkStatus::out_of_order);
  EXPECT_EQ(next()->link, LinkStatus::ok);
}

TEST_F(Fixture, SkippedSequenceNumbersAreHeldAsMissingAndTheNextStateRecovers) {
  run(3);
  sequence += 2;  // two states lost
  const Command* c = next();
  expect_hold(c, LinkStatus::missing);
  for (int j = 0; j < 3; ++j)
    EXPECT_EQ(c->q_next[static_cast<std::size_t>(j)], q[j]) << "hold at q";
  EXPECT_EQ(next()->link, LinkStatus::ok);
}

TEST_F(Fixture, AStateLaterThanTheLateFactorIsHeld) {
  run(3);
  now += kPeriod / 2;  // 1.5 periods after the previous: still on time
  const Command* c = next();
  ASSERT_EQ(c->link, LinkStatus::ok);
  follow(*c);
  follow(*next());
  now += kPeriod * 6 / 10;  // 1.6 periods
  expect_hold(next(), LinkStatus::late);
  EXPECT_EQ(next()->link, LinkStatus::ok);
}

TEST_F(Fixture, ATimestampThatDoesNotAdvanceIsStale) {
  run(3);
  now += kPeriod;
  ++sequence;
  protocol::State s = state();
  s.stamp_ns -= kPeriod;  // the previous state's stamp
  expect_hold(deliver(s), LinkStatus::stale);
  EXPECT_EQ(next()->link, LinkStatus::ok);
}

TEST_F(Fixture, QFurtherFromTheLastCommandThanTheJumpLimitIsHeldThereAndThenAccepted) {
  run(3);
  q[1] += 0.9e-3;  // within 1 mrad of q_next: tracking error
  const Command* c = next();
  ASSERT_EQ(c->link, LinkStatus::ok);
  follow(*c);
  q[2] += 1.1e-3;
  c = next();
  expect_hold(c, LinkStatus::q_jump);
  for (int j = 0; j < 3; ++j) EXPECT_EQ(c->q_next[static_cast<std::size_t>(j)], q[j]);
  EXPECT_EQ(next()->link, LinkStatus::ok) << "the held position is the new reference";
}

TEST_F(Fixture, NaNInQOrTheWrenchIsHeldAtTheLastCommand) {
  run(3);
  const VectorX last = q;
  q[0] = kNaN;
  const Command* c = next();
  expect_hold(c, LinkStatus::non_finite);
  for (int j = 0; j < 3; ++j) EXPECT_EQ(c->q_next[static_cast<std::size_t>(j)], last[j]);
  q = last;
  wrench[4] = std::numeric_limits<double>::infinity();
  expect_hold(next(), LinkStatus::non_finite);
  wrench[4] = 0.0;
  EXPECT_EQ(next()->link, LinkStatus::ok);
}

TEST_F(Fixture, CorruptDatagramsAreHeldWithTheLastSequenceNumber) {
  run(3);
  ++sequence;
  now += kPeriod;
  std::vector<std::uint8_t> b = bytes(state());
  b[50] ^= 0x10;  // a bit of q flipped: the CRC no longer matches
  const Command* c = session.on_datagram(b.data(), b.size(), now);
  expect_hold(c, LinkStatus::corrupt);
  EXPECT_EQ(c->sequence, sequence - 1);
  b[50] ^= 0x10;
  expect_hold(session.on_datagram(b.data(), b.size() - 1, now), LinkStatus::corrupt);  // cut
  expect_hold(session.on_datagram(b.data(), 3, now), LinkStatus::corrupt);
  b[0] = 'X';
  expect_hold(session.on_datagram(b.data(), b.size(), now), LinkStatus::corrupt);
  EXPECT_EQ(session.counts()[static_cast<std::size_t>(LinkStatus::corrupt)], 4u);
  // The state itself, intact, is still the next in sequence.
  EXPECT_EQ(deliver(state())->link, LinkStatus::ok);
}

TEST_F(Fixture, AnotherVersionIsAnsweredWithBadVersionEvenBeforeASync) {
  std::vector<std::uint8_t> b = bytes(state(protocol::kFlagSync));
  b[4] = 2;  // version 2
  expect_hold(session.on_datagram(b.data(), b.size(), now), LinkStatus::bad_version);
  EXPECT_FALSE(session.synchronised());
}

TEST_F(Fixture, AStateOfAnotherSizeOrFixtureIsBadSize) {
  run(2);
  protocol::State s = state();
  s.sequence = ++sequence;
  s.stamp_ns = static_cast<std::uint64_t>(now += kPeriod);
  s.dof = 4;
  expect_hold(deliver(s), LinkStatus::bad_size);
  s = state();
  s.sequence = ++sequence;
  s.stamp_ns = static_cast<std::uint64_t>(now += kPeriod);
  s.update_count = 1;
  s.updates[0].fixture = 2;  // the assembly has fixtures 0 and 1
  expect_hold(deliver(s), LinkStatus::bad_size);
  EXPECT_EQ(next()->link, LinkStatus::ok);
}

TEST_F(Fixture, AFixtureUpdateMovesTheFixtureInTheCycleOfItsState) {
  run(2);
  protocol::State s = state();
  s.sequence = ++sequence;
  s.stamp_ns = static_cast<std::uint64_t>(now += kPeriod);
  s.update_count = 1;
  protocol::FixtureUpdate& u = s.updates[0];
  u.fixture = 0;
  u.flags = protocol::kUpdatePose | protocol::kUpdateMargin;
  u.p_base_fixture = {0.0005, -0.0002, 0.0};
  u.margin = 2e-4;
  const Command* c = deliver(s);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(c->link, LinkStatus::ok) << protocol::to_string(c->link);
  const FixturePose& pose = controller.fixture_pose(0);
  EXPECT_TRUE(pose.moved());
  EXPECT_EQ(pose.margin(), 2e-4);
  // The point moved by the update's offset: the nominal error of this very cycle says so.
  const Vector3 x0(assembly.fixtures[0].params["point"][0].get<double>(),
                   assembly.fixtures[0].params["point"][1].get<double>(), 0.0);
  const Vector3 tip = controller.frame_state(0).p_base;
  EXPECT_NEAR(c->fixtures[0].nominal_error, (tip - x0 - Vector3(0.0005, -0.0002, 0.0)).norm(),
              1e-15);
}

TEST_F(Fixture, AnUpdateThatCannotBeAppliedIsHeldAndMovesNothing) {
  run(2);
  for (int bad = 0; bad < 2; ++bad) {
    protocol::State s = state();
    s.sequence = ++sequence;
    s.stamp_ns = static_cast<std::uint64_t>(now += kPeriod);
    s.update_count = 2;
    s.updates[0].fixture = 0;
    s.updates[0].flags = protocol::kUpdateMargin;
    s.updates[0].margin = 1e-4;  // a good one, first
    s.updates[1].fixture = 0;
    s.updates[1].flags = bad == 0 ? protocol::kUpdatePose : protocol::kUpdateMargin;
    s.updates[1].quat_base_fixture = {0.5, 0.0, 0.0, 0.0};  // not a unit quaternion
    s.updates[1].margin = -1e-4;
    expect_hold(deliver(s), LinkStatus::bad_update);
    EXPECT_EQ(controller.fixture_pose(0).margin(), 0.0) << "all of a state's updates, or none";
  }
  EXPECT_EQ(next()->link, LinkStatus::ok);
}

TEST_F(Fixture, TheWatchdogHoldsOnceAfterTheTimeoutAndThenWaitsForASync) {
  run(3);
  const std::int64_t last = now;
  EXPECT_EQ(session.on_idle(last + 10 * kPeriod), nullptr) << "10 periods: not yet";
  const Command* c = session.on_idle(last + 10 * kPeriod + 1);
  expect_hold(c, LinkStatus::timeout);
  EXPECT_EQ(c->sequence, sequence);
  EXPECT_FALSE(session.synchronised());
  EXPECT_EQ(session.on_idle(last + 100 * kPeriod), nullptr) << "once";
  now = last + 100 * kPeriod;
  EXPECT_EQ(next(), nullptr) << "silence until a sync";
  const Command* sync = next(protocol::kFlagSync);
  ASSERT_NE(sync, nullptr);
  EXPECT_EQ(sync->link, LinkStatus::ok);
  EXPECT_NE(sync->flags & protocol::kFlagSynchronised, 0u);
}

TEST_F(Fixture, AStateArrivingAfterTheWatchdogExpiredGetsTheTimeoutHold) {
  run(3);
  now += 11 * kPeriod;
  ++sequence;
  expect_hold(deliver(state()), LinkStatus::timeout);
  EXPECT_FALSE(session.synchronised());
}

TEST_F(Fixture, HoldsWithoutAUsedStateLeadToTheTimeout) {
  run(3);
  for (int k = 0; k < 10; ++k) {
    q[0] = kNaN;
    expect_hold(next(), LinkStatus::non_finite);
  }
  expect_hold(next(), LinkStatus::timeout);
}

TEST_F(Fixture, ASyncWithABadStateIsHeldAndDoesNotSynchronise) {
  q[1] = kNaN;
  expect_hold(deliver(state(protocol::kFlagSync)), LinkStatus::non_finite);
  EXPECT_FALSE(session.synchronised());
}

TEST_F(Fixture, ASessionAllocatesNothingPerDatagram) {
  run(2);
  std::vector<std::uint8_t> b(protocol::kMaxMessageSize);
  vfkit::testing::AllocationScope scope;
  int ok = 0;
  for (int k = 0; k < 300; ++k) {
    now += kPeriod;
    ++sequence;
    wrench[0] = 3.0 * std::sin(0.01 * k);
    const std::size_t n = protocol::encode(state(), b.data(), b.size());
    const Command* c = session.on_datagram(b.data(), n, now);
    ok += c->link == LinkStatus::ok;
    follow(*c);
    if (k % 50 == 0) session.on_datagram(b.data(), n, now);  // a duplicate: a hold
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(ok, 300);
}

}  // namespace
}  // namespace vfkit
