#pragma once
// Orocos KDL chains built from a URDF file with urdfdom, the way kdl_parser builds them (one
// segment per URDF joint): forward kinematics independent of vfkit's urdf plugin, for tests
// that judge vfkit's kinematics or its controller from outside.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <urdf_parser/urdf_parser.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>

namespace vfkit::testing {

inline KDL::Frame to_kdl(const urdf::Pose& pose) {
  return KDL::Frame(
      KDL::Rotation::Quaternion(pose.rotation.x, pose.rotation.y, pose.rotation.z, pose.rotation.w),
      KDL::Vector(pose.position.x, pose.position.y, pose.position.z));
}

/// The KDL chain from link `base` to link `tip` of `file`. Throws std::runtime_error if the
/// file does not parse or the links are not on one chain.
inline KDL::Chain kdl_chain(const std::filesystem::path& file, const std::string& base,
                            const std::string& tip) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(file.string());
  if (!model) throw std::runtime_error("cannot parse " + file.string());
  std::vector<urdf::LinkConstSharedPtr> links;
  for (urdf::LinkConstSharedPtr l = model->getLink(tip); l && l->name != base; l = l->getParent()) {
    links.push_back(l);
    if (!l->getParent())
      throw std::runtime_error(base + " is not above " + tip + " in " + file.string());
  }
  if (links.empty() && base != tip)
    throw std::runtime_error("no link " + tip + " in " + file.string());
  KDL::Chain chain;
  for (auto it = links.rbegin(); it != links.rend(); ++it) {
    const urdf::JointConstSharedPtr& j = (*it)->parent_joint;
    const KDL::Frame F = to_kdl(j->parent_to_joint_origin_transform);
    const KDL::Vector axis(j->axis.x, j->axis.y, j->axis.z);
    KDL::Joint joint(j->name, KDL::Joint::None);
    if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS) {
      joint = KDL::Joint(j->name, F.p, F.M * axis, KDL::Joint::RotAxis);
    } else if (j->type == urdf::Joint::PRISMATIC) {
      joint = KDL::Joint(j->name, F.p, F.M * axis, KDL::Joint::TransAxis);
    }
    chain.addSegment(KDL::Segment((*it)->name, joint, F));
  }
  return chain;
}

}  // namespace vfkit::testing
