#pragma once
// The oracle of fuzz_nonlinear: certificates for a small convex nonlinear problem in y (unit
// scale) over y = [dq; s],
//
//     min 0.5 y'Hy + g'y   s.t.  lbA <= A y <= ubA,  c_j(y) <= 0,  lb <= y <= ub,
//
// every c_j either a ball 0.5 (|C_j dq + e_j|^2 - r_j^2) - s_k (C_j may be rank-deficient: a
// cylinder or a slab) or an affine a_j' dq - b_j - s_k, the slack term only when c_j is
// relaxed. Nothing here runs a solver: an answer is judged by certificates that hold for
// every convex problem of this form.
//  - Optimality: multipliers lambda >= 0 of the near-active constraints by non-negative least
//    squares on grad f + sum lambda_i grad c_i = 0, then the Lagrangian dual bound. The
//    Lagrangian is a strictly convex quadratic (balls are quadratic), so its minimum
//    d(lambda) is exact, and weak duality gives f* >= d(lambda) for ANY lambda >= 0. Hence
//    gap = f(y) - d(lambda) >= f(y) - f*, and for a feasible y, 0.5 |y - y*|_H^2 <= gap
//    (strong convexity, y* optimal). A small gap proves y optimal; no choice of lambda can
//    make the gap of a suboptimal y smaller than its excess objective.
//  - Infeasibility: a Farkas certificate lambda >= 0 at a point y0 (every c_i convex, so
//    c_i(y) >= c_i(y0) + grad c_i(y0)'(y - y0)): sum lambda c_i(y) >= s + r'(y - y0) with
//    s = sum lambda c_i(y0), r = sum lambda grad c_i(y0), which is > 0 on the whole box of
//    bounds when s > sum_k |r_k| max(ub_k - y0_k, y0_k - lb_k). Then no y satisfies every
//    constraint. Every bound is finite in this form, so the box is bounded.
// Its own translation unit, built without coverage instrumentation or sanitizers in the fuzz
// build (as qp_oracle.cpp).

#include <vector>

#include <vfkit/sdk/problem.h>
#include <vfkit/sdk/types.h>

namespace vfkit::fuzz {

/// One nonlinear constraint in y.
struct NlConstraint {
  bool ball = true;  ///< ball: 0.5 (|C dq + e|^2 - r^2) - s; affine: C.row(0) dq - r - s
  MatrixX C;         ///< k x n_dq (affine: 1 x n_dq)
  VectorX e;         ///< k (ball only)
  double r = 0.0;    ///< the ball's radius, or the affine constraint's right-hand side b
  int slack = -1;    ///< index in y of the slack relaxing it, or -1
};

/// A problem in y. `scale` is the length of a unit of y in the solver's units: dq and the
/// slacks of linear rows and affine constraints are x = scale * y; the slack of a ball, a
/// quantity in length^2 as the controller's nonlinear slacks are, is x = scale^2 * y
/// (`var_scale`). Every bound is finite.
struct NlpInstance {
  int n_dq = 0, n = 0, m = 0;
  MatrixX H, A;  ///< A: m x n, a slack of row r has coefficient -1 there, 0 elsewhere
  VectorX g, lbA, ubA, lb, ub;
  std::vector<NlConstraint> nl;
  std::vector<SlackLink> slacks;  ///< slack k is variable n_dq + k
  VectorX var_scale;              ///< x = var_scale .* y
  double scale = 1.0;
  bool planted = false;  ///< y_planted satisfies every constraint (strictly the curved ones)
  VectorX y_planted;
};

/// 0.5 y'Hy + g'y.
double nlp_objective(const NlpInstance& p, const Eigen::Ref<const VectorX>& y);

/// c_j(y) and its gradient (n).
double nl_value(const NlpInstance& p, const NlConstraint& c, const Eigen::Ref<const VectorX>& y,
                VectorX* gradient);

/// Largest violation at y as a distance in y units: bounds; rows divided by their norm; a ball
/// as |C dq + e| - sqrt(r^2 + 2 s) (the controller's check_solution form); an affine
/// constraint divided by its gradient's norm. 0 if y is feasible.
double nlp_violation(const NlpInstance& p, const Eigen::Ref<const VectorX>& y);

/// The optimality certificate of y (see the file comment).
struct OptimalityCertificate {
  double gap = 0.0;    ///< f(y) - d(lambda) >= f(y) - f* (if y is feasible)
  double scale = 1.0;  ///< 1 + |f(y)| + |grad f(y)| (1 + |y|): the objective's natural size
  double complementarity = 0.0;  ///< -sum lambda_i c_i(y), part of the gap
  double stationarity = 0.0;     ///< |L^-1 (grad f + sum lambda grad c)|, H = L L'
  int active = 0;                ///< constraints given a multiplier
};
/// The best certificate over a few activity thresholds (each is a valid bound).
OptimalityCertificate certify_optimal(const NlpInstance& p, const Eigen::Ref<const VectorX>& y);

/// True if a Farkas certificate at y0 proves the constraints incompatible; `margin` receives
/// s - sum |r_k| max(...) relative to the certificate's size (> 0 when certified).
bool certify_infeasible(const NlpInstance& p, const Eigen::Ref<const VectorX>& y0, double* margin);

/// Lawson and Hanson's non-negative least squares: lambda >= 0 minimising |E lambda - f|.
VectorX nnls(const MatrixX& E, const VectorX& f);

/// Checks the certificates on problems with known answers (a projection on a ball, a soft
/// ball with its 1-D oracle, slack at its cap, disjoint ball and box): correct answers pass,
/// feasible but suboptimal and infeasible points fail. Prints and returns false on a miss.
bool self_test();

}  // namespace vfkit::fuzz
