#include "vfkit/sdk/solver.h"

#include <chrono>
#include <cmath>
#include <cstring>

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

// Two doubles per vector register: GCC and Clang emit packed adds for it on every target
// (a plain scalar sum may not be reassociated, so it would not vectorise without -ffast-math).
using Lanes2 = double __attribute__((vector_size(16)));

// The sum of v[0, size), packed: a0..a3 and the scalar tail take the entries.
struct FiniteSum {
  Lanes2 a0 = {0.0, 0.0}, a1 = a0, a2 = a0, a3 = a0;
  double tail = 0.0;

  void add(const double* v, Eigen::Index size) noexcept {
    Eigen::Index i = 0;
    for (; i + 8 <= size; i += 8) {
      Lanes2 b0, b1, b2, b3;
      std::memcpy(&b0, v + i, sizeof b0);
      std::memcpy(&b1, v + i + 2, sizeof b1);
      std::memcpy(&b2, v + i + 4, sizeof b2);
      std::memcpy(&b3, v + i + 6, sizeof b3);
      a0 += b0;
      a1 += b1;
      a2 += b2;
      a3 += b3;
    }
    for (; i < size; ++i) tail += v[i];
  }
  bool finite() const noexcept {
    const Lanes2 a = (a0 + a1) + (a2 + a3);
    return std::isfinite((a[0] + a[1]) + tail);
  }
};

bool each_finite(const double* v, Eigen::Index size) noexcept {
  for (Eigen::Index k = 0; k < size; ++k)
    if (!std::isfinite(v[k])) return false;
  return true;
}

// Every v[i] is finite. Their sum is finite exactly when every entry is and the sum does not
// overflow (an infinite entry makes it infinite or NaN, a NaN makes it NaN), so the common case
// costs one packed add per two entries; a non-finite sum is settled entry by entry.
bool all_finite(const double* v, Eigen::Index size) noexcept {
  FiniteSum sum;
  sum.add(v, size);
  return sum.finite() || each_finite(v, size);
}

// H, g and A are finite: one sum over the three, as all_finite().
bool data_finite(const Problem& p) noexcept {
  FiniteSum sum;
  sum.add(p.H.data(), p.H.size());
  sum.add(p.g.data(), p.g.size());
  sum.add(p.A.data(), p.A.size());
  return sum.finite() ||
         (each_finite(p.H.data(), p.H.size()) && each_finite(p.g.data(), p.g.size()) &&
          each_finite(p.A.data(), p.A.size()));
}

// Bounds may be infinite but never NaN, and lower must not exceed upper: !(lower <= upper) is
// true for either of those (a comparison with NaN is false), as a branch-free reduction.
bool bounds_ok(const VectorX& lower, const VectorX& upper) noexcept {
  bool bad = false;
  for (Eigen::Index i = 0; i < lower.size(); ++i) bad |= !(lower[i] <= upper[i]);
  return !bad;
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
  return data_finite(p) && bounds_ok(p.lb, p.ub) && bounds_ok(p.lbA, p.ubA);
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
    if (!all_finite(x.data(), x.size())) x.setZero();
    info = do_solve(problem, x);
    if (!all_finite(x.data(), x.size())) {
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
