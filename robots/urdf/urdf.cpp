// urdf: a serial chain read from a URDF file (urdfdom), between a base link and a tip link.
// urdfdom only parses; the kinematics is vfkit's KinematicChain. See README.md.

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include "vfkit/sdk/errors.h"
#include "vfkit/sdk/kinematic_chain.h"
#include "vfkit/sdk/params.h"
#include "vfkit/sdk/plugin.h"

namespace vfkit {
namespace {

struct UrdfParams {
  std::string file;
  std::string base_link;
  std::string tip_link;

  static void describe(ParamSchema<UrdfParams>& s) {
    s.file("file", &UrdfParams::file,
           {.unit = "",
            .description = "URDF file; a relative path is resolved against the folder of the "
                           "JSON file",
            .required = true});
    s.add("base_link", &UrdfParams::base_link,
          {.unit = "",
           .description = "link whose frame is the robot's base frame; empty: the URDF's root "
                          "link"});
    s.add("tip_link", &UrdfParams::tip_link,
          {.unit = "",
           .description = "last link of the chain; must be below base_link in the URDF tree",
           .required = true});
  }
};

// Collects what urdfdom reports through console_bridge while parsing, instead of printing it.
class CapturedLog final : public console_bridge::OutputHandler {
 public:
  CapturedLog() { console_bridge::useOutputHandler(this); }
  ~CapturedLog() override { console_bridge::restorePreviousOutputHandler(); }
  CapturedLog(const CapturedLog&) = delete;
  CapturedLog& operator=(const CapturedLog&) = delete;
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      errors_ += (errors_.empty() ? "" : "; ") + text;
    }
  }
  const std::string& errors() const { return errors_; }

 private:
  std::string errors_;
};

urdf::ModelInterfaceSharedPtr load_model(const std::string& file) {
  // A device or FIFO (/dev/zero) would be read into memory forever: regular files only, and
  // at most the size vfkit's JSON reader accepts.
  std::error_code ec;
  if (std::filesystem::exists(file, ec) && !std::filesystem::is_regular_file(file, ec)) {
    throw InputError("file", "'" + file + "' is not a regular file");
  }
  if (const auto size = std::filesystem::file_size(file, ec);
      !ec && size > (std::uintmax_t{64} << 20)) {
    throw InputError("file", "'" + file + "' is larger than 64 MiB, refusing to read it");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw InputError("file", "cannot open URDF file '" + file + "': " + std::strerror(errno));
  }
  std::ostringstream text;
  text << in.rdbuf();
  urdf::ModelInterfaceSharedPtr model;
  std::string reason;
  {
    CapturedLog log;
    model = urdf::parseURDF(text.str());
    reason = log.errors();
  }
  if (!model) {
    throw InputError("file", "'" + file + "' is not a valid URDF" +
                                 (reason.empty() ? std::string() : ": " + reason));
  }
  return model;
}

std::string known_links(const urdf::ModelInterface& model) {
  std::string list;
  for (const auto& [name, link] : model.links_) list += (list.empty() ? "" : ", ") + name;
  return list;
}

Isometry3 to_isometry(const urdf::Pose& pose) {
  Isometry3 X = Isometry3::Identity();
  X.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  X.translation() = Vector3(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

const char* type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FIXED:
      return "fixed";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    default:
      return "unknown";
  }
}

KinematicChain build_chain(const UrdfParams& p) {
  const urdf::ModelInterfaceSharedPtr model = load_model(p.file);
  const std::string file_name = std::filesystem::path(p.file).filename().string();
  const std::string base_name = p.base_link.empty() ? model->getRoot()->name : p.base_link;
  const urdf::LinkConstSharedPtr base = model->getLink(base_name);
  if (!base) {
    throw InputError("base_link", "unknown link '" + base_name + "' in " + file_name +
                                      " (links: " + known_links(*model) + ")");
  }
  const urdf::LinkConstSharedPtr tip = model->getLink(p.tip_link);
  if (!tip) {
    throw InputError("tip_link", "unknown link '" + p.tip_link + "' in " + file_name +
                                     " (links: " + known_links(*model) + ")");
  }
  if (tip == base) {
    throw InputError("tip_link", "expected a link below base_link '" + base_name + "' in " +
                                     file_name + ", got the base link itself");
  }

  // Walk up from the tip; the base must be an ancestor.
  std::vector<urdf::JointConstSharedPtr> joints;
  for (urdf::LinkConstSharedPtr link = tip; link != base; link = link->getParent()) {
    if (!link->getParent()) {
      throw InputError("tip_link", "link '" + p.tip_link + "' is not below base_link '" +
                                       base_name + "' in " + file_name);
    }
    joints.push_back(link->parent_joint);
  }
  std::reverse(joints.begin(), joints.end());

  const double inf = std::numeric_limits<double>::infinity();
  KinematicChain chain(base_name);
  for (const urdf::JointConstSharedPtr& uj : joints) {
    const std::string where = "joint '" + uj->name + "' on the chain " + base_name + " -> " +
                              p.tip_link + " in " + file_name;
    if (uj->mimic) {
      throw InputError("tip_link", where + " is a mimic joint (of '" + uj->mimic->joint_name +
                                       "'); mimic joints on the chain are not supported");
    }
    ChainJoint j;
    j.name = uj->name;
    j.child = uj->child_link_name;
    j.X_parent_joint = to_isometry(uj->parent_to_joint_origin_transform);
    j.axis = Vector3(uj->axis.x, uj->axis.y, uj->axis.z);
    switch (uj->type) {
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::PRISMATIC:
        j.type = uj->type == urdf::Joint::REVOLUTE ? JointType::revolute : JointType::prismatic;
        j.lower = uj->limits ? uj->limits->lower : -inf;
        j.upper = uj->limits ? uj->limits->upper : inf;
        break;
      case urdf::Joint::CONTINUOUS:
        j.type = JointType::revolute;
        break;
      case urdf::Joint::FIXED:
        j.type = JointType::fixed;
        break;
      default:
        throw InputError("tip_link", where + " is " + type_name(uj->type) +
                                         "; only revolute, continuous, prismatic and fixed "
                                         "joints are supported");
    }
    if (j.type != JointType::fixed) {
      if (!(j.axis.allFinite() && j.axis.norm() > 1e-12)) {
        throw InputError("file", where + " has a zero axis");
      }
      if (!(j.lower <= j.upper)) {
        throw InputError("file", where + " has lower limit " + Json(j.lower).dump() +
                                     " above upper limit " + Json(j.upper).dump());
      }
    }
    chain.add(std::move(j));
  }
  return chain;
}

class UrdfRobot final : public ChainRobot {
 public:
  explicit UrdfRobot(const UrdfParams& p) : ChainRobot(build_chain(p)) {}
};

}  // namespace
}  // namespace vfkit

VFKIT_ROBOT_PLUGIN(vfkit::UrdfRobot, vfkit::UrdfParams,
                   "Serial chain between two links of a URDF file (revolute, continuous, "
                   "prismatic, fixed joints)")
