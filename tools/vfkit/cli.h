#pragma once
// The `vfkit` command line: each command lives in its own file and registers itself here.

#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <vfkit/sdk/params.h>
#include <vfkit/sdk/types.h>

namespace vfkit {
struct Assembly;
class PluginRegistry;
}  // namespace vfkit

namespace vfkit::cli {

/// Exit codes: 0 success, 1 the command ran but the result is a failure (a cycle that did
/// not succeed), 2 bad input (a file, an option, a value).
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;

/// The parsed arguments of one command.
struct Args {
  std::vector<std::string> positional;
  std::map<std::string, std::string> values;  // --name value
  std::set<std::string> flags;                // --name
  bool has(const std::string& name) const { return values.count(name) || flags.count(name); }
  std::optional<std::string> value(const std::string& name) const;
};

struct Command {
  const char* name;
  const char* summary;                     // one line for `vfkit --help`
  const char* help;                        // usage, options and an example, for `vfkit NAME --help`
  std::vector<std::string> value_options;  // options that take a value (without "--")
  std::vector<std::string> flag_options;   // options without a value
  int (*run)(const Args& args);
};

/// Adds a command; called from a static initialiser in each command's file.
bool register_command(const Command& command);
const std::vector<Command>& commands();

/// A usage error (unknown option, missing argument): message, exit 2.
[[noreturn]] void usage_error(const std::string& command, const std::string& message);

/// "0.1,0.2,-3" -> numbers; `expected` (if >= 0) is the required count. Throws InputError
/// naming the option.
std::vector<double> parse_numbers(const std::string& option, const std::string& text,
                                  int expected = -1);

/// Prints JSON to stdout (pretty, one document).
void print_json(const Json& j);

Json to_json(const VectorX& v);

/// Where `script` (a file of tools/) is beside the program: <prefix>/share/vfkit/<script>.
std::filesystem::path script_path(const std::string& script);

/// Runs `script` (script_path) with Debian's Python 3 (VFKIT_PYTHON, /usr/bin/python3 unless
/// configured otherwise: the interpreter whose python3-matplotlib tools/install_deps.sh
/// installs) and `args`, without a shell. Returns the script's exit status, or kExitFailure
/// with a message on stderr when the interpreter or the script is missing.
int run_python_script(const std::string& script, const std::vector<std::string>& args);

/// `vfkit plot`: the figures of run folder `run_dir` into `out` (plot_run.py). Returns the exit
/// status: kExitOk, kExitBadInput (not a run folder) or kExitFailure.
int plot_run(const std::filesystem::path& run_dir, const std::filesystem::path& out);

/// At debug log level: the plugin search path and the library of every plugin `assembly`
/// uses, and its main settings.
void log_plugins(const PluginRegistry& registry, const Assembly& assembly);

}  // namespace vfkit::cli
