#pragma once
/// @file fixture_pose.h
/// Fixtures that move (registration updates, docs/serve.md). A fixture's geometry (its
/// primitive's parameters: a point, a plane, a curve) is written in the fixture's own frame F,
/// which the rigid pose X_base_fixture places in the base frame B; it is the identity unless
/// the navigation system moves the fixture. The controller maps the task frame's state into F
/// before the primitive sees it, so no primitive knows that its fixture moved:
///
///   p_F = R_FB (p_B - p_BF),   R_F = R_FB R_B,   J_F = diag(R_FB, R_FB) J_B,
///
/// with R_FB = R_BF', and the user's command (wrench, desired increment) rotated alike. The
/// primitive's rows and error derivatives are then over dx_F = diag(R_FB, R_FB) dx_B = J_F dq,
/// so the controller uses J_F where it used J_B and the problem is the one of a primitive
/// whose geometry was moved in its file.
///
/// The margin (region units, >= 0) is the registration's stated uncertainty: it pulls the
/// fixture's forbidden boundary (and for a soft fixture its band first) in by that much, in
/// the problem and in the controller's check on the true kinematics.

#include "vfkit/sdk/primitive.h"
#include "vfkit/sdk/task_frame.h"
#include "vfkit/sdk/types.h"

namespace vfkit {

class FixturePose {
 public:
  /// Sets X_base_fixture from its origin p_base_fixture (m) and its orientation, a unit
  /// quaternion (w, x, y, z; norm within 1e-6 of 1, normalised). Returns false and changes
  /// nothing if a value is not finite or the quaternion is not unit. Real-time safe.
  bool set(const Vector3& p_base_fixture, const Eigen::Quaterniond& q_base_fixture) noexcept;
  /// Sets the margin (region units). False and unchanged unless finite and >= 0.
  bool set_margin(double margin) noexcept;

  const Isometry3& X_base_fixture() const noexcept { return X_base_fixture_; }
  double margin() const noexcept { return margin_; }
  /// False while X_base_fixture is the identity: the task frame's state is used as it is.
  bool moved() const noexcept { return moved_; }

  /// `fixture` = the state `base` seen from F. `fixture.J_base` must be sized as `base`'s.
  void to_fixture(const FrameState& base, FrameState& fixture) const noexcept;
  /// The user's command seen from F.
  void to_fixture(const UserCommand& base, UserCommand& fixture) const noexcept;

 private:
  Isometry3 X_base_fixture_ = Isometry3::Identity();
  double margin_ = 0.0;
  bool moved_ = false;
};

}  // namespace vfkit
