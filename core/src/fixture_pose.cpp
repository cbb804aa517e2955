#include "vfkit/fixture_pose.h"

#include <cmath>

namespace vfkit {

bool FixturePose::set(const Vector3& p, const Eigen::Quaterniond& q) noexcept {
  if (!p.allFinite() || !q.coeffs().allFinite() || std::abs(q.norm() - 1.0) > 1e-6) return false;
  X_base_fixture_.setIdentity();
  X_base_fixture_.linear() = q.normalized().toRotationMatrix();
  X_base_fixture_.translation() = p;
  moved_ = !X_base_fixture_.isApprox(Isometry3::Identity(), 0.0);
  return true;
}

bool FixturePose::set_margin(double margin) noexcept {
  if (!(std::isfinite(margin) && margin >= 0.0)) return false;
  margin_ = margin;
  return true;
}

void FixturePose::to_fixture(const FrameState& base, FrameState& fixture) const noexcept {
  const Matrix3 R_fixture_base = X_base_fixture_.linear().transpose();
  fixture.p_base.noalias() = R_fixture_base * (base.p_base - X_base_fixture_.translation());
  fixture.R_base.noalias() = R_fixture_base * base.R_base;
  fixture.J_base.topRows<3>().noalias() = R_fixture_base * base.J_base.topRows<3>();
  fixture.J_base.bottomRows<3>().noalias() = R_fixture_base * base.J_base.bottomRows<3>();
}

void FixturePose::to_fixture(const UserCommand& base, UserCommand& fixture) const noexcept {
  const Matrix3 R_fixture_base = X_base_fixture_.linear().transpose();
  fixture.period = base.period;
  for (int b = 0; b < 2; ++b) {
    fixture.wrench_base.segment<3>(3 * b).noalias() =
        R_fixture_base * base.wrench_base.segment<3>(3 * b);
    fixture.dx_desired.segment<3>(3 * b).noalias() =
        R_fixture_base * base.dx_desired.segment<3>(3 * b);
  }
}

}  // namespace vfkit
