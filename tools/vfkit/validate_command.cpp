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
      controller.check_initial_configuration();
      std::cout << file << ": ok (" << controller.assembly().fixtures.size() << " fixtures, "
                << controller.dof() << " joints, " << controller.problem().shape.n()
                << " variables, " << controller.problem().shape.m_linear << " linear rows, "
                << controller.problem().shape.m_nonlinear << " nonlinear constraints)\n";
      // The region each constrained fixture's form enforces (fixture_layout.h).
      for (std::size_t i = 0; i < controller.assembly().fixtures.size(); ++i) {
        const FixtureLayout& f = controller.fixture_layout(static_cast<int>(i));
        if (!f.constrained()) continue;
        std::cout << "  " << controller.assembly().fixtures[i].name << ": "
                  << (f.linear() ? "linear" : "nonlinear");
        if (f.linear() && f.shape != ErrorShape::halfspace) {
          std::cout << ", " << f.rows << " hyperplanes " << to_string(f.fit);
        }
        std::cout << ", limit " << f.limit << " " << to_string(f.unit) << " enforced as ["
                  << f.enforced_limit.inner << ", " << f.enforced_limit.outer << "]";
        if (f.soft) {
          std::cout << ", preferred " << f.preferred << " enforced as ["
                    << f.enforced_preferred.inner << ", " << f.enforced_preferred.outer << "]";
        }
        std::cout << ", tolerance " << f.tolerance << "\n";
      }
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
    "`FILE: ok (...)` per valid file, then for each constrained fixture the region its form\n"
    "enforces: [inner, outer] radii (the limit lies between them: fixture-format.md), and its\n"
    "tolerance on the true kinematics. A q0 at which a fixture is already beyond its limit is\n"
    "an error. For an invalid file a single line naming the file and\n"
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
