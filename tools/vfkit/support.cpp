// Helpers shared by several commands: the Python scripts the program starts, and the debug log
// of the plugins an assembly uses.

#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>

#include <spdlog/spdlog.h>

#include <vfkit/assembly.h>
#include <vfkit/plugin_registry.h>

#include "cli.h"

extern char** environ;

namespace vfkit::cli {

std::filesystem::path script_path(const std::string& script) {
  // <prefix>/bin/vfkit -> <prefix>/share/vfkit/<script>; the build tree has the same layout
  // (tools/CMakeLists.txt copies the scripts there).
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return exe.parent_path().parent_path() / "share" / "vfkit" / script;
}

int run_python_script(const std::string& script, const std::vector<std::string>& args) {
  const std::filesystem::path file = script_path(script);
  const std::string python = VFKIT_PYTHON;
  std::error_code ec;
  if (!std::filesystem::exists(python, ec)) {
    std::cerr << "vfkit: " << python
              << " not found: the figures need Debian's python3 with python3-matplotlib "
                 "(tools/install_deps.sh)\n";
    return kExitFailure;
  }
  if (!std::filesystem::is_regular_file(file, ec)) {
    std::cerr << "vfkit: the plotting script " << file.string()
              << " is missing (it is installed beside the program, in share/vfkit)\n";
    return kExitFailure;
  }
  std::vector<std::string> words{python, file.string()};
  words.insert(words.end(), args.begin(), args.end());
  std::string shown;
  for (const std::string& w : words) {
    if (!shown.empty()) shown += ' ';
    shown += w;
  }
  spdlog::debug("running {}", shown);
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  std::cout.flush();
  pid_t pid = 0;
  // No shell: the arguments reach the script as they are, whatever characters a path holds.
  const int error = posix_spawn(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ);
  if (error != 0) {
    std::cerr << "vfkit: cannot start " << python << ": " << std::strerror(error) << '\n';
    return kExitFailure;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      std::cerr << "vfkit: waiting for " << python << ": " << std::strerror(errno) << '\n';
      return kExitFailure;
    }
  }
  if (!WIFEXITED(status)) {
    std::cerr << "vfkit: " << shown << " was killed by signal " << WTERMSIG(status) << '\n';
    return kExitFailure;
  }
  return WEXITSTATUS(status);
}

void log_plugins(const PluginRegistry& registry, const Assembly& assembly) {
  if (!spdlog::should_log(spdlog::level::debug)) return;
  std::string path;
  for (const auto& p : registry.search_path()) {
    if (!path.empty()) path += ':';
    path += p.string();
  }
  spdlog::debug("{}: plugin search path {}", assembly.file.string(), path);
  auto show = [&](PluginKind kind, const std::string& name, const std::string& role) {
    try {
      const PluginInfo& info = registry.find(kind, name);
      spdlog::debug("{} {} ({} {}) from {}", role, name, to_string(kind), info.version,
                    info.library.string());
    } catch (const std::exception& e) {
      spdlog::debug("{} {} {}: {}", role, to_string(kind), name, e.what());
    }
  };
  show(PluginKind::robot, assembly.robot.plugin, "robot:");
  for (const FixtureSpec& f : assembly.fixtures) {
    show(PluginKind::primitive, f.primitive,
         fmt::format("fixture {} on frame {}:", f.name, f.frame));
  }
  show(PluginKind::solver, assembly.solver.plugin, "solver:");
  spdlog::debug("period {} s, regularization {}, {} frames, {} fixtures, input frame '{}'",
                assembly.period, assembly.regularization, assembly.frames.size(),
                assembly.fixtures.size(),
                assembly.input.frame.empty() ? std::string("<base>") : assembly.input.frame);
}

}  // namespace vfkit::cli
