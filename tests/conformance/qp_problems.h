#pragma once
/// @file qp_problems.h
/// The shared QP conformance set: named linear-form problems with answers known independently
/// of any vfkit solver (closed form, brute-force active-set enumeration, or a KKT certificate
/// whose multipliers are computed here by NNLS), the oracles themselves, and generators of
/// realistic fixture problems (random 7-DoF Jacobians, polytope normals, dq ~ 1e-3 rad) that
/// the benchmarks use as well.

#include <string>
#include <vector>

#include "vfkit/sdk/problem.h"
#include "vfkit/sdk/solver.h"

namespace vfkit::conformance {

/// How a case's reference was obtained.
enum class Reference {
  closed_form,  ///< x* derived by hand for this problem
  enumeration,  ///< every active set tried (tiny problems only), the unique KKT point kept
  certificate,  ///< no x*: the solver's answer must carry a KKT certificate (NNLS multipliers)
};

struct QpCase {
  std::string name;  ///< [A-Za-z0-9_]: used in test names
  Problem problem;
  SolverStatus expected = SolverStatus::optimal;  ///< optimal or infeasible
  Reference reference = Reference::certificate;
  VectorX x_ref;  ///< when reference != certificate
  double objective_ref = 0.0;
};

/// The conformance set: bounds only, unconstrained optimum feasible, equality-like rows
/// (lbA == ubA, lb == ub), degenerate vertices, redundant and duplicated rows, infeasible
/// problems, badly scaled rows, random small problems (enumerated), the realistic fixtures
/// (hard one frame, soft two frames with slacks, a 100-DoF chain), each optimal case also at
/// radians scale (g, b and bounds times 1e-3, so x* is 1e-3 times smaller).
std::vector<QpCase> qp_cases();

/// Brute-force reference for tiny problems (n <= 6): tries every set of constraint sides that
/// can be active together and returns the unique KKT point. Returns false if there is none
/// (the problem is infeasible, because KKT conditions are necessary for linear constraints).
bool enumerate_active_sets(const Problem& problem, VectorX& x, double& objective);

/// Largest violation of a row or bound at x, each relative to its own scale
/// |b| + ||a||_2 ||x||_2 (rows) or |b| + ||x||_inf (bounds), with a floor of 1e-300.
double relative_violation(const Problem& problem, const VectorX& x);

/// The KKT certificate of a claimed solution x. Constraint sides within `active_tol` (relative,
/// as in relative_violation) count as active; their multipliers are the non-negative least
/// squares solution of H x + g = sum_i u_i n_i (equality rows take both signs). Reports the
/// stationarity residual relative to ||Hx||+||g||, the duality gap f(x) - D(u) relative to the
/// objective's scale, and the primal violation.
struct KktReport {
  double primal = 0.0;  ///< relative_violation
  /// ||Hx + g - N u||_inf / (||H||_max ||x||_inf + ||g||_inf): relative to the size of the
  /// terms of Hx, not of Hx itself, which vanishes at an optimum with g = 0 (TAME) and would
  /// turn its rounding into a relative error of 1.
  double stationarity = 0.0;
  /// |f(x) - D(u)| / (|f(x)| + 0.5 ||H||_max ||x||_inf^2 + |g'x|), the same scale.
  double gap = 0.0;
  int active = 0;  ///< constraint sides found active
};
KktReport kkt_certificate(const Problem& problem, const VectorX& x, double active_tol = 1e-7);

/// Non-negative least squares min ||C u - c||, u >= 0 (Lawson and Hanson, algorithm NNLS).
VectorX nnls(const MatrixX& C, const VectorX& c);

/// Realistic fixture problems (the benchmark set). All lengths in metres, angles in radians.
/// `phase` varies the robot's configuration and the user's motion slowly and smoothly, so
/// consecutive phases 1e-3 apart are consecutive 1 kHz cycles.
///
/// Hard, one task frame: 7 dq, `hyperplanes` rows n_k' J_p dq <= eps - n_k'(p - p0) bounding a
/// ball, dq bounds +-1.5e-3 rad, cost ||J dq - dx_d||^2 + 1e-4 ||dq||^2.
Problem make_hard_one_frame(int hyperplanes, unsigned seed, double phase = 0.0);
/// Soft, two task frames (tool tip and shaft), `hyperplanes` rows per frame, each relaxed by
/// its own slack s_k in [0, s_up] with cost w_s^2 s_k^2: 7 + 2N variables, 2N rows.
Problem make_soft_two_frame(int hyperplanes, unsigned seed, double phase = 0.0);
/// Hard, one frame of a `dof`-joint chain, `rows` hyperplanes: dof variables.
Problem make_chain(int dof, int rows, unsigned seed, double phase = 0.0);

/// Copy of `p` with an empty `slacks` list, as a QP dump would read back.
Problem without_slack_links(const Problem& p);

}  // namespace vfkit::conformance
