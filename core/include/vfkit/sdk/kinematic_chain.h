#pragma once
/// @file kinematic_chain.h
/// Forward kinematics and geometric Jacobians of a chain of rigid links connected by
/// revolute, prismatic and fixed joints, shared by the robot plugins (planar_nlink,
/// steady_hand, dh_chain, urdf), and ChainRobot, a vfkit::Robot that delegates to one.
///
/// Model. Link 0 is the base; every other link is the child of exactly one joint. Joint s
/// connects its parent link P to its child link C by
///
///   X_P_C(q) = X_P_J * M(q) * X_J_C
///
/// where X_P_J places the joint frame J in the parent at q = 0, M(q) is the joint motion
/// (Rot(axis, q) for a revolute joint, Trans(q * axis) for a prismatic one, identity for a
/// fixed one; `axis` is a unit vector in J), and X_J_C places the child in the moved joint
/// frame. URDF joints have X_J_C = identity; Denavit-Hartenberg joints use it for the link
/// parameters that follow the joint variable. The parent of a joint is normally the link
/// added just before it (a serial chain), but any earlier link may be named, so fixed frames
/// such as a handle and a tool tip can both hang off a tool holder. The Jacobian of a link
/// then has non-zero columns only for the joints on the path from the base to that link.
///
/// Units: metres and radians; poses X_base_link map link coordinates to base coordinates.
///
/// Two phases, as for every vfkit robot. Building the chain (add()) allocates and throws
/// std::invalid_argument for a malformed joint (it is a programming error in the plugin that
/// passed it on: plugins validate user input first and report it as InputError). Afterwards
/// compute(), link_pose() and point_jacobian() are noexcept and allocate nothing: every
/// cache is sized when the joint is added.

#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "vfkit/sdk/robot.h"
#include "vfkit/sdk/types.h"

namespace vfkit {

/// How a joint moves its child link.
enum class JointType {
  revolute,   ///< rotation by q (rad) about the unit axis
  prismatic,  ///< translation by q (m) along the unit axis
  fixed,      ///< no motion, no entry in q
};
/// The joint type as written in files ("revolute", "prismatic", "fixed").
const char* to_string(JointType type) noexcept;

/// One joint of a KinematicChain and the link it carries.
struct ChainJoint {
  std::string name;  ///< joint name, reported by joint_names() if actuated
  JointType type = JointType::fixed;
  std::string child;  ///< name of the link this joint carries (unique)
  /// Link id of the parent (0 = base); -1 means the link added last (a serial chain).
  int parent = -1;
  Isometry3 X_parent_joint = Isometry3::Identity();  ///< joint frame J in the parent, q = 0
  Vector3 axis = Vector3::UnitZ();  ///< motion axis in J; normalised by add(); unused if fixed
  Isometry3 X_joint_child = Isometry3::Identity();  ///< child frame in the moved joint frame
  double lower = -std::numeric_limits<double>::infinity();  ///< position limit (rad or m)
  double upper = std::numeric_limits<double>::infinity();   ///< position limit (rad or m)
};

/// Forward kinematics and point Jacobians of a tree of links whose joints are revolute,
/// prismatic or fixed (a serial chain in the usual case). See the file comment for the model.
class KinematicChain {
 public:
  /// An empty chain: only the base link, called `base_link`, at the identity.
  explicit KinematicChain(std::string base_link = "base");

  /// Appends `joint` and its child link; returns the child's link id. Actuated joints take the
  /// next entry of q in the order they are added. Throws std::invalid_argument if the child
  /// name is empty or taken, the parent id is invalid, the axis of a moving joint is zero or
  /// not finite, or lower > upper. Not real-time safe (allocates).
  int add(ChainJoint joint);

  /// Number of actuated (revolute or prismatic) joints: the length of q.
  int dof() const noexcept { return static_cast<int>(joint_names_.size()); }
  /// Number of links including the base.
  int num_links() const noexcept { return static_cast<int>(link_names_.size()); }
  /// Link names, index = link id; the base is link 0.
  const std::vector<std::string>& link_names() const noexcept { return link_names_; }
  /// Names of the actuated joints in the order of q.
  const std::vector<std::string>& joint_names() const noexcept { return joint_names_; }
  /// Position limits of the actuated joints in the order of q (rad or m, +-inf if none).
  const JointLimits& joint_limits() const noexcept { return limits_; }
  /// Id of the link called `name`, or -1 if there is none.
  int find_link(std::string_view name) const noexcept;
  /// The joints as added (X_parent_joint etc. as given, axes normalised).
  const std::vector<ChainJoint>& joints() const noexcept { return joints_; }
  /// The parent link id of link `link` (a valid id; -1 for the base): link k is the child of
  /// joint k - 1.
  int parent_link(int link) const noexcept {
    return link == 0 ? -1 : joints_[static_cast<std::size_t>(link - 1)].parent;
  }

  /// Computes and caches every joint frame and link pose at q (length dof(), rad / m; the
  /// caller checks the length). Real-time safe: noexcept, no allocation.
  void compute(const Eigen::Ref<const VectorX>& q) noexcept;

  /// X_base_link of link `link` (a valid id) at the last compute(). Real-time safe.
  const Isometry3& link_pose(int link) const noexcept { return link_poses_[link]; }

  /// Writes the geometric Jacobian `[J_p; J_r]` (6 x dof, base frame) of the point of link
  /// `link` that is at `p_base` (m, base frame) at the last compute(): column i is
  /// [z_i x (p_base - o_i); z_i] for a revolute joint with base-frame unit axis z_i through
  /// o_i, [z_i; 0] for a prismatic joint, and zero for a joint that is not between the base
  /// and `link`. `J` must be 6 x dof. Real-time safe: noexcept, no allocation.
  void point_jacobian(int link, const Vector3& p_base, Eigen::Ref<Jacobian> J) const noexcept;

 private:
  struct Segment {
    JointType type = JointType::fixed;
    int parent = 0;
    int child = 0;
    int q_index = -1;  // -1 for fixed joints
    bool has_post = false;
    bool pre_rotates = true;  // R_pre is not the identity
    // Axis along a principal direction: +-1 for +-e_k (k = principal), 0 for a general axis.
    int principal = 0;
    double principal_sign = 0.0;
    Matrix3 R_pre = Matrix3::Identity();  // X_parent_joint
    Vector3 p_pre = Vector3::Zero();
    Matrix3 R_post = Matrix3::Identity();  // X_joint_child
    Vector3 p_post = Vector3::Zero();
    Vector3 axis = Vector3::UnitZ();
  };

  std::vector<ChainJoint> joints_;
  std::vector<Segment> segments_;
  std::vector<std::string> link_names_;
  std::vector<std::string> joint_names_;
  JointLimits limits_;
  /// Per link: the segments of its actuated ancestor joints (base to link).
  std::vector<std::vector<int>> ancestors_;
  // Caches written by compute().
  std::vector<Isometry3> link_poses_;
  std::vector<Vector3> axis_base_;    // per segment: unit joint axis in the base frame
  std::vector<Vector3> origin_base_;  // per segment: joint frame origin in the base frame
};

/// A vfkit::Robot whose kinematics is one KinematicChain. A robot plugin builds the chain
/// from its parameters and passes it to this constructor; everything else is delegated.
/// The chain is evaluated at q = 0 on construction, so link_pose() is valid from the start.
class ChainRobot : public Robot {
 public:
  /// The Robot interface, delegated to the chain (see robot.h).
  int dof() const noexcept override { return chain_.dof(); }
  const std::vector<std::string>& link_names() const noexcept override {
    return chain_.link_names();
  }
  const std::vector<std::string>& joint_names() const noexcept override {
    return chain_.joint_names();
  }
  const JointLimits& joint_limits() const noexcept override { return chain_.joint_limits(); }
  int link_parent(int link) const noexcept override { return chain_.parent_link(link); }
  /// The chain, for plugins that want to add behaviour on top of it.
  const KinematicChain& chain() const noexcept { return chain_; }

 protected:
  /// Takes the finished chain and evaluates it at q = 0. May allocate (construction phase).
  explicit ChainRobot(KinematicChain chain) : chain_(std::move(chain)) {
    chain_.compute(VectorX::Zero(chain_.dof()));
  }

 private:
  bool do_set_configuration(const Eigen::Ref<const VectorX>& q) noexcept override {
    chain_.compute(q);
    return true;
  }
  const Isometry3& do_link_pose(int link) const noexcept override { return chain_.link_pose(link); }
  void do_point_jacobian(int link, const Vector3& p_base,
                         Eigen::Ref<Jacobian> J) const noexcept override {
    chain_.point_jacobian(link, p_base, J);
  }

  KinematicChain chain_;
};

}  // namespace vfkit
