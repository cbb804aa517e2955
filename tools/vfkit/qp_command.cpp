// vfkit qp solve: solves a dumped QP with a solver plugin.

#include <iostream>

#include <vfkit/plugin_registry.h>
#include <vfkit/qp_dump.h>

#include "cli.h"

namespace vfkit::cli {
namespace {

int run(const Args& args) {
  if (args.positional.size() != 2 || args.positional[0] != "solve") {
    usage_error("qp", "expected `qp solve DUMP.json`");
  }
  const Problem problem = load_problem(args.positional[1]);
  PluginRegistry registry;
  Json params = Json::object();
  if (auto text = args.value("params")) {
    try {
      params = Json::parse(*text);
    } catch (const Json::exception&) {  // a syntax error, or a number beyond a double (1e400)
      throw InputError("--params", "expected a JSON object, got '" + *text + "'");
    }
  }
  const std::string name = args.value("solver").value_or("qp");
  PluginPtr<Solver> solver;
  try {
    solver = registry.create_solver(name, params, {});
  } catch (const InputError& e) {
    throw e.within(e.path().empty() ? "--solver" : "--params");
  }
  solver->configure(problem.shape);
  VectorX x = VectorX::Zero(problem.shape.n());
  const SolveInfo info = solver->solve(problem, x);
  print_json({{"status", to_string(info.status)},
              {"reason", info.reason ? Json(info.reason) : Json(nullptr)},
              {"x", to_json(x)},
              {"objective", info.objective},
              {"iterations", info.iterations},
              {"kkt_residual", info.kkt_residual},
              {"violation", problem.linear_violation(x)},
              {"solve_time_us", info.solve_time_us}});
  return info.status == SolverStatus::optimal ? kExitOk : kExitFailure;
}

const bool registered = register_command({
    "qp",
    "solve a dumped QP with a solver plugin",
    "usage: vfkit qp solve DUMP.json [--solver NAME] [--params JSON]\n\n"
    "Solves min 0.5 x'Hx + g'x s.t. lbA <= Ax <= ubA, lb <= x <= ub from a dump\n"
    "{\"n\", \"m\", \"H\", \"g\", \"A\", \"lbA\", \"ubA\", \"lb\", \"ub\"} (infinite bounds as "
    "null or\n"
    "|v| >= 1e20), as written by `vfkit step --dump-qp`. Prints JSON {status, reason, x,\n"
    "objective, iterations, kkt_residual, violation, solve_time_us}; status is one of\n"
    "optimal, infeasible, unbounded, max_iterations, numerical_error, invalid_input; reason\n"
    "(or null) says what the solver found when it is not optimal. Exits 0 if optimal, 1 for\n"
    "any other status, 2 for a bad dump or option.\n\n"
    "example: vfkit step configs/port_and_path.json --dump-qp /tmp/cycle.json &&\n"
    "         vfkit qp solve /tmp/cycle.json --solver lsi\n",
    {"solver", "params"},
    {},
    &run,
});

}  // namespace
}  // namespace vfkit::cli
