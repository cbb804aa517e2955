// vfkit robot: a robot plugin's joints, limits and links, or its forward kinematics and
// Jacobian at a configuration.

#include <cmath>

#include <vfkit/assembly.h>
#include <vfkit/plugin_registry.h>

#include "cli.h"

namespace vfkit::cli {
namespace {

int run(const Args& args) {
  if (args.positional.size() != 1) usage_error("robot", "expected exactly one ROBOT.json");
  const std::filesystem::path file = args.positional[0];
  static const ParamSchema<RobotSpec> schema;
  RobotSpec spec;
  std::filesystem::path base = file.parent_path().empty() ? "." : file.parent_path();
  PluginRegistry registry;
  PluginPtr<Robot> robot;
  const Json document = read_json_file(file);
  try {
    spec = schema.read(document, ParamContext{base});
  } catch (const InputError& e) {
    throw e.in_file(file.string());
  }
  try {
    robot = registry.create_robot(spec.plugin, spec.params, ParamContext{base});
  } catch (const InputError& e) {
    throw e.within(e.path().empty() ? "plugin" : "params").in_file(file.string());
  }
  const int dof = robot->dof();
  if (!args.has("q")) {
    if (args.has("link") || args.has("point")) usage_error("robot", "--link and --point need --q");
    // JSON keeps no infinity: an unbounded side is null.
    auto bound = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
    const JointLimits& limits = robot->joint_limits();
    Json joints = Json::array();
    for (int j = 0; j < dof; ++j) {
      joints.push_back({{"name", robot->joint_names()[static_cast<std::size_t>(j)]},
                        {"lower", bound(limits.lower[j])},
                        {"upper", bound(limits.upper[j])}});
    }
    print_json({{"plugin", spec.plugin},
                {"dof", dof},
                {"joints", joints},
                {"links", robot->link_names()}});
    return kExitOk;
  }
  const std::vector<double> values = parse_numbers("q", *args.value("q"), dof);
  const VectorX q = Eigen::Map<const VectorX>(values.data(), dof);
  const std::string link = args.value("link").value_or(robot->link_names().back());
  int index = 0;
  try {
    index = robot->link_index(link);
  } catch (const InputError& e) {
    throw e.within("--link");
  }
  Vector3 point_link = Vector3::Zero();
  if (auto text = args.value("point")) {
    const std::vector<double> p = parse_numbers("point", *text, 3);
    point_link = Vector3(p[0], p[1], p[2]);
  }
  if (!robot->set_configuration(q)) throw InputError("--q", "the robot rejected q");
  const Isometry3& X = robot->link_pose(index);
  const Vector3 p_base = X * point_link;
  Jacobian J(6, dof);
  robot->point_jacobian(index, p_base, J);
  Json rotation = Json::array();
  for (int r = 0; r < 3; ++r)
    rotation.push_back({X.linear()(r, 0), X.linear()(r, 1), X.linear()(r, 2)});
  Json jacobian = Json::array();
  for (int r = 0; r < 6; ++r) jacobian.push_back(to_json(J.row(r).transpose()));
  print_json({{"dof", dof},
              {"link", link},
              {"point", {point_link.x(), point_link.y(), point_link.z()}},
              {"position", {p_base.x(), p_base.y(), p_base.z()}},
              {"rotation", rotation},
              {"jacobian", jacobian}});
  return kExitOk;
}

const bool registered = register_command({
    "robot",
    "forward kinematics and geometric Jacobian of a robot plugin",
    "usage: vfkit robot ROBOT.json [--q Q1,Q2,... [--link NAME] [--point X,Y,Z]]\n\n"
    "ROBOT.json holds the `robot` entry of a fixture assembly ({\"plugin\": ..., \"params\":\n"
    "{...}}; relative paths resolve against its folder). Without --q, prints JSON {plugin,\n"
    "dof, joints [{name, lower, upper}] (rad or m; null: unbounded), links [names]}. With\n"
    "--q, prints JSON {dof, link, point,\n"
    "position [3], rotation [3][3], jacobian [6][dof]} for the point --point (given in the\n"
    "link's frame, default its origin) of link --link (default: the last link), in the base\n"
    "frame. The Jacobian is geometric: rows 0-2 linear velocity, rows 3-5 angular velocity.\n\n"
    "example: vfkit robot configs/robots/panda.json\n"
    "         vfkit robot configs/robots/panda.json --q 0,-0.5,0,-2,0,1.5,0.8 --link panda_link8\n",
    {"q", "link", "point"},
    {},
    &run,
});

}  // namespace
}  // namespace vfkit::cli
