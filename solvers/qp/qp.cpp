/// The `qp` solver plugin: vfkit's dense dual active-set QP (Goldfarb-Idnani) for the linear
/// form of the control problem. See README.md for the method and its parameters.

#include <string>

#include "dual_active_set.h"
#include "vfkit/sdk/errors.h"
#include "vfkit/sdk/plugin.h"

namespace vfkit {
namespace {

class QpSolver final : public Solver {
 public:
  explicit QpSolver(const qp::DualActiveSetOptions& options) : qp_(options) {}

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

VFKIT_SOLVER_PLUGIN(vfkit::QpSolver, vfkit::qp::DualActiveSetOptions,
                    "Dense dual active-set QP (Goldfarb-Idnani) exploiting slack structure; "
                    "an exact equality penalty or proximal-point iterations for semidefinite H")
