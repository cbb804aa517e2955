#include "vfkit/sdk/solver.h"

#include <chrono>
#include <cmath>

#include "vfkit/sdk/errors.h"

namespace vfkit {

const char* to_string(SolverStatus status) noexcept {
  switch (status) {
    case SolverStatus::optimal:
      return "optimal";
    case SolverStatus::infeasible:
      return "infeasible";
    case SolverStatus::unbounded:
      return "unbounded";
    case SolverStatus::max_iterations:
      return "max_iterations";
    case SolverStatus::numerical_error:
      return "numerical_error";
    case SolverStatus::invalid_input:
      return "invalid_input";
  }
  return "unknown";
}

bool parse_solver_status(std::string_view text, SolverStatus& status) noexcept {
  for (SolverStatus s :
       {SolverStatus::optimal, SolverStatus::infeasible, SolverStatus::unbounded,
        SolverStatus::max_iterations, SolverStatus::numerical_error, SolverStatus::invalid_input}) {
    if (text == to_string(s)) {
      status = s;
      return true;
    }
  }
  return false;
}

void Solver::configure(const ProblemShape& shape) {
  if (shape.n_dq < 0 || shape.n_slack < 0 || shape.m_linear < 0 || shape.m_nonlinear < 0) {
    throw InputError("", "problem sizes must be non-negative");
  }
  if (shape.m_nonlinear > 0 && !supports_nonlinear()) {
    throw InputError("", "this solver handles linear constraints only, the problem has " +
                             std::to_string(shape.m_nonlinear) +
                             " nonlinear constraint(s): use the linear form or a nonlinear "
                             "solver (sqp, ipopt)");
  }
  do_configure(shape);
  shape_ = shape;
  configured_ = true;
}

namespace {

// x * 0 is 0 for finite x and NaN for inf or NaN, so the sum is 0 exactly when every entry is
// finite. Unlike Eigen's allFinite() (a non-vectorised comparison of x - x) it vectorises:
// this check is a quarter of a small QP solve otherwise.
bool all_finite(const Eigen::Ref<const MatrixX>& m) noexcept {
  if (m.outerStride() == m.rows()) {  // contiguous: one linear, unrolled pass
    return (Eigen::Map<const VectorX>(m.data(), m.size()).array() * 0.0).sum() == 0.0;
  }
  return (m.array() * 0.0).sum() == 0.0;
}

// Bounds may be infinite but never NaN, and lower must not exceed upper.
bool bounds_ok(const VectorX& lower, const VectorX& upper) noexcept {
  for (Eigen::Index i = 0; i < lower.size(); ++i) {
    if (std::isnan(lower[i]) || std::isnan(upper[i]) || lower[i] > upper[i]) return false;
  }
  return true;
}

bool well_formed(const Problem& p, const ProblemShape& shape, Eigen::Index x_size) noexcept {
  const int n = shape.n();
  const int m = shape.m_linear;
  if (!(p.shape == shape) || x_size != n) return false;
  if (p.H.rows() != n || p.H.cols() != n || p.g.size() != n) return false;
  if (p.A.rows() != m || p.A.cols() != n || p.lbA.size() != m || p.ubA.size() != m) return false;
  if (p.lb.size() != n || p.ub.size() != n) return false;
  if (static_cast<int>(p.slacks.size()) != shape.n_slack && !p.slacks.empty()) return false;
  if (shape.m_nonlinear > 0 && p.nonlinear == nullptr) return false;
  return all_finite(p.H) && all_finite(p.g) && all_finite(p.A) && bounds_ok(p.lb, p.ub) &&
         bounds_ok(p.lbA, p.ubA);
}

}  // namespace

SolveInfo Solver::solve(const Problem& problem, Eigen::Ref<VectorX> x) noexcept {
  const auto start = std::chrono::steady_clock::now();
  SolveInfo info;
  if (!configured_ || !well_formed(problem, shape_, x.size())) {
    info.status = SolverStatus::invalid_input;
    info.reason =
        "the problem does not match the configured shape, or has a non-finite value "
        "or a lower bound above its upper bound";
  } else {
    if (!x.allFinite()) x.setZero();
    info = do_solve(problem, x);
    if (!x.allFinite()) {
      info.status = SolverStatus::numerical_error;
      info.reason = "the solver returned a non-finite x";
      x.setZero();
    }
    info.objective = problem.objective(x);
  }
  const auto stop = std::chrono::steady_clock::now();
  info.solve_time_us = std::chrono::duration<double, std::micro>(stop - start).count();
  return info;
}

}  // namespace vfkit
