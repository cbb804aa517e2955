// steady_hand: a 7-DoF kinematic model of the JHU Steady-Hand robot (Taylor et al., IJRR 1999):
// Cartesian XYZ stages, a remote-centre-of-motion (RCM) rotation pair, tool roll and tool
// insertion. See README.md for the frames, the zero configuration and where the numbers come
// from.

#include <numbers>
#include <string>
#include <vector>

#include "vfkit/sdk/errors.h"
#include "vfkit/sdk/kinematic_chain.h"
#include "vfkit/sdk/params.h"
#include "vfkit/sdk/plugin.h"

namespace vfkit {
namespace {

constexpr int kDof = 7;

struct SteadyHandParams {
  double tool_length = 0.10;
  double tool_holder_offset = 0.05;
  Vector3 handle_offset = Vector3(0.0, 0.0, -0.04);
  Vector3 rcm_position = Vector3(0.0, 0.0, 0.05);
  std::vector<double> joint_lower = {-0.05, -0.05, -0.05, -0.5236, -0.5236, -std::numbers::pi,
                                     -0.025};
  std::vector<double> joint_upper = {0.05, 0.05, 0.05, 0.5236, 0.5236, std::numbers::pi, 0.025};

  static void describe(ParamSchema<SteadyHandParams>& s) {
    s.add("tool_length", &SteadyHandParams::tool_length,
          {.unit = "m",
           .description = "distance from the tool holder to the tool tip along the shaft (+z of "
                          "tool_holder)",
           .min = 0.0,
           .min_exclusive = true});
    s.add("tool_holder_offset", &SteadyHandParams::tool_holder_offset,
          {.unit = "m",
           .description = "distance from the RCM point back up the shaft to the tool holder at "
                          "zero insertion (negative: holder below the RCM point)"});
    s.add("handle_offset", &SteadyHandParams::handle_offset,
          {.unit = "m",
           .description = "position of the handle (where the user holds the tool) in the "
                          "tool_holder frame; the handle frame has the holder's axes"});
    s.add("rcm_position", &SteadyHandParams::rcm_position,
          {.unit = "m",
           .description = "the remote centre of motion in the base frame with the XYZ stages at "
                          "zero"});
    s.add("joint_lower", &SteadyHandParams::joint_lower,
          {.unit = "m, rad",
           .description = "lower joint limits: stage x, y, z (m), RCM tilt x, tilt y, tool roll "
                          "(rad), tool insertion (m)",
           .min_items = kDof,
           .max_items = kDof});
    s.add("joint_upper", &SteadyHandParams::joint_upper,
          {.unit = "m, rad",
           .description = "upper joint limits, same order as joint_lower",
           .min_items = kDof,
           .max_items = kDof});
  }
};

KinematicChain build_chain(const SteadyHandParams& p) {
  for (int i = 0; i < kDof; ++i) {
    if (!(p.joint_lower[i] < p.joint_upper[i])) {
      throw InputError("joint_upper[" + std::to_string(i) + "]",
                       "expected a value above joint_lower[" + std::to_string(i) +
                           "] = " + Json(p.joint_lower[i]).dump() + ", got " +
                           Json(p.joint_upper[i]).dump());
    }
  }
  KinematicChain chain("base");
  auto joint = [&](const char* name, JointType type, const char* child, const Vector3& axis) {
    ChainJoint j;
    j.name = name;
    j.type = type;
    j.child = child;
    j.axis = axis;
    const int i = chain.dof();
    j.lower = p.joint_lower[i];
    j.upper = p.joint_upper[i];
    return j;
  };
  // XYZ stages along the base axes.
  chain.add(joint("stage_x", JointType::prismatic, "x_stage", Vector3::UnitX()));
  chain.add(joint("stage_y", JointType::prismatic, "y_stage", Vector3::UnitY()));
  chain.add(joint("stage_z", JointType::prismatic, "z_stage", Vector3::UnitZ()));
  // RCM pair. The first tilt is about the base x axis through the RCM point; its frame is
  // turned by pi about x so that z, the tool direction, points down into the workspace.
  ChainJoint tilt_x = joint("rcm_tilt_x", JointType::revolute, "rcm_outer", Vector3::UnitX());
  tilt_x.X_parent_joint.translation() = p.rcm_position;
  tilt_x.X_parent_joint.linear() =
      Eigen::AngleAxisd(std::numbers::pi, Vector3::UnitX()).toRotationMatrix();
  chain.add(std::move(tilt_x));
  chain.add(joint("rcm_tilt_y", JointType::revolute, "rcm_inner", Vector3::UnitY()));
  // Roll about and insertion along the tool shaft, which passes through the RCM point.
  chain.add(joint("tool_roll", JointType::revolute, "roll", Vector3::UnitZ()));
  ChainJoint insertion =
      joint("tool_insertion", JointType::prismatic, "tool_holder", Vector3::UnitZ());
  insertion.X_parent_joint.translation() = Vector3(0.0, 0.0, -p.tool_holder_offset);
  const int holder = chain.add(std::move(insertion));

  ChainJoint handle;
  handle.name = "handle_joint";
  handle.child = "handle";
  handle.parent = holder;
  handle.X_parent_joint.translation() = p.handle_offset;
  chain.add(std::move(handle));
  ChainJoint tip;
  tip.name = "tool_tip_joint";
  tip.child = "tool_tip";
  tip.parent = holder;
  tip.X_parent_joint.translation() = Vector3(0.0, 0.0, p.tool_length);
  chain.add(std::move(tip));
  return chain;
}

class SteadyHand final : public ChainRobot {
 public:
  explicit SteadyHand(const SteadyHandParams& p) : ChainRobot(build_chain(p)) {}
};

}  // namespace
}  // namespace vfkit

VFKIT_ROBOT_PLUGIN(vfkit::SteadyHand, vfkit::SteadyHandParams,
                   "JHU Steady-Hand robot, 7 DoF: XYZ stages, RCM tilt pair, tool roll, insertion")
