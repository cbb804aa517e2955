// Runs the real `vfkit` program: exit codes, stdout/stderr separation, path-qualified errors.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>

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
  for (const char* command : {"plugins", "validate", "step", "qp", "robot"}) {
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
