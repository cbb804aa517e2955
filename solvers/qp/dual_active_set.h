#pragma once
/// @file dual_active_set.h
/// Goldfarb-Idnani dual active-set method for small dense convex QPs
///
///     min 0.5 x'Hx + g'x   s.t.  lbA <= A x <= ubA,  lb <= x <= ub,
///
/// with H positive definite (the direct path) or only semidefinite (a penalty of the equalities
/// that makes it definite when the solution is unique, else proximal-point outer iterations
/// around the same method; see README.md), and
/// with the structure of vfkit's problems exploited (see README.md for the derivation):
///  - every constraint (a side of a row, a side of a bound) is normalised to unit length, so
///    violations, tolerances and step tests are relative and the same at 1e-3 (radians) scale
///    as at unit scale;
///  - simple bounds are never turned into rows: their normal is a unit vector, so J'n is a row
///    of J and their residual is one subtraction;
///  - separable variables (a column of A with at most one nonzero and no off-diagonal H entry:
///    the slacks of soft fixtures) are kept out of the factorisation. They enter the working
///    space only when a constraint involving them becomes active, so a soft problem with 7 dq,
///    32 slacks and 3 active rows works in 10 dimensions, not 39;
///  - warm start in two stages: first the previous call's active set is tried as it stands (a
///    "hot start": one equality-constrained solve through the Cholesky factor, accepted when its
///    multipliers are non-negative and every constraint holds, which is then the optimum); if
///    that fails, the set is re-added to the Goldfarb-Idnani working set as equalities, with a
///    cold fallback if the multipliers it yields are not dual feasible.
///
/// configure() allocates everything; solve() allocates nothing, on either path.

#include <vector>

#include "vfkit/sdk/params.h"
#include "vfkit/sdk/solver.h"

namespace vfkit::qp {

/// The numbering of constraint sides in the working set: row k's lower side is 2k, its upper
/// side 2k + 1; the bound of variable j follows the rows, 2m + 2j (lower) and 2m + 2j + 1
/// (upper). An upper side's normal is the negated row or unit vector, so every side reads
/// n'x >= b. One int per side, so is_active_ and the working set index arrays directly.
class ConstraintSides {
 public:
  explicit ConstraintSides(int m = 0) noexcept : first_bound_(2 * m) {}
  int count(int n) const noexcept { return first_bound_ + 2 * n; }
  bool is_row(int id) const noexcept { return id < first_bound_; }
  static int row(int id) noexcept { return id >> 1; }
  int variable(int id) const noexcept { return (id - first_bound_) >> 1; }
  static bool upper(int id) noexcept { return (id & 1) != 0; }
  /// +1 for a lower side, -1 for an upper side (its normal is the negated row).
  static double sign(int id) noexcept { return upper(id) ? -1.0 : 1.0; }
  static int row_side(int k, bool upper) noexcept { return 2 * k + (upper ? 1 : 0); }
  int bound_side(int j, bool upper) const noexcept {
    return first_bound_ + 2 * j + (upper ? 1 : 0);
  }

 private:
  int first_bound_;
};

/// The options of a solve, which are also the `qp` plugin's parameters (describe()).
struct DualActiveSetOptions {
  int max_iterations = 1000;      ///< active-set changes (additions + removals) per solve
  double tolerance = 1e-12;       ///< relative feasibility tolerance of a normalised constraint
  bool warm_start = true;         ///< start from the previous optimal active set
  bool exploit_structure = true;  ///< eliminate separable (slack) variables from the factorisation
  /// Largest dense block whose J = L^-T is formed explicitly; above it J = L^-T Q is kept as Q
  /// and L^-T applied by triangular solves, saving the n^3/3 flops of the inverse.
  int explicit_inverse_max = 48;
  /// In the range-space form, the active-set changes after which J = L^-T Q is formed in full
  /// and the solve continues explicitly, as a multiple of the dense variables (at least 16);
  /// negative: never. A range-space change costs two triangular solves and Gram-Schmidt
  /// against the active set, which outgrow the n^3/2 of forming J once many constraints enter.
  double explicit_after = 0.33;
  /// Most proximal-point outer iterations of one solve with a semidefinite H.
  int max_proximal_iterations = 1000;

  static void describe(ParamSchema<DualActiveSetOptions>& s) {
    s.add("max_iterations", &DualActiveSetOptions::max_iterations,
          {.unit = "1",
           .description = "most active-set changes (additions and removals) in one solve; "
                          "reaching it returns max_iterations",
           .min = 1,
           .max = 1e7});
    s.add("tolerance", &DualActiveSetOptions::tolerance,
          {.unit = "1",
           .description = "relative feasibility tolerance: a unit-normalised constraint counts "
                          "as violated when it is off by more than tolerance * (|b| + ||x||) "
                          "(plus the rounding floor 1e3 eps of the largest ||x|| on the "
                          "solve's path)",
           .min = 1e-15,
           .max = 1e-3});
    s.add("warm_start", &DualActiveSetOptions::warm_start,
          {.description = "start each solve from the previous optimal active set (falls back "
                          "to a cold start when that set is no longer dual feasible)"});
    s.add("exploit_structure", &DualActiveSetOptions::exploit_structure,
          {.description = "keep separable variables (slacks: one row, diagonal H) out of the "
                          "factorisation; false treats every variable as dense"});
    s.add("explicit_inverse_max", &DualActiveSetOptions::explicit_inverse_max,
          {.unit = "1",
           .description = "largest dense block (variables) for which J = L^-T is formed "
                          "explicitly; larger blocks keep J = L^-T Q as Q and apply L^-T by "
                          "triangular solves, saving the n^3/3 flops of the inverse",
           .min = 0,
           .max = 1e6});
    s.add("explicit_after", &DualActiveSetOptions::explicit_after,
          {.unit = "1",
           .description = "above explicit_inverse_max: the active-set changes, as a multiple "
                          "of the dense variables (at least 16), after which J = L^-T Q is "
                          "formed in full and the solve continues explicitly; negative: never",
           .min = -1,
           .max = 1e6});
    s.add("max_proximal_iterations", &DualActiveSetOptions::max_proximal_iterations,
          {.unit = "1",
           .description = "most proximal-point outer iterations of one solve when H is only "
                          "positive semidefinite (each a strictly convex solve on H + eps I, "
                          "eps = 1e-6 max H_ii); reaching it returns max_iterations",
           .min = 1,
           .max = 1e7});
  }
};

class DualActiveSet {
 public:
  explicit DualActiveSet(const DualActiveSetOptions& options = {}) : opt_(options) {}

  /// Sizes every buffer for n variables and m rows. May allocate.
  void configure(int n, int m);
  /// Solves the linear part of `problem` (shape must match configure). No allocation.
  SolveInfo solve(const Problem& problem, Eigen::Ref<VectorX> x) noexcept;
  /// Forgets the warm-start active set.
  void reset() noexcept { warm_count_ = 0; }

  /// Diagnostics of the last solve (for tests and benchmarks).
  int last_active_count() const noexcept { return q_; }
  int last_working_dimension() const noexcept { return neff_; }
  int last_dense_dimension() const noexcept { return nd_; }
  bool last_warm_started() const noexcept { return warm_used_; }
  /// The last solve was settled by the hot start (the previous active set was optimal).
  bool last_hot_started() const noexcept { return hot_used_; }
  /// Proximal-point outer iterations of the last solve (0: H was positive definite).
  int last_proximal_iterations() const noexcept { return prox_iterations_; }
  /// The equality penalty rho of the last solve (0: none; see README.md).
  double last_equality_penalty() const noexcept { return eq_rho_; }
  /// The proximal weight eps of the last solve (0: H was positive definite).
  double last_proximal_weight() const noexcept { return prox_eps_; }
  /// The variable whose Cholesky pivot was not positive in the last factorisation (-1: none).
  int last_failed_pivot() const noexcept {
    return failed_pivot_ >= 0 ? dense_idx_[failed_pivot_] : -1;
  }

 private:
  enum class Outcome { ok, infeasible, max_iterations, numerical_error };
  enum Kind : char { kNormal = 0, kEquality = 1, kSkip = 2 };
  /// factorise(): H_DD = L L' with every pivot well above rounding; a pivot that is not
  /// positive; a positive pivot at the rounding level of H (semidefinite to rounding).
  enum class Factor { ok, not_positive, rounding };

  // Problem set-up for this call.
  bool analyse(const Problem& p) noexcept;
  /// L_'s lower triangle = H_DD + h_shift_ I (the dense block, gathered unless it leads H),
  /// plus the equality penalty when eq_rho_ > 0; returns its largest |diagonal entry|.
  double load_dense_block(const Problem& p) noexcept;
  /// Adds eq_rho_ sum_k a_k a_k' over the penalised equalities to L_'s lower triangle (see
  /// eq_rho_); returns the largest diagonal entry after it.
  double add_equality_penalty() noexcept;
  /// Row k is in the penalty: an equality row without separable variables.
  bool penalised_row(int k) const noexcept {
    return row_kind_[k] == kEquality && row_sep_first_[k] < 0;
  }
  /// Chooses eq_rho_ and fills eq_g_ = g - eq_rho_ sum_k b_k a_k; false if no equality row or
  /// fixed bound can be penalised (every equality row holds a separable variable).
  bool prepare_equality_penalty(const Problem& p) noexcept;
  Factor factorise(const Problem& p) noexcept;
  void load_gradient(const VectorX& g) noexcept;
  void cold_start(const VectorX& g) noexcept;
  /// The hot start on the equalities plus, if `with_warm_set`, the previous active set.
  bool hot_start(const VectorX& g, bool with_warm_set) noexcept;
  bool hot_start_build(bool with_warm_set) noexcept;
  bool hot_start_solve(const VectorX& g) noexcept;
  /// Adds every equality row and fixed bound to the working set (the start of a cold path).
  Outcome add_equalities() noexcept;
  /// Adds the previous solve's inequalities admissible at the current point (after
  /// add_equalities), then drops those whose multiplier comes out negative beyond rounding
  /// (each with the minimiser's move to the smaller set), so the set is dual feasible; false
  /// only if a drop meets rounding trouble or max_iterations, and the cold path starts over.
  bool add_warm_set() noexcept;
  /// Drops inequalities with negative multipliers (the first q_eq positions are equalities)
  /// until the working set is dual feasible, moving x to the minimiser on the smaller set.
  bool restore_dual_feasibility(int q_eq) noexcept;
  /// The next proximal iteration from the last one's working set (only g has changed).
  Outcome continue_proximal(const VectorX& g) noexcept;
  Outcome active_set(const VectorX& g, bool warm) noexcept;
  void keep_active_set() noexcept;
  SolveInfo solve_proximal(const Problem& p, Eigen::Ref<VectorX> x, SolveInfo info) noexcept;
  double line_step(const Problem& p, const Eigen::Ref<const VectorX>& d,
                   const Eigen::Ref<const VectorX>& hd, double hmax, bool slow) const noexcept;
  bool warm_admissible(int id) const noexcept;
  bool working_normal(int id, Eigen::Ref<VectorX> v) noexcept;
  void clear_working_set() noexcept;

  // Constraint ids: rows 2k (lower side, normal +a) and 2k+1 (upper side, normal -a);
  // bounds 2m + 2j (lower) and 2m + 2j + 1 (upper).
  double value(int id) const noexcept;       ///< n'x of the normalised constraint
  double rhs(int id) const noexcept;         ///< its normalised right-hand side b (n'x >= b)
  void activate(int j) noexcept;             ///< brings separable variable j into the working space
  void compute_directions(int id) noexcept;  ///< d = J'n, z = J2 d2, r = R^-1 d1
  /// Leaves the range-space form: J = T [Q1 Q2] from Q1 (Q2 its orthogonal complement).
  void form_explicit_j() noexcept;
  bool exceeds_dependence(double d2sq, double dsq) const noexcept;
  void range_space_directions() noexcept;  ///< the same with J = T Q1 (implicit mode)
  double normal_dot_z(int id) const noexcept;
  /// Entry (k, i) of A's dense block, unnormalised (times row_scale_[k]: the normalised row).
  double dense_a(int k, int i) const noexcept { return ad_[i * ad_stride_ + k]; }
  void step_primal(double t) noexcept;
  void add_active(int id, double multiplier, bool equality) noexcept;
  void drop_active(int position) noexcept;
  void rotate_columns(int i, double c, double s) noexcept;
  void reflect_free_columns() noexcept;
  Outcome force_add(int id, bool equality) noexcept;
  Outcome iterate() noexcept;
  int most_violated(bool first_pass) noexcept;
  double x_norm() const noexcept;
  void scatter_x(Eigen::Ref<VectorX> x) const noexcept;
  double stationarity(const Problem& p, const Eigen::Ref<const VectorX>& x) noexcept;

  DualActiveSetOptions opt_;
  int n_ = 0, m_ = 0;
  int max_iter_ = 0;
  int explicit_at_ = 0;  // iterations_ at which the range-space form ends (explicit_after)
  int iterations_ = 0;
  const Problem* problem_ = nullptr;  // during solve()

  // Structure (per solve).
  int nd_ = 0;                      // dense variables
  std::vector<int> dense_idx_;      // nd_: original index of dense variable i
  std::vector<int> dense_pos_;      // n: position among dense variables or -1
  std::vector<int> sep_row_;        // n: row of a separable variable (-1: none or dense)
  std::vector<int> row_sep_first_;  // m: first separable variable in a row (-1: none)
  std::vector<int> sep_next_;       // n: next separable variable in the same row
  VectorX sep_coef_;                // n: normalised coefficient of a separable variable
  VectorX sep_h_;                   // n: H(j,j) of a separable variable
  VectorX sep_sqrt_;                // n: sqrt(H(j,j)), the scale of its working coordinate
  std::vector<int> sep_list_;       // the separable variables
  int n_sep_ = 0;
  std::vector<int> pending_;  // separable variables outside their bounds at the start
  int n_pending_ = 0;
  int equality_count_ = 0;         // equality rows and fixed variables (analyse())
  int equality_rows_ = 0;          // equality rows alone
  bool dense_prefix_ = true;       // dense variables are exactly 0..nd_-1
  bool separable_suffix_ = false;  // ... and the separable ones exactly nd_..n_-1

  // Rows: A's dense block unnormalised (ad_), normalised by row_scale_ where it is read.
  MatrixX Ad_;                    // m x nd: the dense block gathered, when not A's first columns
  const double* ad_ = nullptr;    // the dense block: A's data (dense_prefix_) or Ad_'s
  Eigen::Index ad_stride_ = 0;    // its column stride
  VectorX ak_;                    // n: a normalised row of the dense block (T'n when implicit_)
  VectorX row_scale_;             // m: 1/||row|| (0 for an empty row)
  std::vector<char> row_kind_;    // m: Kind of each row
  std::vector<char> bound_kind_;  // n: Kind of each variable's bounds
  VectorX lbt_, ubt_;  // n: bounds as scanned, widened by tolerance * |bound| (infinite if fixed)
  VectorX row_value_;  // m
  VectorX lts_, uts_;  // m: normalised bounds -+ tolerance * |bound| as scanned (infinite for
                       // equality and empty rows and infinite sides)

  // Factorisation and GI state.
  MatrixX L_;            // n x n: Cholesky factor of H_DD (lower)
  MatrixX J_;            // n x n: J = L^-T Q over the working coordinates
  MatrixX R_;            // n x n: upper triangular
  VectorX r_inv_diag_;   // n: 1 / R(i, i) for i < q_ (add_active(), drop_active())
  MatrixX scratch_;      // n x n: J = L^-T of the dense block, as cold_start() starts from it
  VectorX inv_diag_;     // nd: 1 / L(i, i), so substitutions multiply
  double jscale_ = 0.0;  // max 1 / L(i, i): the size of J = L^-T, the scale of its rounding
  double jscale_squared_ = 0.0;  // jscale_^2, or -1 where squares of its size leave the range
  VectorX gd_, xd_;              // dense gradient and iterate (nd)
  VectorX x_;                    // n: iterate in original indexing (separable entries live here)
  VectorX d_, z_, r_, u_, grad_;
  VectorX reflected_;      // n: J2 v, the product of add_active()'s reflection
  int neff_ = 0;           // working dimension
  std::vector<int> wmap_;  // n: working coordinate of a separable variable (-1: not in)
  std::vector<int> wvar_;  // n: original variable of a working coordinate
  int q_ = 0;
  ConstraintSides sides_;  // decodes the ids in act_id_, warm_ids_ and is_active_
  std::vector<int> act_id_;
  std::vector<char> act_eq_;
  std::vector<char> is_active_;  // 2m + 2n
  double ztn_ = 0.0;
  double d2norm_ = 0.0;  // |d2| of the last compute_directions() (implicit mode)
  // Largest |x| along this solve's path (its start, the forced additions, every scan): the
  // scale of the rounding in x, so kDependence x_peak_ is the floor of a meaningful violation.
  double x_peak_ = 0.0;
  bool dependent_ = false;
  bool implicit_ = false;       // J_ holds Q and L^-T is applied on the fly
  bool inverse_ready_ = false;  // scratch_ holds L^-T for this solve

  // Equality penalty (H semidefinite, definite on the null space of the equalities): the
  // problem min 0.5 x'Hx + g'x + 0.5 rho sum_k (a_k'x - b_k)^2 over the same constraints has the
  // same objective on the feasible set, so the same solution and multipliers, and its Hessian
  // H + rho A_E'A_E is definite. The sum runs over the equality rows without separable variables
  // (normalised, a_k unit) and the fixed dense variables; rho = max_i H_ii (1 if H_DD = 0), so the
  // penalty has H's scale. 0 when not in use.
  double eq_rho_ = 0.0;
  VectorX eq_g_;  // n: the penalised gradient g - rho sum_k b_k a_k

  // Proximal path (semidefinite H): the subproblem min 0.5 x'(H + eps I)x + (g - eps x_k)'x
  // over the same constraints is the problem itself with h_shift_ = eps (analyse() and
  // factorise() add it to H's diagonal) and the gradient prox_g_.
  double h_shift_ = 0.0;
  VectorX prox_g_;  // n: g - eps x_k
  VectorX xk_;      // n: the proximal centre x_k
  VectorX xnext_;   // n: the outer iterate x_k+1
  VectorX hd_;      // n: H (x_k+1 - x_k), the curvature of the step
  VectorX dg_;      // n: the change of the proximal gradient g - eps x_k between iterations
  double prox_eps_ = 0.0;
  int failed_pivot_ = -1;      // dense position of the Cholesky pivot that was not positive
  double failed_value_ = 0.0;  // its value (the Schur complement before the square root)
  char reason_[256] = {};      // a reason with numbers, valid until the next solve
  int prox_iterations_ = 0;
  bool hot_valid_ = false;  // J_'s first q_ columns and R_ hold the hot start's V and chol(G)

  // Warm start.
  std::vector<int> warm_ids_;
  int warm_count_ = 0;
  bool warm_used_ = false;
  bool hot_used_ = false;
};

}  // namespace vfkit::qp
