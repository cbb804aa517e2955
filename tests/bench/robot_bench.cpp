// Forward kinematics plus one point Jacobian for 7-DoF chains, through the real plugins:
// the Panda from its URDF (urdf), the Steady-Hand model (steady_hand) and the Panda from its
// modified DH table (dh_chain). One iteration = Robot::set_configuration + point_jacobian of
// a point on the tip link, what a task frame costs per cycle.
//
//   build/bin/robot_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Plugins are found on the default search path (build/lib/vfkit/plugins beside the core
// library) and in VFKIT_PLUGIN_PATH.

#include <filesystem>
#include <string>

#include <benchmark/benchmark.h>

#include "vfkit/plugin_registry.h"

namespace {

using vfkit::Json;

const vfkit::PluginRegistry& registry() {
  static const vfkit::PluginRegistry r;
  return r;
}

Json panda_dh() {
  const double h = 1.5707963267948966;
  Json rows = Json::array();
  const double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  const double alpha[7] = {0, -h, h, h, -h, h, h};
  const double d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  for (int i = 0; i < 7; ++i) rows.push_back({{"a", a[i]}, {"alpha", alpha[i]}, {"d", d[i]}});
  return {{"convention", "modified"},
          {"joints", rows},
          {"tool", {{"position", {0, 0, 0.107}}, {"rpy", {0, 0, 0}}}}};
}

void run(benchmark::State& state, const char* plugin, const Json& params, const char* tip) {
  vfkit::PluginPtr<vfkit::Robot> robot;
  try {
    robot = registry().create_robot(plugin, params, {});
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  const int link = robot->link_index(tip);
  const int n = robot->dof();
  vfkit::Jacobian J(6, n);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(n, 0.1);
  const vfkit::Vector3 p_link(0.0, 0.0, 0.05);
  double t = 0.0;
  for (auto _ : state) {
    t += 1e-3;
    q[0] = t;  // a different configuration every iteration
    robot->set_configuration(q);
    robot->point_jacobian(link, robot->link_pose(link) * p_link, J);
    benchmark::DoNotOptimize(J.data());
    benchmark::ClobberMemory();
  }
}

void BM_PandaUrdf(benchmark::State& state) {
  const std::string file =
      (std::filesystem::path(VFKIT_URDF_MODELS_DIR) / "panda.urdf").string();
  run(state, "urdf", {{"file", file}, {"base_link", "panda_link0"}, {"tip_link", "panda_link8"}},
      "panda_link8");
}
void BM_SteadyHand(benchmark::State& state) {
  run(state, "steady_hand", Json::object(), "tool_tip");
}
void BM_PandaDh(benchmark::State& state) { run(state, "dh_chain", panda_dh(), "tool"); }

BENCHMARK(BM_PandaUrdf);
BENCHMARK(BM_SteadyHand);
BENCHMARK(BM_PandaDh);

}  // namespace

BENCHMARK_MAIN();
