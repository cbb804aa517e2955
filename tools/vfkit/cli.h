#pragma once
// The `vfkit` command line: each command lives in its own file and registers itself here.

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <vfkit/params.h>
#include <vfkit/types.h>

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

}  // namespace vfkit::cli
