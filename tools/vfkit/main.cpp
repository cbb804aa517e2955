// vfkit: compose virtual fixtures from JSON, load plugins, run and benchmark the controller.

#include <cstdio>
#include <cstring>
#include <iostream>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <vfkit/sdk/errors.h>

#include "cli.h"

namespace vfkit::cli {

std::optional<std::string> Args::value(const std::string& name) const {
  auto it = values.find(name);
  if (it == values.end()) return std::nullopt;
  return it->second;
}

namespace {
std::vector<Command>& command_list() {
  static std::vector<Command> list;
  return list;
}
}  // namespace

bool register_command(const Command& command) {
  command_list().push_back(command);
  return true;
}

const std::vector<Command>& commands() { return command_list(); }

void usage_error(const std::string& command, const std::string& message) {
  std::cerr << "vfkit " << command << ": " << message << " (see `vfkit " << command
            << " --help`)\n";
  std::exit(kExitBadInput);
}

std::vector<double> parse_numbers(const std::string& option, const std::string& text,
                                  int expected) {
  std::vector<double> values;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    const std::string item = text.substr(start, end - start);
    char* stop = nullptr;
    const double v = std::strtod(item.c_str(), &stop);
    if (item.empty() || stop != item.c_str() + item.size() || !std::isfinite(v)) {
      throw InputError("--" + option, "expected comma-separated numbers, got '" + text + "'");
    }
    values.push_back(v);
    start = end + 1;
  }
  if (expected >= 0 && static_cast<int>(values.size()) != expected) {
    throw InputError("--" + option, "expected " + std::to_string(expected) + " numbers, got " +
                                        std::to_string(values.size()));
  }
  return values;
}

void print_json(const Json& j) { std::cout << j.dump(2) << '\n'; }

Json to_json(const VectorX& v) {
  Json j = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(v[i]);
  return j;
}

namespace {

void print_overview() {
  std::cout << "vfkit " VFKIT_VERSION
               " - virtual fixtures for surgical assistant robots\n\n"
               "usage: vfkit [--log-level LEVEL] COMMAND [ARGS...]\n\ncommands:\n";
  for (const Command& c : commands()) {
    std::printf("  %-10s %s\n", c.name, c.summary);
  }
  std::cout << "\n`vfkit COMMAND --help` explains a command, with an example.\n"
               "--log-level trace|debug|info|warn|error|off (default warn) on every command.\n"
               "Plugins are searched in <prefix>/lib/vfkit/plugins, then VFKIT_PLUGIN_PATH.\n";
}

Args parse(const Command& command, int argc, char** argv, int first) {
  Args args;
  for (int i = first; i < argc; ++i) {
    std::string token = argv[i];
    if (token.rfind("--", 0) != 0 || token == "--") {
      args.positional.push_back(token);
      continue;
    }
    std::string name = token.substr(2), value;
    bool inline_value = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      inline_value = true;
    }
    const auto& v = command.value_options;
    const auto& f = command.flag_options;
    if (std::find(v.begin(), v.end(), name) != v.end()) {
      if (!inline_value) {
        if (i + 1 >= argc) usage_error(command.name, "option --" + name + " needs a value");
        value = argv[++i];
      }
      args.values[name] = value;
    } else if (std::find(f.begin(), f.end(), name) != f.end() && !inline_value) {
      args.flags.insert(name);
    } else {
      usage_error(command.name, "unknown option --" + name);
    }
  }
  return args;
}

bool set_log_level(const std::string& level) {
  const auto parsed = spdlog::level::from_str(level);
  if (parsed == spdlog::level::off && level != "off") return false;
  spdlog::set_level(parsed);
  return true;
}

}  // namespace
}  // namespace vfkit::cli

int main(int argc, char** argv) {
  using namespace vfkit::cli;
  auto logger = spdlog::stderr_color_mt("vfkit");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::warn);
  spdlog::set_pattern("vfkit: %l: %v");

  int i = 1;
  // --log-level may come before or after the command.
  std::vector<char*> rest{argv[0]};
  std::string level;
  for (int k = 1; k < argc; ++k) {
    if (std::strcmp(argv[k], "--log-level") == 0 && k + 1 < argc) {
      level = argv[++k];
    } else if (std::strncmp(argv[k], "--log-level=", 12) == 0) {
      level = argv[k] + 12;
    } else {
      rest.push_back(argv[k]);
    }
  }
  if (!level.empty() && !set_log_level(level)) {
    std::cerr << "vfkit: --log-level: expected trace, debug, info, warn, error or off, got '"
              << level << "'\n";
    return kExitBadInput;
  }
  argc = static_cast<int>(rest.size());
  argv = rest.data();
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0 ||
      std::strcmp(argv[1], "help") == 0) {
    print_overview();
    return argc < 2 ? kExitBadInput : kExitOk;
  }
  if (std::strcmp(argv[1], "--version") == 0) {
    std::cout << "vfkit " VFKIT_VERSION "\n";
    return kExitOk;
  }
  const Command* command = nullptr;
  for (const Command& c : commands()) {
    if (c.name == std::string(argv[1])) command = &c;
  }
  if (command == nullptr) {
    std::cerr << "vfkit: unknown command '" << argv[1] << "' (see `vfkit --help`)\n";
    return kExitBadInput;
  }
  for (int k = 2; k < argc; ++k) {
    if (std::strcmp(argv[k], "--help") == 0 || std::strcmp(argv[k], "-h") == 0) {
      std::cout << command->help;
      return kExitOk;
    }
  }
  try {
    return command->run(parse(*command, argc, argv, i + 1));
  } catch (const vfkit::InputError& e) {
    std::cerr << "vfkit " << command->name << ": " << e.what() << '\n';
    return kExitBadInput;
  } catch (const vfkit::PluginError& e) {
    std::cerr << "vfkit " << command->name << ": " << e.what() << '\n';
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "vfkit " << command->name << ": internal error: " << e.what() << '\n';
    return kExitFailure;
  }
}
