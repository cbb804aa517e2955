// Runs the real `vfkit` program: exit codes, stdout/stderr separation, path-qualified errors.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int exit_code;
  std::string out;
  std::string err;
};

CliRun vfkit(const std::string& args) {
  const fs::path err_file =
      fs::temp_directory_path() / ("vfkit_cli_err_" + std::to_string(::getpid()));
  const std::string command =
      std::string(VFKIT_EXECUTABLE) + " " + args + " 2>" + err_file.string();
  CliRun run{};
  FILE* pipe = popen(command.c_str(), "r");
  std::array<char, 4096> buffer{};
  std::size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) run.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err_file);
  run.err.assign(std::istreambuf_iterator<char>(in), {});
  fs::remove(err_file);
  return run;
}

TEST(Cli, HelpExplainsEveryCommandWithAnExample) {
  const CliRun overview = vfkit("--help");
  EXPECT_EQ(overview.exit_code, 0);
  for (const char* command : {"plugins", "validate", "step", "qp", "robot", "run", "plot"}) {
    EXPECT_NE(overview.out.find(command), std::string::npos) << command;
    const CliRun help = vfkit(std::string(command) + " --help");
    EXPECT_EQ(help.exit_code, 0) << command;
    EXPECT_NE(help.out.find("usage: vfkit " + std::string(command)), std::string::npos);
    EXPECT_NE(help.out.find("example:"), std::string::npos) << command;
  }
}

TEST(Cli, UnknownCommandsAndOptionsExitTwoWithOneLine) {
  CliRun r = vfkit("frobnicate");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "vfkit: unknown command 'frobnicate' (see `vfkit --help`)\n");
  r = vfkit("validate --strict x.json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "vfkit validate: unknown option --strict (see `vfkit validate --help`)\n");
  r = vfkit("--log-level loud plugins");
  EXPECT_EQ(r.exit_code, 2);
}

TEST(Cli, ValidateNamesTheFileAndPathAndExitsTwo) {
  const fs::path file = fs::temp_directory_path() / "vfkit_cli_bad.json";
  std::ofstream(file)
      << R"({"robot": {"plugin": "x"}, "frames": [], "fixtures": [], "solver": {"plugin": "qp"}})";
  const CliRun r = vfkit("validate " + file.string());
  fs::remove(file);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, file.string() + ": frames: expected at least 1 element(s), got 0\n");
}

// validate prints each fixture's enforced region: the port's limit of 1.5 mm by an inscribed
// 16-gon, faces at 1.5 cos(pi/16) = 1.47118 mm; its preferred 0.25 mm exact with the radial band
// (the demo), by the faces at 0.25 cos(pi/16) = 0.245196 mm with the paper's slack per face.
TEST(Cli, ValidatePrintsTheRegionEachFixtureEnforcesAndItsBandSlack) {
  const CliRun radial = vfkit("validate " VFKIT_SOURCE_DIR "/configs/port_and_path.json");
  EXPECT_EQ(radial.exit_code, 0) << radial.err;
  EXPECT_NE(radial.out.find("  port: linear, 16 hyperplanes inscribed, band slack radial, limit "
                            "0.0015 m enforced as [0.00147118, 0.0015], preferred 0.00025 "
                            "enforced as [0.00025, 0.00025]"),
            std::string::npos)
      << radial.out;
  const CliRun per_face =
      vfkit("validate " VFKIT_SOURCE_DIR "/configs/port_and_path_soft_linear.json");
  EXPECT_EQ(per_face.exit_code, 0) << per_face.err;
  EXPECT_NE(per_face.out.find("  port: linear, 16 hyperplanes inscribed, band slack per_face, "
                              "limit 0.0015 m enforced as [0.00147118, 0.0015], preferred "
                              "0.00025 enforced as [0.000245196, 0.00025]"),
            std::string::npos)
      << per_face.out;
}

TEST(Cli, MissingFilesAndDirectoriesAreBadInputNotCrashes) {
  CliRun r = vfkit("validate /nonexistent/fixture.json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "/nonexistent/fixture.json: no such file\n");
  r = vfkit("step /tmp");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "vfkit step: /tmp: is a directory, expected a JSON file\n");
  r = vfkit("qp solve /nonexistent.json");
  EXPECT_EQ(r.exit_code, 2);
}

TEST(CliView, ExportsOnePageAndRefusesWhatIsNotARun) {
  if (vfkit("--help").out.find("  view") == std::string::npos) {
    GTEST_SKIP() << "this vfkit was built without vfkit view";
  }
  const CliRun help = vfkit("view --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("example:"), std::string::npos);
  const std::string config = VFKIT_SOURCE_DIR "/configs/port_and_path.json";
  const fs::path page =
      fs::temp_directory_path() / ("vfkit_cli_view_" + std::to_string(::getpid()) + ".html");
  CliRun r = vfkit("view " + config + " --export " + page.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(page);
  const std::string html((std::istreambuf_iterator<char>(in)), {});
  fs::remove(page);
  EXPECT_NE(html.find("<script id=\"vfkit-scene\""), std::string::npos);
  EXPECT_EQ(html.find("src=\"app.js\""), std::string::npos);
  r = vfkit("view " + config + " /tmp");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/tmp: no trace.csv (expected the output folder of `vfkit run`)"),
            std::string::npos)
      << r.err;
  r = vfkit("view " + config + " --port 70000");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--port: expected a port in [0, 65535]"), std::string::npos) << r.err;
  r = vfkit("view /nonexistent.json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/nonexistent.json: no such file"), std::string::npos) << r.err;
}

TEST(Cli, QpSolveExitsWithTheSolvesOutcomeAndRefusesBadParams) {
  const std::string tiny = VFKIT_SOURCE_DIR "/tests/fuzz/corpus/qp_dump/tiny.json";
  CliRun r = vfkit("qp solve " + tiny);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"status\": \"optimal\""), std::string::npos) << r.out;
  // A number beyond a double is bad input, not an internal error.
  r = vfkit("qp solve " + tiny + " --params '{\"tolerance\": 1e400}'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "vfkit qp: --params: expected a JSON object, got '{\"tolerance\": 1e400}'\n");
  // A solve that does not succeed exits 1: 2 <= x <= 3 and 0 <= x <= 1 cannot both hold.
  const fs::path infeasible =
      fs::temp_directory_path() / ("vfkit_cli_infeasible_" + std::to_string(::getpid()) + ".json");
  std::ofstream(infeasible) << R"({"n":1,"m":1,"H":[[2]],"g":[0],"A":[[1]],"lbA":[2],"ubA":[3],)"
                            << R"("lb":[0],"ub":[1]})";
  r = vfkit("qp solve " + infeasible.string());
  fs::remove(infeasible);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.out.find("\"status\": \"infeasible\""), std::string::npos) << r.out;
}

TEST(Cli, PluginsJsonListsDescriptors) {
  const CliRun r = vfkit("plugins --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j["plugins"].is_array());
  for (const auto& p : j["plugins"]) {
    for (const char* key :
         {"name", "kind", "version", "abi_version", "summary", "library", "parameters"}) {
      EXPECT_TRUE(p.contains(key)) << key;
    }
  }
}

}  // namespace

namespace {

TEST(CliBench, ReplaysTheSameCyclesThroughEverySolverAndForm) {
  const std::string out = (fs::temp_directory_path() / "vfkit_bench_test.json").string();
  const CliRun r = vfkit(std::string("bench ") + VFKIT_SOURCE_DIR +
                         "/configs/port_and_path_soft_linear.json --solvers qp,lsi,sqp "
                         "--hyperplanes 4,16 --cycles 25 --json " +
                         out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(out);
  const auto rows = nlohmann::json::parse(in)["rows"];
  fs::remove(out);
  // qp, lsi, sqp for N = 4 and 16; sqp alone for the nonlinear form.
  ASSERT_EQ(rows.size(), 7u);
  for (const auto& row : rows) {
    for (const char* key :
         {"solver", "problem", "form", "hyperplanes", "median_us", "p99_us", "max_us",
          "iterations_mean", "failures", "objective_gap", "max_violation"}) {
      EXPECT_TRUE(row.contains(key)) << key;
    }
    EXPECT_EQ(row["cycles"], 25);
    EXPECT_LE(row["median_us"].get<double>(), row["p99_us"].get<double>());
    EXPECT_LE(row["p99_us"].get<double>(), row["max_us"].get<double>());
    if (row["solver"] == "qp") {
      EXPECT_EQ(row["failures"], 0);
      EXPECT_LE(row["max_violation"].get<double>(), 1e-9);
    }
  }
  EXPECT_EQ(rows.back()["form"], "nonlinear");
  EXPECT_NE(r.out.find("median_us"), std::string::npos);
}

// A folder of dumps: one row per dump and solver (the *.expect.json references beside the
// Maros-Meszaros dumps are skipped), then one pooled row per solver.
TEST(CliBench, AFolderOfDumpsGivesARowPerDumpAndAPooledRow) {
  const std::string out = (fs::temp_directory_path() / "vfkit_bench_qp_test.json").string();
  const CliRun r = vfkit(std::string("bench --qp ") + VFKIT_SOURCE_DIR +
                         "/tests/data/maros_meszaros --solvers qp --json " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(out);
  const auto rows = nlohmann::json::parse(in)["rows"];
  fs::remove(out);
  ASSERT_EQ(rows.size(), 21u);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(rows[i]["cycles"], 1);
    EXPECT_NE(rows[i]["problem"].get<std::string>().find(".json"), std::string::npos);
    EXPECT_EQ(rows[i]["problem"].get<std::string>().find(".expect.json"), std::string::npos);
    EXPECT_EQ(rows[i]["failures"], 0) << rows[i]["problem"];
  }
  EXPECT_NE(rows[0]["problem"].get<std::string>().find("CVXQP1_S.json"), std::string::npos);
  EXPECT_EQ(rows[20]["problem"], "all 20 dumps");
  EXPECT_EQ(rows[20]["cycles"], 20);
  EXPECT_EQ(rows[20]["failures"], 0);
}

TEST(CliBench, UnknownSolversAreBadInput) {
  const CliRun r = vfkit(std::string("bench ") + VFKIT_SOURCE_DIR +
                         "/configs/port_and_path_soft_linear.json --solvers qp,cplex");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--solvers: unknown solver plugin 'cplex'"), std::string::npos) << r.err;
}

}  // namespace

namespace {

// A copy of configs/examples/stay_on_point.json with `scenario` replaced, in a folder of its own.
fs::path with_scenario(const std::string& name, const nlohmann::json& scenario) {
  std::ifstream in(std::string(VFKIT_SOURCE_DIR) + "/configs/examples/stay_on_point.json");
  nlohmann::json doc = nlohmann::json::parse(in);
  if (scenario.is_null()) {
    doc.erase("scenario");
  } else {
    doc["scenario"] = scenario;
  }
  const fs::path dir = fs::temp_directory_path() / "vfkit_cli_scenario";
  fs::create_directories(dir);
  const fs::path file = dir / (name + ".json");
  std::ofstream(file) << doc.dump(1);
  return file;
}

TEST(CliValidate, ChecksTheScenarioWithTheMessagesOfRun) {
  const nlohmann::json force = {{"profile", "constant"}, {"wrench", {1, 0, 0, 0, 0, 0}}};
  struct Case {
    const char* name;
    nlohmann::json scenario;
    const char* path;  // the JSON path the message must name
  };
  const std::vector<Case> cases = {
      {"duration_type", {{"duration", "long"}, {"force", force}}, "scenario.duration: "},
      {"unknown_key",
       {{"duration", 1.0}, {"durations", 1.0}, {"force", force}},
       "scenario.durations: "},
      {"force_type", {{"duration", 1.0}, {"force", 3}}, "scenario.force: "},
      {"profile_key",
       {{"duration", 1.0}, {"force", {{"profile", "constant"}, {"to", {1}}}}},
       "scenario.force.to: "},
      {"knot_type",
       {{"duration", 1.0},
        {"force", {{"profile", "piecewise"}, {"points", {{{"time", "0"}, {"wrench", {0}}}}}}}},
       "scenario.force.points[0].time: "},
      {"not_an_object", "fast", "scenario: "},
      // Beyond the trace's capacity: a check of the Runner, not of the scenario's schema.
      {"too_long", {{"duration", 1e9}, {"force", force}}, "scenario.duration: expected at most"},
  };
  for (const Case& c : cases) {
    const fs::path file = with_scenario(c.name, c.scenario);
    const CliRun validate = vfkit("validate " + file.string());
    EXPECT_EQ(validate.exit_code, 2) << c.name << ": " << validate.out;
    EXPECT_EQ(validate.out, "") << c.name;
    EXPECT_NE(validate.err.find(file.filename().string() + ": " + c.path), std::string::npos)
        << c.name << ": " << validate.err;
    // `vfkit run` refuses the file with the same line, behind its own prefix.
    const CliRun run =
        vfkit("run " + file.string() + " --quiet --out " + (file.parent_path() / c.name).string());
    EXPECT_EQ(run.exit_code, 2) << c.name;
    EXPECT_EQ(run.err, "vfkit run: " + validate.err) << c.name;
  }
  const fs::path good = with_scenario("good", {{"duration", 0.5}, {"force", force}});
  const CliRun ok = vfkit("validate " + good.string());
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("scenario constant over 0.5 s, 500 cycles"), std::string::npos) << ok.out;
  // A file without a scenario is valid (for `vfkit step`), and says so.
  const CliRun none = vfkit("validate " + with_scenario("none", nullptr).string());
  EXPECT_EQ(none.exit_code, 0) << none.err;
  EXPECT_NE(none.out.find("no scenario"), std::string::npos) << none.out;
  // ... but `vfkit bench` needs one, and says it is bench that needs it.
  const CliRun bench = vfkit("bench " + with_scenario("none", nullptr).string() + " --solvers qp");
  EXPECT_EQ(bench.exit_code, 2);
  EXPECT_NE(bench.err.find("none.json: scenario: required key is missing: `vfkit bench`"),
            std::string::npos)
      << bench.err;
  EXPECT_EQ(bench.err.find("vfkit run"), std::string::npos) << bench.err;
  fs::remove_all(fs::temp_directory_path() / "vfkit_cli_scenario");
}

TEST(CliRobot, ListsJointsLimitsAndLinksWithoutAConfiguration) {
  const CliRun r =
      vfkit(std::string("robot ") + VFKIT_SOURCE_DIR + "/configs/robots/planar_6link.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["dof"], 6);
  ASSERT_EQ(j["joints"].size(), 6u);
  for (const auto& joint : j["joints"]) {
    EXPECT_TRUE(joint["name"].is_string());
    EXPECT_TRUE(joint.contains("lower") && joint.contains("upper")) << joint;
    if (joint["lower"].is_number() && joint["upper"].is_number()) {
      EXPECT_LT(joint["lower"].get<double>(), joint["upper"].get<double>()) << joint;
    }
  }
  EXPECT_FALSE(j["links"].empty());
  const CliRun bad = vfkit(std::string("robot ") + VFKIT_SOURCE_DIR +
                           "/configs/robots/planar_6link.json --link tip");
  EXPECT_EQ(bad.exit_code, 2);
}

TEST(CliNew, RefusesTheNameOfAnExistingPlugin) {
  const fs::path dir = fs::temp_directory_path() / "vfkit_cli_new_port";
  fs::remove_all(dir);
  const CliRun r = vfkit("new primitive port " + dir.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("NAME: 'port' is already the name of a primitive plugin"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir));
  // Across kinds too: plugins of every kind share one name space on the command line.
  const CliRun solver = vfkit("new robot qp " + dir.string());
  EXPECT_EQ(solver.exit_code, 2);
  EXPECT_NE(solver.err.find("'qp' is already the name of a solver plugin"), std::string::npos)
      << solver.err;
}

TEST(CliLog, DebugNamesTheLibraryOfEveryPluginTheAssemblyUses) {
  const std::string file = std::string(VFKIT_SOURCE_DIR) + "/configs/examples/port.json";
  const CliRun quiet = vfkit("validate " + file);
  EXPECT_EQ(quiet.err, "");
  const CliRun debug = vfkit("--log-level debug validate " + file);
  ASSERT_EQ(debug.exit_code, 0) << debug.err;
  for (const char* plugin :
       {"vfkit_robot_steady_hand.so", "vfkit_primitive_port.so", "vfkit_primitive_follow_input.so",
        "vfkit_solver_qp.so", "plugin search path"}) {
    EXPECT_NE(debug.err.find(plugin), std::string::npos) << plugin << "\n" << debug.err;
  }
}

}  // namespace
