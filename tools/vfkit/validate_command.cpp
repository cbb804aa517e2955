// vfkit validate: checks fixture assemblies, plugins and their parameters included.

#include <iostream>

#include <vfkit/controller.h>

#include "cli.h"

namespace vfkit::cli {
namespace {

int run(const Args& args) {
  if (args.positional.empty()) usage_error("validate", "expected at least one FILE");
  PluginRegistry registry;
  int failures = 0;
  for (const std::string& file : args.positional) {
    try {
      Controller controller(load_assembly(file), registry);
      std::cout << file << ": ok (" << controller.assembly().fixtures.size() << " fixtures, "
                << controller.dof() << " joints, " << controller.problem().shape.n()
                << " variables, " << controller.problem().shape.m_linear << " linear rows, "
                << controller.problem().shape.m_nonlinear << " nonlinear constraints)\n";
    } catch (const InputError& e) {
      std::cerr << e.what() << '\n';
      ++failures;
    }
  }
  return failures == 0 ? kExitOk : kExitBadInput;
}

const bool registered = register_command({
    "validate",
    "check fixture assemblies (structure, plugins, parameters)",
    "usage: vfkit validate FILE...\n\n"
    "Reads each fixture assembly, loads its plugins and checks every parameter. Prints\n"
    "`FILE: ok (...)` per valid file; for an invalid one a single line naming the file and\n"
    "the JSON path, e.g.\n"
    "  retina.json: fixtures[1].params.radius: expected a positive number, got -1\n"
    "Exit status: 0 if all are valid, 2 otherwise.\n\n"
    "example: vfkit validate configs/*.json\n",
    {},
    {},
    &run,
});

}  // namespace
}  // namespace vfkit::cli
