// dh_chain: a serial chain of revolute and prismatic joints from standard or modified
// Denavit-Hartenberg parameters. See README.md for the conventions and the parameters.

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "vfkit/sdk/errors.h"
#include "vfkit/sdk/kinematic_chain.h"
#include "vfkit/sdk/params.h"
#include "vfkit/sdk/plugin.h"

namespace vfkit {
namespace {

struct DhJoint {
  std::string type = "revolute";
  double a = 0.0;
  double alpha = 0.0;
  double d = 0.0;
  double theta = 0.0;
  double lower = -kInfinity;
  double upper = kInfinity;

  static void describe(ParamSchema<DhJoint>& s) {
    s.choice("type", &DhJoint::type, {"revolute", "prismatic"},
             {.unit = "",
              .description = "joint type: revolute (q is added to theta) or prismatic (q is "
                             "added to d)"});
    s.add("a", &DhJoint::a,
          {.unit = "m", .description = "link length a (standard: a_i; modified: a_{i-1})"});
    s.add("alpha", &DhJoint::alpha,
          {.unit = "rad",
           .description = "link twist alpha (standard: alpha_i; modified: alpha_{i-1})"});
    s.add("d", &DhJoint::d,
          {.unit = "m",
           .description = "link offset d_i (the offset at q = 0 for a prismatic joint)"});
    s.add("theta", &DhJoint::theta,
          {.unit = "rad",
           .description = "joint angle theta_i (the offset at q = 0 for a revolute joint)"});
    s.add("lower", &DhJoint::lower,
          {.unit = "rad or m",
           .description = "lower position limit of q; magnitude >= 1e20 means none"});
    s.add("upper", &DhJoint::upper,
          {.unit = "rad or m",
           .description = "upper position limit of q; magnitude >= 1e20 means none"});
  }
};

struct DhPose {
  Vector3 position = Vector3::Zero();
  Vector3 rpy = Vector3::Zero();

  static void describe(ParamSchema<DhPose>& s) {
    s.add("position", &DhPose::position,
          {.unit = "m", .description = "translation of the frame in its parent"});
    s.add("rpy", &DhPose::rpy,
          {.unit = "rad",
           .description = "roll, pitch, yaw about the fixed parent x, y, z axes (URDF "
                          "convention: R = Rz(yaw) Ry(pitch) Rx(roll))"});
  }

  Isometry3 isometry() const {
    Isometry3 X = Isometry3::Identity();
    X.linear() = (Eigen::AngleAxisd(rpy.z(), Vector3::UnitZ()) *
                  Eigen::AngleAxisd(rpy.y(), Vector3::UnitY()) *
                  Eigen::AngleAxisd(rpy.x(), Vector3::UnitX()))
                     .toRotationMatrix();
    X.translation() = position;
    return X;
  }
};

struct DhChainParams {
  std::string convention = "standard";
  std::vector<DhJoint> joints;
  DhPose base;
  DhPose tool;

  static void describe(ParamSchema<DhChainParams>& s) {
    s.choice("convention", &DhChainParams::convention, {"standard", "modified"},
             {.unit = "",
              .description = "standard (distal) DH: X = Rz(theta) Tz(d) Tx(a) Rx(alpha); "
                             "modified (proximal, Craig) DH: X = Rx(alpha) Tx(a) Rz(theta) Tz(d)"});
    s.list("joints", &DhChainParams::joints,
           {.unit = "",
            .description = "the joints from the base to the tip, one DH row each",
            .required = true,
            .min_items = 1,
            .max_items = 1000});
    s.object("base", &DhChainParams::base,
             {.unit = "",
              .description = "pose of DH frame 0 (standard) or of the frame before joint 1 "
                             "(modified) in the base frame; default identity"});
    s.object("tool", &DhChainParams::tool,
             {.unit = "",
              .description = "pose of the tool frame in the last DH frame; default identity"});
  }
};

Isometry3 rot_x(double angle) {
  Isometry3 X = Isometry3::Identity();
  X.linear() = Eigen::AngleAxisd(angle, Vector3::UnitX()).toRotationMatrix();
  return X;
}
Isometry3 rot_z(double angle) {
  Isometry3 X = Isometry3::Identity();
  X.linear() = Eigen::AngleAxisd(angle, Vector3::UnitZ()).toRotationMatrix();
  return X;
}
Isometry3 trans(double x, double z) {
  Isometry3 X = Isometry3::Identity();
  X.translation() = Vector3(x, 0.0, z);
  return X;
}
double limit(double value) {
  if (value >= kInfinity) return std::numeric_limits<double>::infinity();
  if (value <= -kInfinity) return -std::numeric_limits<double>::infinity();
  return value;
}

KinematicChain build_chain(const DhChainParams& p) {
  const bool modified = p.convention == "modified";
  KinematicChain chain("base");
  for (std::size_t i = 0; i < p.joints.size(); ++i) {
    const DhJoint& row = p.joints[i];
    const std::string path = "joints[" + std::to_string(i) + "]";
    if (!(limit(row.lower) <= limit(row.upper))) {
      throw InputError(path + ".upper", "expected a value >= lower = " + Json(row.lower).dump() +
                                            ", got " + Json(row.upper).dump());
    }
    ChainJoint j;
    j.name = "joint" + std::to_string(i + 1);
    j.child = "link" + std::to_string(i + 1);
    j.type = row.type == "prismatic" ? JointType::prismatic : JointType::revolute;
    j.axis = Vector3::UnitZ();
    j.lower = limit(row.lower);
    j.upper = limit(row.upper);
    // The joint variable moves about / along z of the joint frame, so the factors before it
    // go to X_parent_joint and those after it to X_joint_child (Rz and Tz commute, so the
    // offsets theta and d may stand on either side of the motion).
    const Isometry3 X_first = i == 0 ? p.base.isometry() : Isometry3::Identity();
    if (modified) {
      j.X_parent_joint = X_first * rot_x(row.alpha) * trans(row.a, 0.0);
      j.X_joint_child = rot_z(row.theta) * trans(0.0, row.d);
    } else {
      j.X_parent_joint = X_first;
      j.X_joint_child = rot_z(row.theta) * trans(0.0, row.d) * trans(row.a, 0.0) * rot_x(row.alpha);
    }
    chain.add(std::move(j));
  }
  ChainJoint tool;
  tool.name = "tool_joint";
  tool.child = "tool";
  tool.X_parent_joint = p.tool.isometry();
  chain.add(std::move(tool));
  return chain;
}

class DhChain final : public ChainRobot {
 public:
  explicit DhChain(const DhChainParams& p) : ChainRobot(build_chain(p)) {}
};

}  // namespace
}  // namespace vfkit

VFKIT_ROBOT_PLUGIN(vfkit::DhChain, vfkit::DhChainParams,
                   "Serial chain from standard or modified Denavit-Hartenberg parameters")
