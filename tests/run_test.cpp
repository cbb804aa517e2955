// The paper's findings (Section V, Figures 5-8, Table III's experiment) as assertions on the
// traces of `vfkit run`'s closed loop, plus the scenario's input checks.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "allocation_counter.h"
#include "vfkit/sim/runner.h"

namespace vfkit {
namespace {

const std::filesystem::path kConfigs = std::filesystem::path(VFKIT_SOURCE_DIR) / "configs";

const PluginRegistry& registry() {
  static const PluginRegistry r;
  return r;
}

bool has_solver(const std::string& id) {
  for (const auto& info : registry().plugins()) {
    if (info.name == id && info.kind == PluginKind::solver) return true;
  }
  return false;
}

#define SKIP_WITHOUT_SQP()                                                                   \
  if (!has_solver("sqp"))                                                                    \
  GTEST_SKIP() << "the nonlinear form needs the solver plugin 'sqp', which is not built on " \
                  "this branch (it lands on main from branch nlp)"

struct RunRecord {
  std::unique_ptr<Runner> runner;
  RunSummary summary;
  const Trace& trace() const { return runner->trace(); }
  std::vector<double> col(const std::string& name) const { return trace().values(name); }
};

RunRecord run(const std::string& config, double duration = 0.0) {
  RunRecord r;
  // As the file says: sqp without a time cap unless the file sets one (its iteration cap bounds
  // a solve), so that these tests of the fixtures' behaviour do not depend on the machine's
  // speed or load.
  const Assembly assembly = load_assembly(kConfigs / config);
  r.runner = std::make_unique<Runner>(assembly, registry(), duration);
  r.runner->run();
  r.summary = r.runner->summary();
  return r;
}

const FixtureSummary& fixture(const RunSummary& s, const std::string& name) {
  for (const FixtureSummary& f : s.fixtures) {
    if (f.name == name) return f;
  }
  throw std::runtime_error("no fixture " + name);
}

// Circumradius of the 16-gon of the port-and-path configs, relative to its inradius.
const double kPolygon16 = 1.0 / std::cos(std::numbers::pi / 16);
constexpr double kTolerance = 5e-6;  // the traverse scenarios' tolerance (m)
constexpr double kEnd = 0.0075;      // the curve runs from x = -7.5 mm to +7.5 mm

// ---------------------------------------------------------------------------------------------
// Scenario input

Assembly with_scenario(const Json& scenario, const std::filesystem::path& dir) {
  Json doc = read_json_file(kConfigs / "examples" / "stay_on_point.json");
  doc["scenario"] = scenario;
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "bad.json") << doc.dump(1);
  return load_assembly(dir / "bad.json");
}

std::string scenario_error(
    const Json& scenario,
    const std::filesystem::path& dir = std::filesystem::temp_directory_path() / "vfkit_run_test") {
  const Assembly a = with_scenario(scenario, dir);
  try {
    Runner runner(a, registry());
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Scenario, IsASectionOfTheFileThatThisLibraryRegistersAndChecks) {
  // This program links vfkit::sim, so the core keeps the entry, unread...
  const Assembly a = with_scenario(
      {{"duration", 2.0}, {"force", {{"profile", "constant"}, {"wrench", {1, 0, 0, 0, 0, 0}}}}},
      std::filesystem::temp_directory_path() / "vfkit_run_test");
  ASSERT_EQ(a.sections.count(kScenarioKey), 1u);
  EXPECT_EQ(scenario_section(a).at("duration"), 2.0);
  EXPECT_EQ(parse_scenario(a).duration, 2.0);
  // ...and the runner checks it.
  EXPECT_EQ(scenario_error(5), "bad.json: scenario: expected an object of parameters, got 5");
}

TEST(Scenario, UnknownProfileIsAPathQualifiedError) {
  EXPECT_EQ(scenario_error({{"duration", 1.0}, {"force", {{"profile", "sine"}}}}),
            "bad.json: scenario.force.profile: expected one of: constant, ramp, piecewise, "
            "samples; got \"sine\"");
}

TEST(Scenario, NegativeDurationIsAPathQualifiedError) {
  EXPECT_EQ(
      scenario_error(
          {{"duration", -1},
           {"force", {{"profile", "constant"}, {"wrench", Json::array({0, 0, 0, 0, 0, 0})}}}}),
      "bad.json: scenario.duration: expected a positive number, got -1");
}

TEST(Scenario, UnparsableSampleFileNamesTheLine) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "vfkit_run_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "bad.csv") << "time,fx,fy,fz\n0,1,2,3\n0.5,1,x,3\n";
  EXPECT_EQ(scenario_error(
                {{"duration", 1.0}, {"force", {{"profile", "samples"}, {"file", "bad.csv"}}}}, dir),
            "bad.json: scenario.force.file: bad.csv line 3: expected 4 numbers (time, Fx, Fy, "
            "Fz) or 7 (time, Fx, Fy, Fz, Tx, Ty, Tz), got '0.5,1,x,3'");
  std::ofstream(dir / "decreasing.csv") << "0,1,0,0\n0.5,1,0,0\n0.5,2,0,0\n";
  EXPECT_EQ(scenario_error({{"duration", 1.0},
                            {"force", {{"profile", "samples"}, {"file", "decreasing.csv"}}}},
                           dir),
            "bad.json: scenario.force.file: decreasing.csv line 3: times must increase strictly, "
            "got 0.5 after 0.500000");
}

// A device would be read forever into one line (memory exhausted): refused before reading.
TEST(Scenario, SampleFileThatIsNotARegularFileIsRefused) {
  EXPECT_EQ(scenario_error(
                {{"duration", 1.0}, {"force", {{"profile", "samples"}, {"file", "/dev/zero"}}}}),
            "bad.json: scenario.force.file: '/dev/zero' is not a regular file");
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "vfkit_run_test";
  std::filesystem::create_directories(dir / "a_directory.csv");
  EXPECT_EQ(scenario_error({{"duration", 1.0},
                            {"force", {{"profile", "samples"}, {"file", "a_directory.csv"}}}},
                           dir),
            "bad.json: scenario.force.file: '" + (dir / "a_directory.csv").string() +
                "' is not a regular file");
}

TEST(Scenario, KeysOfAnotherProfileAreRejected) {
  EXPECT_EQ(scenario_error({{"duration", 1.0},
                            {"force",
                             {{"profile", "constant"},
                              {"wrench", Json::array({0, 0, 0, 0, 0, 0})},
                              {"to", Json::array({0, 0, 0, 0, 0, 0})}}}}),
            "bad.json: scenario.force.to: not used by profile 'constant'");
  EXPECT_EQ(
      scenario_error(
          {{"force", {{"profile", "constant"}, {"wrench", Json::array({0, 0, 0, 0, 0, 0})}}}}),
      "bad.json: scenario.duration: required key is missing (or give --duration)");
}

TEST(ForceProfile, RampPiecewiseAndSamplesInterpolateLinearlyAndHoldOutside) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "vfkit_run_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "good.csv") << "# a comment\ntime,Fx,Fy,Fz,Tx,Ty,Tz\n0.2,0,0,0,0,0,0\n"
                                     "0.6,4,-2,0,0,0,1\n";
  const Scenario ramp = parse_scenario(with_scenario({{"duration", 1.0},
                                                      {"force",
                                                       {{"profile", "ramp"},
                                                        {"to", Json::array({2, 0, 0, 0, 0, 0})},
                                                        {"start", 0.5},
                                                        {"end", 1.5}}}},
                                                     dir));
  EXPECT_DOUBLE_EQ(ramp.force.at(0.2)[0], 0.0);
  EXPECT_DOUBLE_EQ(ramp.force.at(1.0)[0], 1.0);
  EXPECT_DOUBLE_EQ(ramp.force.at(3.0)[0], 2.0);
  const Scenario samples = parse_scenario(with_scenario(
      {{"duration", 1.0}, {"force", {{"profile", "samples"}, {"file", "good.csv"}}}}, dir));
  ASSERT_EQ(samples.force.knots().size(), 2u);
  EXPECT_DOUBLE_EQ(samples.force.at(0.5)[0], 3.0);
  EXPECT_DOUBLE_EQ(samples.force.at(0.5)[1], -1.5);
  EXPECT_DOUBLE_EQ(samples.force.at(0.5)[5], 0.75);
  EXPECT_DOUBLE_EQ(samples.force.at(0.0)[0], 0.0);
  EXPECT_DOUBLE_EQ(samples.force.at(9.0)[1], -2.0);
}

// ---------------------------------------------------------------------------------------------
// Table III's experiment and Figure 8: traversing the path

void expect_traverses(const RunRecord& r) {
  const auto x = r.col("tip_x");
  EXPECT_LT(std::abs(x.front() + kEnd), 1e-6) << "starts at the first end";
  EXPECT_GT(x.back(), kEnd - 0.0006) << "reaches the other end";
  EXPECT_EQ(r.summary.failures, 0);
  EXPECT_EQ(r.summary.hard_violations, 0) << "worst " << r.summary.worst_violation;
  const FixtureSummary& port = fixture(r.summary, "port");
  EXPECT_LE(port.max_error, port.enforced + kTolerance) << "the port is respected throughout";
}

TEST(PortAndPath, SoftLinearCarriesTheTipFromOneEndToTheOtherThroughThePort) {
  const RunRecord r = run("port_and_path_soft_linear.json");
  expect_traverses(r);
  // Soft: the tip uses its safety region (the slack is nearly free at w_s = 1e-3).
  EXPECT_GT(fixture(r.summary, "path").max_error, 0.9 * fixture(r.summary, "path").limit);
}

TEST(PortAndPath, HardLinearCarriesTheTipAlongThePathWithinThePreferredRegion) {
  const RunRecord r = run("port_and_path_hard_linear.json");
  expect_traverses(r);
  const FixtureSummary& path = fixture(r.summary, "path");
  // Hard (w_s = 1e3): the tip stays at the preferred region's edge, up to the linearisation
  // error of the cycles where the joint-step bound is active (docs/experiments.md).
  EXPECT_LT(path.max_error, 0.15 * path.limit);
}

TEST(PortAndPath, NonlinearFormsStayWithinTheExactRegion) {
  SKIP_WITHOUT_SQP();
  for (const char* config :
       {"port_and_path_soft_nonlinear.json", "port_and_path_hard_nonlinear.json"}) {
    SCOPED_TRACE(config);
    const RunRecord r = run(config);
    EXPECT_EQ(r.summary.hard_violations, 0);
    for (const FixtureSummary& f : r.summary.fixtures) EXPECT_LE(f.max_error, f.limit + kTolerance);
  }
}

// Table III's experiment in the nonlinear form: every cycle succeeds (the soft form's nearly
// free slack included: sqp scales it, solvers/sqp/README.md "Nearly free slacks"), the tip
// reaches the far end and the exact regions hold on the true kinematics.
TEST(PortAndPath, NonlinearFormsTraverseFromOneEndToTheOther) {
  SKIP_WITHOUT_SQP();
  for (const char* config :
       {"port_and_path_soft_nonlinear.json", "port_and_path_hard_nonlinear.json"}) {
    SCOPED_TRACE(config);
    expect_traverses(run(config));
  }
}

// ---------------------------------------------------------------------------------------------
// Figures 6 and 7: a gradually increasing force normal to the path

TEST(NormalForce, SoftObjectiveStaysNearZeroUntilTheErrorReachesTheEdgeThenRises) {
  const RunRecord r = run("port_and_path_normal_force_soft_linear.json");
  EXPECT_EQ(r.summary.failures, 0);
  EXPECT_EQ(r.summary.hard_violations, 0);
  const auto objective = r.col("hand_objective");
  const auto error = r.col("path_error");
  const FixtureSummary& path = fixture(r.summary, "path");
  // Where the handle follows the user: the objective is round-off (< 1e-15 m^2, against
  // (1e-5 m)^2 = 1e-10 m^2 for a handle that does not move at all at 1 N).
  int in_preferred = 0, in_safety = 0;
  for (std::size_t k = 0; k + 1 < error.size(); ++k) {
    if (error[k + 1] < path.preferred) {
      ++in_preferred;
      EXPECT_LT(objective[k], 1e-15) << "row " << k;
    } else if (error[k + 1] < 0.9 * path.limit) {
      ++in_safety;
      EXPECT_LT(objective[k], 1e-15) << "row " << k << ": w_s = 1e-3 offers no resistance";
    }
  }
  EXPECT_GT(in_preferred, 100);
  EXPECT_GT(in_safety, 100);
  // The error grows with the force up to the outer bound and never past it (Figure 7).
  EXPECT_GT(error.back(), path.limit);
  EXPECT_LE(path.max_error, path.enforced + kTolerance);
  // Then the handle is held: the objective is that of a handle barely moving (Figure 6).
  const double dx = 0.01 * 2.0 * 1e-3;  // force_gain * F * period at the end of the ramp
  EXPECT_GT(objective.back(), 0.5 * dx * dx);
}

TEST(NormalForce, HardObjectiveRisesWithTheSlightestErrorBeyondThePreferredRegion) {
  const RunRecord hard = run("port_and_path_normal_force_hard_linear.json");
  const RunRecord soft = run("port_and_path_normal_force_soft_linear.json");
  EXPECT_EQ(hard.summary.failures, 0);
  EXPECT_EQ(hard.summary.hard_violations, 0);
  const auto objective = hard.col("hand_objective");
  const auto error = hard.col("path_error");
  const auto soft_objective = soft.col("hand_objective");
  const FixtureSummary& path = fixture(hard.summary, "path");
  const auto port_error = hard.col("port_error");
  // The first cycle the hard fixture resists (objective > 1e-12 m^2, 1% of a blocked handle's
  // (1e-5 m)^2 at 1 N): an error is at its preferred region's edge there, and the soft
  // assembly, at the same force, still follows the user; from then on the objective rises.
  std::size_t first = 0;
  while (first < objective.size() && !(objective[first] > 1e-12)) ++first;
  ASSERT_LT(first + 200, objective.size());
  const double worst_error = std::max(error[first + 1], port_error[first + 1]);
  EXPECT_GE(worst_error, 0.95 * path.preferred) << "row " << first;
  EXPECT_LT(soft_objective[first], 1e-15);
  EXPECT_GT(objective[first + 200], 2.0 * objective[first]);
  // The error stays at the preferred region's edge (the slack costs w_s^2 = 1e6 per m^2).
  EXPECT_LE(path.max_error, path.preferred * kPolygon16 + kTolerance);
  EXPECT_LT(path.max_error, 0.15 * path.limit);
}

TEST(NormalForce, NonlinearFormNeverLeavesTheExactRegion) {
  SKIP_WITHOUT_SQP();
  for (const char* config : {"port_and_path_normal_force_soft_nonlinear.json",
                             "port_and_path_normal_force_hard_nonlinear.json"}) {
    SCOPED_TRACE(config);
    const RunRecord r = run(config);
    EXPECT_EQ(r.summary.hard_violations, 0);
    for (const FixtureSummary& f : r.summary.fixtures) EXPECT_LE(f.max_error, f.limit + kTolerance);
  }
}

// Figures 6 and 7 in the nonlinear form (docs/experiments.md): soft, the handle follows the
// user until the errors reach their exact limits, where they stop (no circumscription
// overshoot); hard (w_s = 1e3 on a slack in metres, as in the linear form), the objective
// rises once the error reaches the preferred radius, and the error stays there.
TEST(NormalForce, NonlinearFormsReproduceFiguresSixAndSeven) {
  SKIP_WITHOUT_SQP();
  const RunRecord soft = run("port_and_path_normal_force_soft_nonlinear.json");
  EXPECT_EQ(soft.summary.failures, 0);
  const auto objective = soft.col("hand_objective");
  const auto error = soft.col("path_error");
  const FixtureSummary& path = fixture(soft.summary, "path");
  int following = 0;
  for (std::size_t k = 0; k + 1 < error.size(); ++k) {
    if (error[k + 1] < 0.9 * path.limit) {
      ++following;
      EXPECT_LT(objective[k], 1e-15) << "row " << k;
    }
  }
  EXPECT_GT(following, 1000);
  EXPECT_GT(error.back(), path.limit - 1e-6) << "the error reaches the limit";
  EXPECT_LE(path.max_error, path.limit + 1e-6) << "and stops exactly there";
  const double dx = 0.01 * 2.0 * 1e-3;  // force_gain * F * period at the end of the ramp
  EXPECT_GT(objective.back(), 0.5 * dx * dx);

  const RunRecord hard = run("port_and_path_normal_force_hard_nonlinear.json");
  EXPECT_EQ(hard.summary.failures, 0);
  const auto hard_objective = hard.col("hand_objective");
  const auto hard_error = hard.col("path_error");
  const FixtureSummary& hard_path = fixture(hard.summary, "path");
  std::size_t first = 0;
  while (first < hard_objective.size() && !(hard_objective[first] > 1e-12)) ++first;
  ASSERT_LT(first + 200, hard_objective.size());
  EXPECT_GE(std::max(hard_error[first + 1], hard.col("port_error")[first + 1]),
            0.95 * hard_path.preferred);
  EXPECT_GT(hard_objective[first + 200], 2.0 * hard_objective[first]);
  EXPECT_LT(hard_path.max_error, 1.02 * hard_path.preferred) << "held at the preferred radius";
}

// Figures 6 and 7 with bands of 5000 N/m: one stiffness means one resistance in both forms (the
// linear form's radial band slack, the nonlinear form's tangent parabola). Along the whole ramp
// the path and port errors of the two forms agree to 2 % of the band (measured: 1.6 % as the port
// error leaves its preferred radius, 0.7 % in the second half of the ramp), and past the
// preferred radius they grow with the push, inside the limits.
TEST(NormalForce, AStiffnessIsTheSameSpringInBothForms) {
  SKIP_WITHOUT_SQP();
  const RunRecord linear = run("port_and_path_normal_force_stiffness_linear.json");
  const RunRecord nonlinear = run("port_and_path_normal_force_stiffness_nonlinear.json");
  EXPECT_EQ(linear.summary.failures, 0);
  EXPECT_EQ(nonlinear.summary.failures, 0);
  for (const char* name : {"path", "port"}) {
    SCOPED_TRACE(name);
    const FixtureSummary& f = fixture(linear.summary, name);
    const auto a = linear.col(std::string(name) + "_error");
    const auto b = nonlinear.col(std::string(name) + "_error");
    ASSERT_EQ(a.size(), b.size());
    double worst = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, std::abs(a[k] - b[k]));
    EXPECT_LT(worst, 0.02 * (f.limit - f.preferred));
    EXPECT_GT(f.max_error, f.preferred + 0.5 * (f.limit - f.preferred)) << "the band is used";
    EXPECT_LE(f.max_error, f.limit + 1e-6);
  }
}

// ---------------------------------------------------------------------------------------------
// Figure 5: linear approximation against the nonlinear constraint

TEST(PlanarJoint3, LinearFormLeavesTheBallByAtMostTheCircumscriptionError) {
  const RunRecord r = run("planar_6link_point_linear.json");
  EXPECT_EQ(r.summary.failures, 0);
  EXPECT_EQ(r.summary.hard_violations, 0);
  const FixtureSummary& f = fixture(r.summary, "joint3_on_point");
  // A cube of 6 faces about the 5 mm ball; in the arm's plane its section is a square whose
  // corner is r sqrt(2) from the centre. The arm is dragged into that corner.
  EXPECT_GT(f.max_error, 1.3 * f.limit);
  EXPECT_LE(f.max_error, f.limit * std::sqrt(2.0) + kTolerance);
  EXPECT_LE(f.max_error, f.enforced + kTolerance);
}

TEST(PlanarJoint3, LinearFormMovesJointThreeFurtherThanTheNonlinearOne) {
  SKIP_WITHOUT_SQP();
  const RunRecord lin = run("planar_6link_point_linear.json");
  const RunRecord non = run("planar_6link_point_nonlinear.json");
  const FixtureSummary& linear = fixture(lin.summary, "joint3_on_point");
  const FixtureSummary& nonlinear = fixture(non.summary, "joint3_on_point");
  EXPECT_LE(nonlinear.max_error, nonlinear.limit + kTolerance);
  // Figure 5(b): the circumscribing polyhedron lets joint 3 wander past the ball the
  // nonlinear constraint keeps it in. (Summed joint travel is not the measure: on this
  // scenario the nonlinear run's total |dq| path is the longer, 53.6 against 44.6 rad.)
  EXPECT_GT(linear.max_error, 1.3 * nonlinear.max_error);
}

// ---------------------------------------------------------------------------------------------
// The runner itself

TEST(Runner, TheLoopAllocatesNothing) {
  Runner runner(load_assembly(kConfigs / "port_and_path_soft_linear.json"), registry(), 0.05);
  runner.run();  // warm up (first-cycle global searches)
  vfkit::testing::AllocationScope scope;
  runner.run();
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(Runner, TrueErrorMatchesTheLinearisedPredictionToSecondOrder) {
  // The error the controller predicts on the linearisation after dq and the error measured on
  // the true kinematics at the next cycle agree to O(|dq|^2): far below the robot's 10 um.
  const RunRecord r = run("port_and_path_soft_linear.json", 1.0);
  const auto predicted = r.col("path_error_linearised");
  const auto measured = r.col("path_error");
  double worst = 0.0;
  for (std::size_t k = 0; k + 1 < measured.size(); ++k)
    worst = std::max(worst, std::abs(predicted[k] - measured[k + 1]));
  EXPECT_LT(worst, 1e-6);
  EXPECT_GT(fixture(r.summary, "path").max_error, 1e-4) << "the check saw real motion";
}

TEST(Runner, CommandWritesTraceAndSummary) {
  const std::filesystem::path out = std::filesystem::temp_directory_path() / "vfkit_run_cli";
  std::filesystem::remove_all(out);
  const std::string cmd = std::string(VFKIT_EXECUTABLE) + " run " +
                          (kConfigs / "examples" / "stay_on_point.json").string() + " --out " +
                          out.string() + " --duration 0.2 --quiet";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream csv(out / "trace.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("time,q_stage_x,", 0), 0u) << header;
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 200);
  const Json summary = read_json_file(out / "summary.json");
  for (const char* key :
       {"cycles", "failures", "hard_violations", "solve_time_us", "fixtures", "files"})
    EXPECT_TRUE(summary.contains(key)) << key;
  EXPECT_EQ(summary["cycles"], 200);
  EXPECT_TRUE(summary["solve_time_us"].contains("p99"));
}

}  // namespace
}  // namespace vfkit

// ---------------------------------------------------------------------------------------------
// Every shipped fixture file (configs/ and configs/examples/, the URDF robots' included):
// it validates (its start inside every forbidden boundary) and 0.3 s of its scenario run
// without a failed cycle or a hard violation on the true kinematics.

namespace vfkit {
namespace {

TEST(ShippedConfigs, EveryOneValidatesAndRunsWithoutAFailureOrAHardViolation) {
  int checked = 0;
  namespace fs = std::filesystem;
  for (const fs::path& dir : {kConfigs, kConfigs / "examples"}) {
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.path().extension() != ".json") continue;
      SCOPED_TRACE(entry.path().string());
      const Assembly assembly = load_assembly(entry.path());
      if (scenario_section(assembly).is_null()) continue;
      Runner runner(assembly, registry(), 0.3);
      runner.controller().check_initial_configuration();
      runner.run();
      const RunSummary s = runner.summary();
      EXPECT_EQ(s.failures, 0) << s.first_failure_reason;
      EXPECT_EQ(s.hard_violations, 0);
      ++checked;
    }
  }
  EXPECT_GE(checked, 20);
}

}  // namespace
}  // namespace vfkit
