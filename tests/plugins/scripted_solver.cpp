// A solver that exists only for the fail-safe tests: it returns the status (and the x) a test
// asks for, read each solve from the environment variable VFKIT_SCRIPTED_SOLVER so one
// controller can see a failing cycle and then a good one without being rebuilt:
//   optimal (x = 0, default), infeasible, max_iterations, numerical_error, invalid_input,
//   wrong_x (status optimal, dq = the upper bound of every joint step: violates the fixtures),
//   out_of_bounds (status optimal, dq = 2 x the step bound), nan_x (status optimal, x = NaN),
//   half_step (status optimal, dq = half the upper step bound: a nonzero solution),
//   slack_past_bound (status optimal, dq = 0, every slack 0.9e-9 above its upper bound: within
//   the bounds' tolerance, but it must not widen the forbidden boundary).
// So a test can see what the controller does to it between solves, each solve reports in
// SolveInfo::iterations the number of reset() calls so far, and in SolveInfo::kkt_residual
// the infinity norm of the guess x it was handed (the warm start).

#include <cstdlib>
#include <cstring>
#include <limits>

#include <vfkit/sdk/plugin.h>

namespace {

struct ScriptedParams {
  static void describe(vfkit::ParamSchema<ScriptedParams>&) {}
};

class ScriptedSolver final : public vfkit::Solver {
 public:
  explicit ScriptedSolver(const ScriptedParams&) {}
  bool supports_nonlinear() const noexcept override { return true; }

 private:
  void do_configure(const vfkit::ProblemShape&) override {}
  vfkit::SolveInfo do_solve(const vfkit::Problem& problem,
                            Eigen::Ref<vfkit::VectorX> x) noexcept override {
    const char* mode = std::getenv("VFKIT_SCRIPTED_SOLVER");
    if (mode == nullptr) mode = "optimal";
    vfkit::SolveInfo info;
    info.status = vfkit::SolverStatus::optimal;
    info.iterations = resets_;
    info.kkt_residual = x.size() > 0 ? x.cwiseAbs().maxCoeff() : 0.0;
    x.setZero();
    const int n = problem.shape.n_dq;
    if (std::strcmp(mode, "infeasible") == 0) {
      info.status = vfkit::SolverStatus::infeasible;
    } else if (std::strcmp(mode, "max_iterations") == 0) {
      info.status = vfkit::SolverStatus::max_iterations;
    } else if (std::strcmp(mode, "numerical_error") == 0) {
      info.status = vfkit::SolverStatus::numerical_error;
    } else if (std::strcmp(mode, "invalid_input") == 0) {
      info.status = vfkit::SolverStatus::invalid_input;
    } else if (std::strcmp(mode, "wrong_x") == 0) {
      for (int j = 0; j < n; ++j) x[j] = problem.ub[j];
    } else if (std::strcmp(mode, "out_of_bounds") == 0) {
      for (int j = 0; j < n; ++j) x[j] = 2.0 * problem.ub[j];
    } else if (std::strcmp(mode, "nan_x") == 0) {
      x.setConstant(std::numeric_limits<double>::quiet_NaN());
    } else if (std::strcmp(mode, "half_step") == 0) {
      for (int j = 0; j < n; ++j) x[j] = 0.5 * problem.ub[j];
    } else if (std::strcmp(mode, "slack_past_bound") == 0) {
      for (int j = n; j < problem.shape.n(); ++j) x[j] = problem.ub[j] + 0.9e-9;
    }
    return info;
  }
  void reset() noexcept override { ++resets_; }

  int resets_ = 0;
};

}  // namespace

VFKIT_SOLVER_PLUGIN(ScriptedSolver, ScriptedParams,
                    "test solver: returns the status named by $VFKIT_SCRIPTED_SOLVER")
