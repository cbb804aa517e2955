#include "vfkit/serve_session.h"

#include <cmath>
#include <limits>
#include <string>

#include "vfkit/sdk/errors.h"

namespace vfkit {

using protocol::Command;
using protocol::LinkStatus;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// cycle_status of a hold: no controller cycle ran for this state.
constexpr std::uint8_t kNoCycle = 0xFF;

bool finite(const protocol::State& s) noexcept {
  for (int j = 0; j < s.dof; ++j) {
    if (!std::isfinite(s.q[static_cast<std::size_t>(j)])) return false;
  }
  for (double v : s.wrench) {
    if (!std::isfinite(v)) return false;
  }
  for (int k = 0; k < s.update_count; ++k) {
    const protocol::FixtureUpdate& u = s.updates[static_cast<std::size_t>(k)];
    for (double v : u.p_base_fixture) {
      if (!std::isfinite(v)) return false;
    }
    for (double v : u.quat_base_fixture) {
      if (!std::isfinite(v)) return false;
    }
    if (!std::isfinite(u.margin)) return false;
  }
  return true;
}

}  // namespace

Vector6 feedback_wrench_of(const CycleResult& result) noexcept { return result.feedback_wrench; }

ServeSession::ServeSession(Controller& controller, const SessionOptions& options)
    : controller_(controller), options_(options) {
  dof_ = controller.dof();
  fixtures_ = static_cast<int>(controller.fixture_reports().size());
  if (dof_ > protocol::kMaxDof) {
    throw InputError("serve", "the robot has " + std::to_string(dof_) +
                                  " joints; the protocol carries at most " +
                                  std::to_string(protocol::kMaxDof));
  }
  if (fixtures_ > protocol::kMaxFixtures) {
    throw InputError("serve", "the assembly has " + std::to_string(fixtures_) +
                                  " fixtures; the protocol carries at most " +
                                  std::to_string(protocol::kMaxFixtures));
  }
  if (!(options.late_factor > 0.0) || options.timeout_periods < 1 || !(options.max_jump > 0.0)) {
    throw InputError("serve", "late factor, timeout periods and max jump must be positive");
  }
  period_ns_ = static_cast<std::int64_t>(std::llround(controller.assembly().period * 1e9));
  q_.setZero(dof_);
  dq_.setZero(dof_);
  // No command was sent yet: a hold before the first sync has no position to name.
  q_reference_.setConstant(dof_, kNaN);
}

std::int64_t ServeSession::watchdog_deadline_ns() const noexcept {
  return last_used_ns_ + options_.timeout_periods * period_ns_;
}

Command* ServeSession::hold(LinkStatus status, std::uint64_t sequence, std::uint64_t state_stamp_ns,
                            bool from_state) noexcept {
  ++counts_[static_cast<std::size_t>(status)];
  Command& c = command_;
  c.sequence = sequence;
  c.state_stamp_ns = state_stamp_ns;
  c.flags = 0;
  c.link = status;
  c.cycle_status = kNoCycle;
  c.culprit = -1;
  c.dof = dof_;
  c.fixture_count = fixtures_;
  // Hold where the robot is: at the state's q when it is the newest and usable, else at the
  // last commanded q_next.
  if (from_state) q_reference_ = q_;
  for (int j = 0; j < dof_; ++j) {
    c.dq[static_cast<std::size_t>(j)] = 0.0;
    c.q_next[static_cast<std::size_t>(j)] = q_reference_[j];
  }
  c.feedback_wrench.fill(0.0);
  for (int i = 0; i < fixtures_; ++i)
    c.fixtures[static_cast<std::size_t>(i)] = {kNaN, kNaN, kNaN, kNaN};
  return &c;
}

Command* ServeSession::on_idle(std::int64_t now_ns) noexcept {
  if (!synchronised_ || now_ns <= watchdog_deadline_ns()) return nullptr;
  synchronised_ = false;
  return hold(LinkStatus::timeout, last_sequence_, last_stamp_ns_, false);
}

Command* ServeSession::on_datagram(const std::uint8_t* data, std::size_t size,
                                   std::int64_t now_ns) noexcept {
  // The watchdog first: a state arriving after it expired is answered by the timeout hold.
  if (Command* timeout = on_idle(now_ns)) return timeout;

  const protocol::DecodeError error = protocol::decode(data, size, state_);
  if (error == protocol::DecodeError::bad_version) {
    return hold(LinkStatus::bad_version, last_sequence_, last_stamp_ns_, false);
  }
  if (error != protocol::DecodeError::none) {
    if (!synchronised_) {
      ++counts_[static_cast<std::size_t>(LinkStatus::not_synchronised)];
      return nullptr;
    }
    return hold(LinkStatus::corrupt, last_sequence_, last_stamp_ns_, false);
  }
  const protocol::State& s = state_;
  const bool sync = (s.flags & protocol::kFlagSync) != 0;
  if (!synchronised_ && !sync) {
    ++counts_[static_cast<std::size_t>(LinkStatus::not_synchronised)];
    return nullptr;
  }
  // An old state changes nothing: it is answered, and forgotten.
  if (!sync && s.sequence == last_sequence_) {
    return hold(LinkStatus::duplicate, s.sequence, s.stamp_ns, false);
  }
  if (!sync && s.sequence < last_sequence_) {
    return hold(LinkStatus::out_of_order, s.sequence, s.stamp_ns, false);
  }

  // The newest state moves the link on, whatever it carries.
  const bool gap = !sync && s.sequence > last_sequence_ + 1;
  const bool stale = !sync && s.stamp_ns <= last_stamp_ns_;
  const bool late = !sync && static_cast<double>(now_ns - last_arrival_ns_) >
                                 options_.late_factor * static_cast<double>(period_ns_);
  last_sequence_ = s.sequence;
  if (sync || s.stamp_ns > last_stamp_ns_) last_stamp_ns_ = s.stamp_ns;
  last_arrival_ns_ = now_ns;

  LinkStatus status = LinkStatus::ok;
  bool usable_q = false;
  if (s.dof != dof_) {
    status = LinkStatus::bad_size;
  } else if (!finite(s)) {
    status = LinkStatus::non_finite;
  } else {
    for (int j = 0; j < dof_; ++j) q_[j] = s.q[static_cast<std::size_t>(j)];
    for (int k = 0; k < 6; ++k) wrench_[k] = s.wrench[static_cast<std::size_t>(k)];
    usable_q = true;
    for (int k = 0; k < s.update_count; ++k) {
      if (s.updates[static_cast<std::size_t>(k)].fixture >= fixtures_)
        status = LinkStatus::bad_size;
    }
  }
  if (status == LinkStatus::ok) {
    if (gap) {
      status = LinkStatus::missing;
    } else if (stale) {
      status = LinkStatus::stale;
    } else if (late) {
      status = LinkStatus::late;
    } else if (!sync && (q_ - q_reference_).lpNorm<Eigen::Infinity>() > options_.max_jump) {
      status = LinkStatus::q_jump;
    } else if (!apply_updates()) {
      status = LinkStatus::bad_update;
    }
  }
  if (status != LinkStatus::ok) return hold(status, s.sequence, s.stamp_ns, usable_q);

  if (sync) {
    synchronised_ = true;
    controller_.reset();
  }
  last_used_ns_ = now_ns;
  return run_cycle(sync);
}

// Checks every update of the state first and applies them only if all can be: a state's
// updates take effect together, in the cycle of that state, or not at all.
bool ServeSession::apply_updates() noexcept {
  const protocol::State& s = state_;
  for (int k = 0; k < s.update_count; ++k) {
    const protocol::FixtureUpdate& u = s.updates[static_cast<std::size_t>(k)];
    FixturePose& pose = pending_[static_cast<std::size_t>(k)];
    pose = controller_.fixture_pose(u.fixture);
    if ((u.flags & protocol::kUpdatePose) != 0) {
      const auto& p = u.p_base_fixture;
      const auto& q = u.quat_base_fixture;
      if (!pose.set(Vector3(p[0], p[1], p[2]), Eigen::Quaterniond(q[0], q[1], q[2], q[3]))) {
        return false;
      }
    }
    if ((u.flags & protocol::kUpdateMargin) != 0 && !pose.set_margin(u.margin)) return false;
  }
  for (int k = 0; k < s.update_count; ++k) {
    controller_.set_fixture_pose(s.updates[static_cast<std::size_t>(k)].fixture,
                                 pending_[static_cast<std::size_t>(k)]);
  }
  return true;
}

Command* ServeSession::run_cycle(bool sync) noexcept {
  const CycleResult result = controller_.step(q_, wrench_, dq_);
  ++cycles_;
  ++counts_[static_cast<std::size_t>(LinkStatus::ok)];
  Command& c = command_;
  c.sequence = state_.sequence;
  c.state_stamp_ns = state_.stamp_ns;
  c.flags = sync ? protocol::kFlagSynchronised : 0u;
  c.link = LinkStatus::ok;
  c.cycle_status = static_cast<std::uint8_t>(result.status);
  c.culprit = static_cast<std::int16_t>(result.culprit);
  c.dof = dof_;
  c.fixture_count = fixtures_;
  q_reference_ = q_ + dq_;
  for (int j = 0; j < dof_; ++j) {
    c.dq[static_cast<std::size_t>(j)] = dq_[j];
    c.q_next[static_cast<std::size_t>(j)] = q_reference_[j];
  }
  const Vector6 feedback = feedback_wrench_of(result);
  for (int k = 0; k < 6; ++k) c.feedback_wrench[static_cast<std::size_t>(k)] = feedback[k];
  const std::vector<FixtureReport>& reports = controller_.fixture_reports();
  for (int i = 0; i < fixtures_; ++i) {
    const FixtureReport& r = reports[static_cast<std::size_t>(i)];
    c.fixtures[static_cast<std::size_t>(i)] = {r.nominal_error, r.error_after, r.true_error,
                                               r.slack};
  }
  return &c;
}

}  // namespace vfkit
