#pragma once
/// @file robot.h
/// The robot as the paper treats it: a purely kinematic device. A robot plugin gives the
/// degrees of freedom, the joint limits, the pose of every link and the geometric Jacobian of
/// any point on any link, all in the robot's base frame.

#include <string>
#include <string_view>
#include <vector>

#include "vfkit/sdk/types.h"

namespace vfkit {

/// Joint position limits in joint units (rad for revolute, m for prismatic). A joint without
/// a limit (continuous) has -inf / +inf.
struct JointLimits {
  VectorX lower;
  VectorX upper;
};

/// A kinematic robot model.
///
/// Two phases. Construction (in the plugin's factory) may allocate and throw InputError for
/// bad parameters. After that, set_configuration(), link_pose() and point_jacobian() are
/// real-time safe: noexcept, no heap allocation, no logging.
class Robot {
 public:
  virtual ~Robot() = default;

  /// Number of actuated joints, the length of q.
  virtual int dof() const noexcept = 0;
  /// Names of the links whose poses link_pose() gives, index = link id. Includes the base.
  virtual const std::vector<std::string>& link_names() const noexcept = 0;
  /// Names of the actuated joints in the order of q.
  virtual const std::vector<std::string>& joint_names() const noexcept = 0;
  /// Position limits of the actuated joints, in the order of q.
  virtual const JointLimits& joint_limits() const noexcept = 0;
  /// Id of the parent of link `link` in the kinematic tree (-1 for the base, link 0): what
  /// draws the robot (`vfkit view`). The default is a serial chain, link - 1.
  virtual int link_parent(int link) const noexcept { return link - 1; }

  /// Id of the link called `name`. Throws InputError (path empty) listing the known links.
  int link_index(std::string_view name) const;

  /// Computes and caches the forward kinematics at q (length dof(), SI units). Returns false,
  /// leaving the cache unchanged, if q has the wrong length or a non-finite entry.
  /// Real-time safe.
  bool set_configuration(const Eigen::Ref<const VectorX>& q) noexcept;

  /// X_base_link, the pose of link `link` in the base frame at the last configuration.
  /// `link` must be a valid id. Real-time safe.
  const Isometry3& link_pose(int link) const noexcept { return do_link_pose(link); }

  /// Geometric Jacobian `[J_p; J_r]` (6 x dof, base frame) of the material point of link
  /// `link` that is at `p_base` at the last configuration: J_p maps dq to that point's linear
  /// velocity, J_r to the link's angular velocity. `J` must be 6 x dof. Real-time safe.
  void point_jacobian(int link, const Vector3& p_base, Eigen::Ref<Jacobian> J) const noexcept {
    do_point_jacobian(link, p_base, J);
  }

 private:
  /// Implementation of set_configuration(): q has length dof() and finite entries.
  virtual bool do_set_configuration(const Eigen::Ref<const VectorX>& q) noexcept = 0;
  /// Implementation of link_pose(): `link` is a valid id.
  virtual const Isometry3& do_link_pose(int link) const noexcept = 0;
  /// Implementation of point_jacobian(): `link` is valid, `J` is 6 x dof.
  virtual void do_point_jacobian(int link, const Vector3& p_base,
                                 Eigen::Ref<Jacobian> J) const noexcept = 0;
};

}  // namespace vfkit
