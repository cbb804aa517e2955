// A robot that exists only for the fail-safe tests: a planar 2-link arm (links 0.4 m, 0.3 m,
// joints about +z) whose Jacobian turns NaN once q[0] exceeds `nan_above`, and whose
// set_configuration() reports failure once q[0] exceeds `fail_above`. It lets a test feed the
// controller a broken Jacobian, or a failed kinematics computation, at a chosen configuration.

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <vfkit/sdk/kinematic_chain.h>
#include <vfkit/sdk/plugin.h>

namespace {

struct NanArmParams {
  double nan_above = 1.0;
  double fail_above = 10.0;
  static void describe(vfkit::ParamSchema<NanArmParams>& s) {
    s.add("nan_above", &NanArmParams::nan_above,
          {.unit = "rad", .description = "the Jacobian is NaN where q[0] > nan_above"});
    s.add("fail_above", &NanArmParams::fail_above,
          {.unit = "rad",
           .description = "set_configuration() returns false where q[0] > fail_above"});
  }
};

vfkit::KinematicChain two_links() {
  vfkit::KinematicChain chain("base");
  for (int i = 0; i < 2; ++i) {
    vfkit::ChainJoint j;
    j.name = "joint" + std::to_string(i + 1);
    j.type = vfkit::JointType::revolute;
    j.child = "link" + std::to_string(i + 1);
    if (i > 0) j.X_parent_joint.translation() = vfkit::Vector3(0.4, 0.0, 0.0);
    j.axis = vfkit::Vector3::UnitZ();
    j.lower = -std::numeric_limits<double>::infinity();
    j.upper = std::numeric_limits<double>::infinity();
    chain.add(std::move(j));
  }
  vfkit::ChainJoint tip;
  tip.name = "tip_joint";
  tip.type = vfkit::JointType::fixed;
  tip.child = "tip";
  tip.X_parent_joint.translation() = vfkit::Vector3(0.3, 0.0, 0.0);
  chain.add(std::move(tip));
  return chain;
}

class NanArm final : public vfkit::Robot {
 public:
  explicit NanArm(const NanArmParams& p)
      : chain_(two_links()), nan_above_(p.nan_above), fail_above_(p.fail_above) {
    chain_.compute(vfkit::VectorX::Zero(2));
  }
  int dof() const noexcept override { return chain_.dof(); }
  const std::vector<std::string>& link_names() const noexcept override {
    return chain_.link_names();
  }
  const std::vector<std::string>& joint_names() const noexcept override {
    return chain_.joint_names();
  }
  const vfkit::JointLimits& joint_limits() const noexcept override { return chain_.joint_limits(); }

 private:
  bool do_set_configuration(const Eigen::Ref<const vfkit::VectorX>& q) noexcept override {
    if (q[0] > fail_above_) return false;
    broken_ = q[0] > nan_above_;
    chain_.compute(q);
    return true;
  }
  const vfkit::Isometry3& do_link_pose(int link) const noexcept override {
    return chain_.link_pose(link);
  }
  void do_point_jacobian(int link, const vfkit::Vector3& p_base,
                         Eigen::Ref<vfkit::Jacobian> J) const noexcept override {
    chain_.point_jacobian(link, p_base, J);
    if (broken_) J(0, 0) = std::numeric_limits<double>::quiet_NaN();
  }

  vfkit::KinematicChain chain_;
  double nan_above_;
  double fail_above_;
  bool broken_ = false;
};

}  // namespace

VFKIT_ROBOT_PLUGIN(NanArm, NanArmParams, "test robot: planar 2-link arm, NaN Jacobian past a q")
