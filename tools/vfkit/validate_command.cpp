// vfkit validate: checks fixture assemblies, plugins, their parameters and the scenario
// included.

#include <iostream>
#include <memory>

#include <vfkit/controller.h>
#include <vfkit/sim/runner.h>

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
      if (!scenario_section(assembly).is_null()) {
        runner = std::make_unique<Runner>(assembly, registry);
        scenario = "scenario " + runner->scenario().profile + " over " +
                   Json(runner->scenario().duration).dump() + " s, " +
                   std::to_string(runner->cycles()) + " cycles";
      } else {
        own = std::make_unique<Controller>(assembly, registry);
      }
      Controller& controller = runner ? runner->controller() : *own;
      controller.check_initial_configuration();
      log_plugins(registry, assembly);
      std::cout << file << ": ok (" << controller.assembly().fixtures.size() << " fixtures, "
                << controller.dof() << " joints, " << controller.problem().shape.n()
                << " variables, " << controller.problem().shape.m_linear << " linear rows, "
                << controller.problem().shape.m_nonlinear << " nonlinear constraints, " << scenario
                << ")\n";
      // The region each constrained fixture's form enforces (fixture_layout.h).
      for (std::size_t i = 0; i < controller.assembly().fixtures.size(); ++i) {
        const FixtureLayout& f = controller.fixture_layout(static_cast<int>(i));
        if (!f.constrained()) continue;
        std::cout << "  " << controller.assembly().fixtures[i].name << ": " << to_string(f.form);
        if (f.linear() && f.shape != ErrorShape::halfspace) {
          std::cout << ", " << f.faces << " hyperplanes " << to_string(f.fit);
          if (f.soft) std::cout << ", band slack " << to_string(f.band);
        }
        std::cout << ", limit " << f.limit << " " << to_string(f.unit) << " enforced as ["
                  << f.enforced_limit.inner << ", " << f.enforced_limit.outer << "]";
        if (f.soft) {
          std::cout << ", preferred " << f.preferred << " enforced as ["
                    << f.enforced_preferred.inner << ", " << f.enforced_preferred.outer << "]";
        }
        std::cout << ", tolerance " << f.tolerance;
        const double stiffness = controller.fixture_stiffness(static_cast<int>(i));
        const bool angle = f.unit == RegionUnit::angle;
        if (f.soft && stiffness > 0.0) {
          // The force (or torque) at the band's outer edge: K x (limit - preferred).
          const double edge = stiffness * (f.limit - f.preferred);
          std::cout << ", stiffness " << stiffness << (angle ? " N m/rad" : " N/m") << " (" << edge
                    << (angle ? " N m" : " N") << " at the outer edge)";
          std::cout << "\n";
          if (edge < 0.1 || edge > 1000.0) {
            std::cout << "  warning: " << controller.assembly().fixtures[i].name
                      << ": at a period of " << controller.assembly().period << " s the band "
                      << (edge < 0.1 ? "is effectively free (it resists with at most "
                                     : "is effectively a wall (it resists with ")
                      << edge << (angle ? " N m" : " N")
                      << " at its outer edge): give constraint.stiffness (N/m or N m/rad)\n";
          }
        } else {
          std::cout << "\n";
        }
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
    "Reads each fixture assembly, loads its plugins and checks every parameter, the\n"
    "`scenario` of `vfkit run` included (with the messages `vfkit run` gives; a file without\n"
    "one is valid, for `vfkit step`). Prints `FILE: ok (...)` per valid file, then for each\n"
    "constrained fixture the region its form enforces: [inner, outer] radii (the limit lies\n"
    "between them: fixture-format.md), and its tolerance on the true kinematics. A q0 at which\n"
    "a fixture is already beyond its limit is an error. For an invalid file a single line\n"
    "naming the file and the JSON path, e.g.\n"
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
