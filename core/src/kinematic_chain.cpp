#include "vfkit/sdk/kinematic_chain.h"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace vfkit {

const char* to_string(JointType type) noexcept {
  switch (type) {
    case JointType::revolute:
      return "revolute";
    case JointType::prismatic:
      return "prismatic";
    case JointType::fixed:
      return "fixed";
  }
  return "unknown";
}

KinematicChain::KinematicChain(std::string base_link) {
  if (base_link.empty()) throw std::invalid_argument("KinematicChain: empty base link name");
  link_names_.push_back(std::move(base_link));
  ancestors_.emplace_back();
  link_poses_.push_back(Isometry3::Identity());
}

int KinematicChain::find_link(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < link_names_.size(); ++i) {
    if (link_names_[i] == name) return static_cast<int>(i);
  }
  return -1;
}

int KinematicChain::add(ChainJoint joint) {
  const std::string where = "KinematicChain::add(joint '" + joint.name + "'): ";
  if (joint.child.empty()) throw std::invalid_argument(where + "empty child link name");
  if (find_link(joint.child) >= 0) {
    throw std::invalid_argument(where + "link '" + joint.child + "' exists already");
  }
  const int parent = joint.parent < 0 ? num_links() - 1 : joint.parent;
  if (parent >= num_links()) {
    throw std::invalid_argument(where + "parent link id " + std::to_string(joint.parent) +
                                " does not exist");
  }
  joint.parent = parent;
  if (!joint.X_parent_joint.matrix().allFinite() || !joint.X_joint_child.matrix().allFinite()) {
    throw std::invalid_argument(where + "non-finite transform");
  }
  const bool moving = joint.type != JointType::fixed;
  if (moving) {
    const double n = joint.axis.norm();
    if (!std::isfinite(n) || n < 1e-12) {
      throw std::invalid_argument(where + "zero or non-finite axis");
    }
    joint.axis /= n;
    if (std::isnan(joint.lower) || std::isnan(joint.upper) || joint.lower > joint.upper) {
      throw std::invalid_argument(where + "lower limit above upper limit");
    }
  }

  Segment s;
  s.type = joint.type;
  s.parent = parent;
  s.child = num_links();
  s.axis = joint.axis;
  if (moving) {
    for (int k = 0; k < 3; ++k) {
      if (std::abs(joint.axis[k]) == 1.0) {
        s.principal = k;
        s.principal_sign = joint.axis[k];
      }
    }
    s.R_pre = joint.X_parent_joint.linear();
    s.p_pre = joint.X_parent_joint.translation();
    s.R_post = joint.X_joint_child.linear();
    s.p_post = joint.X_joint_child.translation();
    s.has_post = joint.X_joint_child.matrix() != Eigen::Matrix4d::Identity();
  } else {
    // A fixed joint is one constant transform.
    const Isometry3 X = joint.X_parent_joint * joint.X_joint_child;
    s.R_pre = X.linear();
    s.p_pre = X.translation();
  }
  s.pre_rotates = s.R_pre != Matrix3::Identity();

  std::vector<int> ancestors = ancestors_[parent];
  if (moving) {
    s.q_index = dof();
    ancestors.push_back(static_cast<int>(segments_.size()));
    joint_names_.push_back(joint.name);
    const Eigen::Index n = limits_.lower.size();
    limits_.lower.conservativeResize(n + 1);
    limits_.upper.conservativeResize(n + 1);
    limits_.lower[n] = joint.lower;
    limits_.upper[n] = joint.upper;
  }
  segments_.push_back(s);
  link_names_.push_back(joint.child);
  ancestors_.push_back(std::move(ancestors));
  link_poses_.push_back(Isometry3::Identity());
  axis_base_.push_back(Vector3::UnitZ());
  origin_base_.push_back(Vector3::Zero());
  joints_.push_back(std::move(joint));
  return s.child;
}

void KinematicChain::compute(const Eigen::Ref<const VectorX>& q) noexcept {
  for (std::size_t k = 0; k < segments_.size(); ++k) {
    const Segment& s = segments_[k];
    const Isometry3& X_base_parent = link_poses_[s.parent];
    Isometry3& X_base_child = link_poses_[s.child];
    const Matrix3 R_parent = X_base_parent.linear();
    const Vector3 p_parent = X_base_parent.translation();
    // Joint frame J in the base frame.
    const Matrix3 R_joint = s.pre_rotates ? Matrix3(R_parent * s.R_pre) : R_parent;
    const Vector3 p_joint = p_parent + R_parent * s.p_pre;
    switch (s.type) {
      case JointType::fixed:
        X_base_child.linear() = R_joint;
        X_base_child.translation() = p_joint;
        continue;
      case JointType::revolute: {
        const Vector3 z = R_joint * s.axis;
        axis_base_[k] = z;
        origin_base_[k] = p_joint;
        const double c = std::cos(q[s.q_index]);
        const double sn = std::sin(q[s.q_index]);
        Matrix3 R_moved;
        if (s.principal_sign != 0.0) {
          // Rot(+-e_k, q) only mixes the two other columns of R_joint.
          const int i = (s.principal + 1) % 3, j = (s.principal + 2) % 3;
          const double si = s.principal_sign * sn;
          R_moved.col(s.principal) = R_joint.col(s.principal);
          R_moved.col(i) = c * R_joint.col(i) + si * R_joint.col(j);
          R_moved.col(j) = c * R_joint.col(j) - si * R_joint.col(i);
        } else {
          // Rodrigues: Rot(a, q) = I + sin(q) K + (1 - cos(q)) K^2, K = [a]x.
          const Vector3& a = s.axis;
          const double v = 1.0 - c;
          Matrix3 R;
          R << c + a.x() * a.x() * v, a.x() * a.y() * v - a.z() * sn,
              a.x() * a.z() * v + a.y() * sn, a.y() * a.x() * v + a.z() * sn, c + a.y() * a.y() * v,
              a.y() * a.z() * v - a.x() * sn, a.z() * a.x() * v - a.y() * sn,
              a.z() * a.y() * v + a.x() * sn, c + a.z() * a.z() * v;
          R_moved.noalias() = R_joint * R;
        }
        if (s.has_post) {
          X_base_child.linear() = R_moved * s.R_post;
          X_base_child.translation() = p_joint + R_moved * s.p_post;
        } else {
          X_base_child.linear() = R_moved;
          X_base_child.translation() = p_joint;
        }
        break;
      }
      case JointType::prismatic: {
        const Vector3 z = R_joint * s.axis;
        axis_base_[k] = z;
        origin_base_[k] = p_joint;
        const Vector3 p_moved = p_joint + q[s.q_index] * z;
        if (s.has_post) {
          X_base_child.linear() = R_joint * s.R_post;
          X_base_child.translation() = p_moved + R_joint * s.p_post;
        } else {
          X_base_child.linear() = R_joint;
          X_base_child.translation() = p_moved;
        }
        break;
      }
    }
  }
}

void KinematicChain::point_jacobian(int link, const Vector3& p_base,
                                    Eigen::Ref<Jacobian> J) const noexcept {
  J.setZero();
  for (const int k : ancestors_[link]) {
    const Segment& s = segments_[k];
    const Vector3& z = axis_base_[k];
    if (s.type == JointType::revolute) {
      J.col(s.q_index).head<3>() = z.cross(p_base - origin_base_[k]);
      J.col(s.q_index).tail<3>() = z;
    } else {
      J.col(s.q_index).head<3>() = z;
    }
  }
}

}  // namespace vfkit
