// vfkit validate: checks fixture assemblies, plugins, their parameters and the scenario
// included.

#include <iostream>
#include <memory>

#include <vfkit/controller.h>
#include <vfkit/runner.h>

#include "cli.h"

namespace vfkit::cli {
namespace {

int run(const Args& args) {
  if (args.positional.empty()) usage_error("validate", "expected at least one FILE");
  PluginRegistry registry;
  int failures = 0;
  for (const std::string& file : args.positional) {
    try {
      const Assembly assembly = load_assembly(file);
      // With a scenario, the Runner `vfkit run` builds (scenario first, then the controller,
      // the evaluator and the trace's size, with run's messages): a file that validates is
      // one that runs. Without one, the controller (a file for `vfkit step`).
      std::string scenario = "no scenario";
      std::unique_ptr<Runner> runner;
      std::unique_ptr<Controller> own;
      if (!assembly.scenario.is_null()) {
        runner = std::make_unique<Runner>(assembly, registry);
        scenario = "scenario " + runner->scenario().profile + " over " +
                   Json(runner->scenario().duration).dump() + " s, " +
                   std::to_string(runner->cycles()) + " cycles";
      } else {
        own = std::make_unique<Controller>(assembly, registry);
      }
      const Controller& controller = runner ? runner->controller() : *own;
      log_plugins(registry, assembly);
      std::cout << file << ": ok (" << controller.assembly().fixtures.size() << " fixtures, "
                << controller.dof() << " joints, " << controller.problem().shape.n()
                << " variables, " << controller.problem().shape.m_linear << " linear rows, "
                << controller.problem().shape.m_nonlinear << " nonlinear constraints, " << scenario
                << ")\n";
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
    "Reads each fixture assembly, loads its plugins and checks every parameter, the\n"
    "`scenario` of `vfkit run` included (with the messages `vfkit run` gives; a file without\n"
    "one is valid, for `vfkit step`). Prints `FILE: ok (...)` per valid file; for an invalid\n"
    "one a single line naming the file and the JSON path, e.g.\n"
    "  retina.json: fixtures[1].params.radius: expected a positive number, got -1\n"
    "  retina.json: scenario.force.to: not used by profile 'constant'\n"
    "Exit status: 0 if all are valid, 2 otherwise.\n\n"
    "example: vfkit validate configs/*.json\n",
    {},
    {},
    &run,
});

}  // namespace
}  // namespace vfkit::cli
