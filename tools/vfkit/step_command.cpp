// vfkit step: one control cycle from a fixture assembly's state, printed as JSON.

#include <fstream>
#include <iostream>

#include <vfkit/controller.h>
#include <vfkit/qp_dump.h>

#include "cli.h"

namespace vfkit::cli {
namespace {

int run(const Args& args) {
  if (args.positional.size() != 1) usage_error("step", "expected exactly one FILE");
  PluginRegistry registry;
  Controller controller(load_assembly(args.positional[0]), registry);
  log_plugins(registry, controller.assembly());
  const int dof = controller.dof();
  VectorX q = controller.initial_configuration();
  if (auto text = args.value("q")) {
    const std::vector<double> values = parse_numbers("q", *text, dof);
    q = Eigen::Map<const VectorX>(values.data(), dof);
  }
  Vector6 wrench = Vector6::Zero();
  if (auto text = args.value("input")) {
    const std::vector<double> values = parse_numbers("input", *text, 6);
    wrench = Eigen::Map<const Vector6>(values.data());
  }
  VectorX dq(dof);
  const CycleResult result = controller.step(q, wrench, dq);

  if (auto dump = args.value("dump-qp")) {
    std::ofstream out(*dump);
    if (!out) throw InputError("--dump-qp", "cannot write '" + *dump + "'");
    out << problem_to_json(controller.problem()).dump(1) << '\n';
  }

  const Problem& problem = controller.problem();
  const VectorX& x = controller.solution();
  Json fixtures = Json::array();
  const auto& reports = controller.fixture_reports();
  for (std::size_t i = 0; i < reports.size(); ++i) {
    const FixtureReport& r = reports[i];
    fixtures.push_back({{"name", controller.assembly().fixtures[i].name},
                        {"nominal_error", r.nominal_error},
                        {"error_after", r.error_after},
                        {"true_error", r.true_error},
                        {"constraint", r.constraint},
                        {"slack", r.slack},
                        {"objective", r.objective},
                        {"slack_cost", r.slack_cost},
                        {"stiffness", r.stiffness},
                        {"spring_force", r.spring_force},
                        {"feedback_wrench", to_json(r.feedback_wrench)}});
  }
  Json out = {
      {"status", to_string(result.status)},
      {"reason", result.reason},
      {"culprit",
       result.culprit >= 0
           ? Json(controller.assembly().fixtures[static_cast<std::size_t>(result.culprit)].name)
           : Json(nullptr)},
      {"q", to_json(q)},
      {"dq", to_json(dq)},
      {"slack", to_json(x.tail(problem.shape.n_slack))},
      {"objective", result.objective},
      {"violation", result.violation},
      {"corrections", result.corrections},
      {"step_scale", result.step_scale},
      {"feedback_wrench", to_json(result.feedback_wrench)},
      {"solve_time_us", result.solve.solve_time_us},
      {"solver",
       {{"status", to_string(result.solve.status)},
        {"reason", result.solve.reason ? Json(result.solve.reason) : Json(nullptr)},
        {"iterations", result.solve.iterations},
        {"kkt_residual", result.solve.kkt_residual}}},
      {"problem",
       {{"variables", problem.shape.n()},
        {"slacks", problem.shape.n_slack},
        {"linear_rows", problem.shape.m_linear},
        {"nonlinear_constraints", problem.shape.m_nonlinear}}},
      {"fixtures", fixtures},
  };
  print_json(out);
  return result.status == CycleStatus::ok ? kExitOk : kExitFailure;
}

const bool registered = register_command({
    "step",
    "run one control cycle and print dq, slacks, status as JSON",
    "usage: vfkit step FILE [--q Q1,Q2,...] [--input FX,FY,FZ,TX,TY,TZ] [--dump-qp OUT.json]\n\n"
    "Builds the controller of fixture assembly FILE and runs one cycle (Steps 1-4 of the\n"
    "paper) at the assembly's q0 (or --q), with the user's wrench --input in the input frame\n"
    "(N, N m; default zero). Prints JSON: status, reason, dq, slack, objective,\n"
    "violation, corrections and step_scale (the true-kinematics check: re-solves made and the\n"
    "fraction of the step commanded), feedback_wrench (the wrench on the user's hand,\n"
    "[F; T] in N and N m, input-frame axes), solve_time_us, solver {status, reason,\n"
    "iterations, kkt_residual}, and per fixture its nominal error at q (also when the cycle\n"
    "fails), error after dq on the linearised state and on the true kinematics (true_error),\n"
    "constraint value (<= 0 holds), slack, objective terms, the band's stiffness, its\n"
    "spring_force and feedback_wrench.\n"
    "--dump-qp writes the cycle's QP in the dump format of `vfkit qp solve`.\n"
    "Exit status: 0 if the cycle succeeded, 1 if it held still, 2 for bad input.\n\n"
    "example: vfkit step configs/port_and_path.json --input 0,1,0,0,0,0\n",
    {"q", "input", "dump-qp"},
    {},
    &run,
});

}  // namespace
}  // namespace vfkit::cli
