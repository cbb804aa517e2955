/// The `qp` solver plugin: vfkit's dense dual active-set QP (Goldfarb-Idnani) for the linear
/// form of the control problem. See README.md for the method and its parameters.

#include <string>

#include "dual_active_set.h"
#include "vfkit/errors.h"
#include "vfkit/plugin.h"

namespace vfkit {
namespace {

struct QpParams {
  int max_iterations = 1000;
  double tolerance = 1e-12;
  bool warm_start = true;
  bool exploit_structure = true;
  int explicit_inverse_max = 48;
  int max_proximal_iterations = 1000;

  static void describe(ParamSchema<QpParams>& s) {
    s.add("max_iterations", &QpParams::max_iterations,
          {.unit = "1",
           .description = "most active-set changes (additions and removals) in one solve; "
                          "reaching it returns max_iterations",
           .min = 1,
           .max = 1e7});
    s.add("tolerance", &QpParams::tolerance,
          {.unit = "1",
           .description = "relative feasibility tolerance: a unit-normalised constraint counts "
                          "as violated when it is off by more than tolerance * (|b| + ||x||)",
           .min = 1e-15,
           .max = 1e-3});
    s.add("warm_start", &QpParams::warm_start,
          {.description = "start each solve from the previous optimal active set (falls back "
                          "to a cold start when that set is no longer dual feasible)"});
    s.add("exploit_structure", &QpParams::exploit_structure,
          {.description = "keep separable variables (slacks: one row, diagonal H) out of the "
                          "factorisation; false treats every variable as dense"});
    s.add("explicit_inverse_max", &QpParams::explicit_inverse_max,
          {.unit = "1",
           .description = "largest dense block (variables) for which J = L^-T is formed "
                          "explicitly; larger blocks keep J = L^-T Q as Q and apply L^-T by "
                          "triangular solves, saving the n^3/3 flops of the inverse",
           .min = 0,
           .max = 1e6});
    s.add("max_proximal_iterations", &QpParams::max_proximal_iterations,
          {.unit = "1",
           .description = "most proximal-point outer iterations of one solve when H is only "
                          "positive semidefinite (each a strictly convex solve on H + eps I, "
                          "eps = 1e-6 max H_ii); reaching it returns max_iterations",
           .min = 1,
           .max = 1e7});
  }
};

class QpSolver final : public Solver {
 public:
  explicit QpSolver(const QpParams& params)
      : qp_({.max_iterations = params.max_iterations,
             .tolerance = params.tolerance,
             .warm_start = params.warm_start,
             .exploit_structure = params.exploit_structure,
             .explicit_inverse_max = params.explicit_inverse_max,
             .max_proximal_iterations = params.max_proximal_iterations}) {}

  bool supports_nonlinear() const noexcept override { return false; }
  void reset() noexcept override { qp_.reset(); }

 private:
  void do_configure(const ProblemShape& shape) override {
    if (shape.m_nonlinear > 0) {
      throw InputError("", "solver qp handles linear constraints only, got " +
                               std::to_string(shape.m_nonlinear) +
                               " nonlinear constraints (use the linear form or an NLP solver)");
    }
    qp_.configure(shape.n(), shape.m_linear);
  }

  SolveInfo do_solve(const Problem& problem, Eigen::Ref<VectorX> x) noexcept override {
    return qp_.solve(problem, x);
  }

  qp::DualActiveSet qp_;
};

}  // namespace
}  // namespace vfkit

VFKIT_SOLVER_PLUGIN(vfkit::QpSolver, vfkit::QpParams,
                    "Dense dual active-set QP (Goldfarb-Idnani) exploiting slack structure; "
                    "proximal-point iterations for semidefinite H")
