#pragma once
/// @file problem.h
/// The solver-independent optimisation problem of one control cycle (equation (4) of the
/// paper) over x = [dq; s]:
///
///     min  0.5 x' H x + g' x
///     s.t. lbA <= A x <= ubA          (linear rows: hyperplanes of the linear form)
///          c_j(x) <= 0                (nonlinear constraints, with gradients)
///          lb <= x <= ub              (joint and step bounds on dq, slack bounds on s)
///
/// The structure stays explicit so a solver can exploit it: the first n_dq variables are dq;
/// each of the n_slack slacks that follow relaxes exactly one row (linear or nonlinear) with
/// coefficient -1, appears in no other row, and has a diagonal block of H (no coupling).

#include <vector>

#include "vfkit/sdk/types.h"

namespace vfkit {

/// Sizes of a problem, fixed when a controller is built.
struct ProblemShape {
  int n_dq = 0;         ///< joint increments
  int n_slack = 0;      ///< slack variables (after dq in x)
  int m_linear = 0;     ///< rows of A
  int m_nonlinear = 0;  ///< nonlinear constraints
  /// Number of variables, n_dq + n_slack.
  int n() const noexcept { return n_dq + n_slack; }
  bool operator==(const ProblemShape&) const = default;
};

/// Nonlinear constraints c(x) <= 0 with their gradients, evaluated by the controller from the
/// primitives. Real-time safe: noexcept, allocation-free.
class NonlinearConstraints {
 public:
  virtual ~NonlinearConstraints() = default;
  /// Writes c(x) (m_nonlinear) and its Jacobian dc/dx (m_nonlinear x n, dense). Both outputs
  /// are pre-sized. Returns false if a value is not finite.
  virtual bool evaluate(const Eigen::Ref<const VectorX>& x, Eigen::Ref<VectorX> c,
                        Eigen::Ref<MatrixX> dc_dx) const noexcept = 0;
};

/// Which row a slack variable relaxes.
struct SlackLink {
  int row = -1;            ///< index into A's rows, or into the nonlinear constraints
  bool nonlinear = false;  ///< true: `row` indexes c(x)
};

/// One cycle's problem. Sized once with resize(); the controller overwrites the values every
/// cycle without allocating.
struct Problem {
  ProblemShape shape;
  MatrixX H;         ///< n x n, symmetric positive semi-definite (definite with regularisation)
  VectorX g;         ///< n
  MatrixX A;         ///< m_linear x n
  VectorX lbA, ubA;  ///< m_linear; +-inf (|v| >= kInfinity) for one-sided rows
  VectorX lb, ub;    ///< n; +-inf for free variables
  std::vector<SlackLink> slacks;  ///< n_slack entries, slack k is variable n_dq + k
  const NonlinearConstraints* nonlinear = nullptr;  ///< required when m_nonlinear > 0

  /// Allocates every member for `shape` and zeroes it (bounds free, no slack links).
  void resize(const ProblemShape& new_shape);
  /// 0.5 x' H x + g' x. Real-time safe.
  double objective(const Eigen::Ref<const VectorX>& x) const noexcept;
  /// Largest violation of bounds and linear rows at x (0 if feasible), in the rows' own units.
  /// Nonlinear constraints are not included (see Controller for those). Real-time safe.
  double linear_violation(const Eigen::Ref<const VectorX>& x) const noexcept;
};

}  // namespace vfkit
