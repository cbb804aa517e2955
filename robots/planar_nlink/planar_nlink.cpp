// planar_nlink: N revolute joints about +z, links along the x axes of their frames, moving in
// the x-y plane of the base frame. See README.md for frames and parameters.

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

struct PlanarNLinkParams {
  std::vector<double> links;
  std::vector<double> joint_limits;

  static void describe(ParamSchema<PlanarNLinkParams>& s) {
    s.add("links", &PlanarNLinkParams::links,
          {.unit = "m",
           .description = "link lengths L1..LN, base to tip; one revolute joint per link",
           .min = 0.0,
           .min_exclusive = true,
           .required = true,
           .min_items = 1,
           .max_items = 1000});
    s.add("joint_limits", &PlanarNLinkParams::joint_limits,
          {.unit = "rad",
           .description = "symmetric joint limits |q_i| <= a_i: [] for none, [a] for every "
                          "joint, or one a_i per joint",
           .min = 0.0,
           .min_exclusive = true,
           .max_items = 1000});
  }
};

KinematicChain build_chain(const PlanarNLinkParams& p) {
  const std::size_t n = p.links.size();
  if (p.joint_limits.size() > 1 && p.joint_limits.size() != n) {
    throw InputError("joint_limits", "expected 0, 1 or " + std::to_string(n) +
                                         " entries (one per link), got " +
                                         std::to_string(p.joint_limits.size()));
  }
  const double inf = std::numeric_limits<double>::infinity();
  KinematicChain chain("base");
  for (std::size_t i = 0; i < n; ++i) {
    ChainJoint j;
    j.name = "joint" + std::to_string(i + 1);
    j.type = JointType::revolute;
    j.child = "link" + std::to_string(i + 1);
    if (i > 0) j.X_parent_joint.translation() = Vector3(p.links[i - 1], 0.0, 0.0);
    j.axis = Vector3::UnitZ();
    const double a = p.joint_limits.empty()       ? inf
                     : p.joint_limits.size() == 1 ? p.joint_limits[0]
                                                  : p.joint_limits[i];
    j.lower = -a;
    j.upper = a;
    chain.add(std::move(j));
  }
  ChainJoint tip;
  tip.name = "tip_joint";
  tip.type = JointType::fixed;
  tip.child = "tip";
  tip.X_parent_joint.translation() = Vector3(p.links[n - 1], 0.0, 0.0);
  chain.add(std::move(tip));
  return chain;
}

class PlanarNLink final : public ChainRobot {
 public:
  explicit PlanarNLink(const PlanarNLinkParams& p) : ChainRobot(build_chain(p)) {}
};

}  // namespace
}  // namespace vfkit

VFKIT_ROBOT_PLUGIN(vfkit::PlanarNLink, vfkit::PlanarNLinkParams,
                   "Planar arm of N revolute joints about +z (links along x, moving in x-y)")
