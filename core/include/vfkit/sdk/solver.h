#pragma once
/// @file solver.h
/// Solver plugins: each solves a Problem and reports how it went.

#include <string_view>

#include "vfkit/sdk/problem.h"

namespace vfkit {

/// The outcome of a solve; the same six words every solver reports (`vfkit qp solve`).
enum class SolverStatus {
  optimal,          ///< converged; x satisfies the KKT conditions to the solver's tolerance
  infeasible,       ///< the constraints admit no x (detected, not guessed from a stall)
  unbounded,        ///< feasible, but a direction of zero curvature and descent is unblocked
  max_iterations,   ///< the iteration or time budget ran out before convergence
  numerical_error,  ///< a factorisation failed, a value became non-finite, ...
  invalid_input,    ///< wrong sizes, NaN in the data, lb > ub, nonlinear rows unsupported
};
/// The status word ("optimal", "infeasible", ...).
const char* to_string(SolverStatus status) noexcept;
/// Parses a status word; returns false if `text` is not one.
bool parse_solver_status(std::string_view text, SolverStatus& status) noexcept;

/// Report of one solve.
struct SolveInfo {
  SolverStatus status = SolverStatus::invalid_input;
  int iterations = 0;          ///< solver-specific: active-set changes, SQP major iterations...
  double objective = 0.0;      ///< 0.5 x'Hx + g'x at the returned x
  double solve_time_us = 0.0;  ///< wall time of solve(), microseconds
  double kkt_residual = 0.0;   ///< infinity norm of the stationarity residual, if computed
  /// For a status other than optimal, what the solver found (nullptr when the status says all
  /// there is): which pivot failed and how small, which cap was reached. A static string, or
  /// one in the solver's own buffer, valid until its next solve or its destruction.
  const char* reason = nullptr;
};

/// A solver plugin.
///
/// configure() sizes every buffer for a problem shape (may allocate and throw); solve() is
/// real-time safe: noexcept, allocation-free. The base class checks sizes and data once, so an
/// implementation receives a well-formed problem.
class Solver {
 public:
  virtual ~Solver() = default;

  /// True if the solver handles nonlinear constraints (Problem::nonlinear).
  virtual bool supports_nonlinear() const noexcept = 0;

  /// Sizes the solver for problems of `shape`. Throws InputError if the shape is not
  /// supported (nonlinear rows for a QP solver).
  void configure(const ProblemShape& shape);
  /// The shape of the last configure().
  const ProblemShape& shape() const noexcept { return shape_; }

  /// Solves `problem`. On entry `x` (length n) holds a guess (the previous cycle's solution,
  /// or zero); on exit the solution, or the best iterate if the status is not optimal.
  /// Warm-start information (an active set) is kept between calls until reset().
  SolveInfo solve(const Problem& problem, Eigen::Ref<VectorX> x) noexcept;

  /// Forgets any warm-start information.
  virtual void reset() noexcept {}

 private:
  /// Sizes the implementation's buffers for `shape` (called by configure()); may throw InputError.
  virtual void do_configure(const ProblemShape& shape) = 0;
  /// Called only with a problem of the configured shape, finite H, g, A, lb <= ub and
  /// lbA <= ubA. Fill status, iterations and kkt_residual; the base sets time and objective.
  virtual SolveInfo do_solve(const Problem& problem, Eigen::Ref<VectorX> x) noexcept = 0;

  ProblemShape shape_;
  bool configured_ = false;
};

}  // namespace vfkit
