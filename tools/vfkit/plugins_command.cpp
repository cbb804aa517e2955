// vfkit plugins: every discovered plugin with kind, version, summary and parameters.

#include <cstdio>
#include <iostream>

#include <vfkit/plugin_registry.h>

#include "cli.h"

namespace vfkit::cli {
namespace {

void print_parameter(const ParamInfo& p, int indent) {
  std::string line(static_cast<std::size_t>(indent), ' ');
  line += p.name + " (" + to_string(p.type);
  if (!p.unit.empty()) line += ", " + p.unit;
  line += ")";
  if (p.required) {
    line += " required";
  } else if (!p.default_value.is_null()) {
    line += " = " + p.default_value.dump();
  }
  const std::string range = p.range_text();
  if (!range.empty()) line += " " + range;
  std::cout << line << "\n"
            << std::string(static_cast<std::size_t>(indent) + 4, ' ') << p.description << "\n";
  for (const ParamInfo& f : p.fields) print_parameter(f, indent + 4);
}

int run(const Args& args) {
  if (!args.positional.empty()) usage_error("plugins", "takes no positional arguments");
  PluginRegistry registry;
  for (const std::string& problem : registry.problems()) {
    std::cerr << "vfkit plugins: warning: " << problem << '\n';
  }
  if (args.has("json")) {
    Json list = Json::array();
    for (const PluginInfo& info : registry.plugins()) list.push_back(info.to_json());
    print_json({{"plugins", list}});
    return kExitOk;
  }
  for (PluginKind kind : {PluginKind::robot, PluginKind::primitive, PluginKind::solver}) {
    std::cout << to_string(kind) << " plugins:\n";
    for (const PluginInfo& info : registry.plugins()) {
      if (info.kind != kind) continue;
      std::printf("  %s %s (ABI %u): %s\n      %s\n", info.name.c_str(), info.version.c_str(),
                  info.abi_version, info.summary.c_str(), info.library.c_str());
      std::fflush(stdout);
      for (const ParamInfo& p : info.parameters) print_parameter(p, 6);
    }
  }
  return kExitOk;
}

const bool registered = register_command({
    "plugins",
    "list the discovered plugins with their parameters",
    "usage: vfkit plugins [--json]\n\n"
    "Lists every robot, primitive and solver plugin found on the plugin search path\n"
    "(<prefix>/lib/vfkit/plugins, then each folder of VFKIT_PLUGIN_PATH, absolute paths\n"
    "only), as files named vfkit_<kind>_<id>.so: name, version, ABI version, summary,\n"
    "library file and parameters (type, unit, default, range). Listing opens every such\n"
    "library (the other commands open only those of the plugins they use). Libraries and\n"
    "folders that cannot be used are reported on stderr.\n\n"
    "  --json   print {\"plugins\": [{\"name\", \"kind\", \"version\", \"abi_version\",\n"
    "           \"summary\", \"library\", \"parameters\": [...]}]}\n\n"
    "example: vfkit plugins --json | python3 -m json.tool\n",
    {},
    {"json"},
    &run,
});

}  // namespace
}  // namespace vfkit::cli
