#pragma once
// The exact oracle of fuzz_qp_solver: a small dense strictly convex QP in y (unit scale),
//
//     min 0.5 y'Hy + g'y   s.t.  lbA <= A y <= ubA,  lb <= y <= ub   (infinite: no bound),
//
// solved by enumerating every active set. Its own translation unit, built without coverage
// instrumentation or sanitizers in the fuzz build: its loops would flood libFuzzer with
// features that say nothing about the solvers under test, and slow it tenfold.

#include <vector>

#include <vfkit/sdk/problem.h>
#include <vfkit/sdk/types.h>

namespace vfkit::fuzz {

/// A problem in y; `slacks` (the last n_slack variables) as the solvers are told, `scale` the
/// factor of x = scale * y in which the solvers see it.
struct QpInstance {
  int n = 0, m = 0, n_slack = 0;
  MatrixX H, A;
  VectorX g, lbA, ubA, lb, ub;
  std::vector<SlackLink> slacks;
  double scale = 1.0;
};

/// 0.5 y'Hy + g'y.
double objective(const QpInstance& p, const Eigen::Ref<const VectorX>& y);

/// Largest violation of a bound or row side in unit-normalised form (row divided by its norm);
/// inequalities must hold with a margin `tighten` (negative: loosened), equalities exactly.
/// A zero row counts |its bound| if 0 is outside [lbA, ubA].
double violation(const QpInstance& p, const Eigen::Ref<const VectorX>& y, double tighten);

/// The oracle's answer.
struct Oracle {
  bool feasible = false;  ///< a point satisfies every constraint (tightened by `tighten`)
  VectorX y;              ///< the minimiser, if feasible
  double f = 0.0;         ///< its objective
  /// |multiplier| of each bound (0..n-1), then each row (n..n+m-1), for unit normals: the
  /// objective's rate of change as that constraint is relaxed (0 if inactive).
  VectorX u;
};

/// An upper bound on how far below the oracle's objective a point y may lie by violating the
/// constraints: sum_i u_i viol_i(y) over the oracle's multipliers and y's unit-normalised
/// violations. Lagrangian duality makes it exact for a convex QP: f(y) >= f* - sum u_i viol_i(y).
/// So a solver answer feasible to its tolerance, not more, is not taken for a wrong one.
double excused_gain(const QpInstance& p, const Oracle& oracle, const Eigen::Ref<const VectorX>& y);

/// Enumerates every set of at most n constraint sides (each bound or row inactive, at its
/// lower or at its upper side), solves the equality-constrained QP of each by the null-space
/// method (skipped when the unit normals are dependent to 1e-10), and keeps the candidate of least
/// objective that satisfies every constraint to 1e-9 (1 + |y|). For a strictly convex QP that
/// is the unique minimiser (it minimises the QP restricted to a maximal independent subset of
/// its active constraints); no candidate means the problem is infeasible. n <= 4, m <= 4.
Oracle brute_force(const QpInstance& p, double tighten);

}  // namespace vfkit::fuzz
