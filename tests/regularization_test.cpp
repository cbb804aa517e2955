// `regularization: 0`: without the damping term H is singular wherever the fixtures' objective
// does not reach every joint (a redundant arm, an idle joint): a convex QP with a semidefinite
// H, which qp and lsi must solve on every cycle of every shipped linear-form config and of a
// redundant URDF arm (the Panda: 7 joints, a 3-row objective).

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "vfkit/sim/runner.h"

namespace vfkit {
namespace {

const std::filesystem::path kConfigs = std::filesystem::path(VFKIT_SOURCE_DIR) / "configs";
constexpr int kCycles = 300;

const PluginRegistry& registry() {
  static const PluginRegistry r;
  return r;
}

RunSummary run_unregularised(Assembly assembly, const std::string& solver) {
  assembly.solver.plugin = solver;
  assembly.solver.params = Json::object();
  assembly.regularization = 0.0;
  Runner runner(assembly, registry(), kCycles * assembly.period);
  runner.run();
  return runner.summary();
}

// The shipped configs whose constraints are all in the linear form (the nonlinear ones have a
// linear twin, and qp and lsi take the linear form only).
std::vector<std::filesystem::path> linear_configs() {
  std::vector<std::filesystem::path> files;
  for (const auto& dir : {kConfigs, kConfigs / "examples"}) {
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      if (entry.path().extension() != ".json") continue;
      const Json doc = read_json_file(entry.path());
      bool linear = true;
      for (const Json& f : doc.at("fixtures")) {
        if (f.contains("constraint") && f["constraint"].value("form", "linear") != "linear")
          linear = false;
      }
      if (linear) files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(RegularizationZero, EveryShippedLinearConfigRunsEveryCycleWithQpAndLsi) {
  const std::vector<std::filesystem::path> files = linear_configs();
  EXPECT_GE(files.size(), 14u);
  for (const auto& file : files) {
    for (const char* solver : {"qp", "lsi"}) {
      SCOPED_TRACE(file.filename().string() + ", " + solver);
      const RunSummary s = run_unregularised(load_assembly(file), solver);
      EXPECT_EQ(s.cycles, kCycles);
      EXPECT_EQ(s.failures, 0) << s.to_json().dump();
      EXPECT_EQ(s.hard_violations, 0);
      EXPECT_EQ(s.joint_limit_violations, 0);
    }
  }
}

// The Panda from its URDF at the "ready" pose: the tool tip follows the user's force (3 rows,
// no rotation; the force is given in the tool frame, whose z axis points down) onto a hard
// plane 5 mm below it (tip at z = 0.4869 m), reached after about 250 cycles. 4 of the 7 joint
// directions have no curvature at all.
Json panda_document() {
  const std::string urdf = (std::filesystem::path(VFKIT_URDF_MODELS_DIR) / "panda.urdf").string();
  return Json{
      {"name", "panda, unregularised"},
      {"robot",
       {{"plugin", "urdf"},
        {"params", {{"file", urdf}, {"base_link", "panda_link0"}, {"tip_link", "panda_hand_tcp"}}},
        {"q0", {0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398}}}},
      {"frames", {{{"name", "tip"}, {"link", "panda_hand_tcp"}}}},
      {"fixtures",
       {{{"name", "floor"},
         {"primitive", "stay_above_plane"},
         {"frame", "tip"},
         {"weight", 0.0},
         {"params", {{"point", {0.0, 0.0, 0.4819}}, {"normal", {0.0, 0.0, 1.0}}}},
         {"constraint", {{"form", "linear"}, {"limit", 0.0}}}},
        {{"name", "hand"},
         {"primitive", "follow_input"},
         {"frame", "tip"},
         {"weight", 1.0},
         {"params", {{"rotation", false}}}}}},
      {"solver", {{"plugin", "qp"}}},
      {"input", {{"frame", "tip"}, {"force_gain", 0.01}}},
      {"bounds", {{"max_joint_step", {0.002}}}},
      {"scenario",
       {{"duration", 1.0},
        {"force", {{"profile", "constant"}, {"wrench", {1.0, 0.5, 2.0, 0.0, 0.0, 0.0}}}}}},
  };
}

TEST(RegularizationZero, RedundantPandaRunsEveryCycleWithQpAndLsi) {
  const Assembly assembly = parse_assembly(panda_document(), ".", "panda.json");
  for (const char* solver : {"qp", "lsi"}) {
    SCOPED_TRACE(solver);
    const RunSummary s = run_unregularised(assembly, solver);
    EXPECT_EQ(s.cycles, kCycles);
    EXPECT_EQ(s.failures, 0) << s.to_json().dump();
    EXPECT_EQ(s.hard_violations, 0);
    EXPECT_EQ(s.joint_limit_violations, 0);
    // The push reached the plane: the hard row was active, not only the 3-row objective.
    ASSERT_EQ(s.fixtures.size(), 1u);
    EXPECT_GT(s.fixtures[0].max_error, -1e-4) << s.to_json().dump();
  }
}

}  // namespace
}  // namespace vfkit
