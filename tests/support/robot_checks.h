#pragma once
// Checks shared by the robot plugins' unit tests: random configurations within the joint
// limits, the SO(3) logarithm, and Jacobians by central finite differences of the robot's own
// forward kinematics (the independent truth for point_jacobian()).
//
// Header-only; include it from a test linked to GoogleTest.

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "vfkit/sdk/robot.h"
#include "vfkit/sdk/types.h"

namespace vfkit::testing {

/// A configuration drawn uniformly within the limits; an infinite side is replaced by +-pi
/// (revolute) so continuous joints still get a full turn of coverage.
inline VectorX random_configuration(const JointLimits& limits, std::mt19937& rng) {
  VectorX q(limits.lower.size());
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double lo = std::isfinite(limits.lower[i]) ? limits.lower[i] : -std::numbers::pi;
    const double hi = std::isfinite(limits.upper[i]) ? limits.upper[i] : std::numbers::pi;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

/// log: SO(3) -> R^3, the rotation vector w with R = exp([w]x), |w| <= pi.
inline Vector3 so3_log(const Matrix3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

/// Central finite differences of the forward kinematics: column i is
/// [(p(q+h e_i) - p(q-h e_i)) / 2h; log(R(q+h e_i) R(q-h e_i)^T) / 2h] for the point of link
/// `link` at `p_link` (link frame). Leaves the robot at q.
inline Jacobian finite_difference_jacobian(Robot& robot, int link, const Vector3& p_link,
                                           const VectorX& q, double h = 1e-6) {
  Jacobian J(6, robot.dof());
  for (int i = 0; i < robot.dof(); ++i) {
    VectorX qp = q, qm = q;
    qp[i] += h;
    qm[i] -= h;
    EXPECT_TRUE(robot.set_configuration(qp));
    const Isometry3 Xp = robot.link_pose(link);
    EXPECT_TRUE(robot.set_configuration(qm));
    const Isometry3 Xm = robot.link_pose(link);
    J.col(i).head<3>() = (Xp * p_link - Xm * p_link) / (2 * h);
    J.col(i).tail<3>() = so3_log(Xp.linear() * Xm.linear().transpose()) / (2 * h);
  }
  EXPECT_TRUE(robot.set_configuration(q));
  return J;
}

/// Compares point_jacobian() with finite differences for every link, for its origin and for
/// `p_offset` (link frame), at `configurations` random configurations within the limits.
/// Returns the largest difference seen.
inline double check_jacobians(Robot& robot, int configurations, unsigned seed,
                              const Vector3& p_offset, double tolerance = 1e-7) {
  std::mt19937 rng(seed);
  double worst = 0.0;
  Jacobian J(6, robot.dof());
  const int links = static_cast<int>(robot.link_names().size());
  for (int c = 0; c < configurations; ++c) {
    const VectorX q = random_configuration(robot.joint_limits(), rng);
    for (int link = 0; link < links; ++link) {
      for (const Vector3& p_link : {Vector3(Vector3::Zero()), p_offset}) {
        const Jacobian J_fd = finite_difference_jacobian(robot, link, p_link, q);
        const Vector3 p_base = robot.link_pose(link) * p_link;
        robot.point_jacobian(link, p_base, J);
        const double err = (J - J_fd).cwiseAbs().maxCoeff();
        worst = std::max(worst, err);
        EXPECT_LT(err, tolerance) << "link " << robot.link_names()[link] << ", point ["
                                  << p_link.transpose() << "], q = [" << q.transpose() << "]";
        if (err >= tolerance) return worst;  // one report is enough
      }
    }
  }
  std::cout << "max |J - J_fd| over " << configurations << " configurations, " << links
            << " links, 2 points: " << worst << "\n";
  return worst;
}

}  // namespace vfkit::testing
