/// @file sqp.cpp
/// The `sqp` plugin's set-up of a solve and NLopt's callbacks (sqp_solver.h has the class,
/// answer_check.cpp the verification of the answer). README.md holds the derivation; the
/// comments here say why the code is shaped as it is.

#include <time.h>  // clock_gettime, CLOCK_THREAD_CPUTIME_ID (POSIX)

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "sqp_solver.h"

namespace vfkit::sqp {

SqpSolver::SqpSolver(const SqpParams& params) : params_(params) {
  if (params_.preconditioning == "cholesky") {
    mode_ = Preconditioning::cholesky;
  } else if (params_.preconditioning == "diagonal") {
    mode_ = Preconditioning::diagonal;
  } else if (params_.preconditioning == "none") {
    mode_ = Preconditioning::none;
  } else {
    throw InputError("preconditioning", "expected one of: cholesky, diagonal, none; got \"" +
                                            params_.preconditioning + "\"");
  }
  if (params_.time_cap_clock != "cpu" && params_.time_cap_clock != "wall") {
    throw InputError("time_cap_clock",
                     "expected one of: cpu, wall; got \"" + params_.time_cap_clock + "\"");
  }
  cpu_clock_ = params_.time_cap_clock == "cpu";
}

void SqpSolver::do_configure(const ProblemShape& shape) {
  n_ = shape.n();
  n_dq_ = shape.n_dq;
  m_lin_ = shape.m_linear;
  m_nl_ = shape.m_nonlinear;
  const int n = n_;
  const int max_rows = 2 * (m_lin_ + n);
  T_.setIdentity(n, n);
  col_scale_.setOnes(n);
  scaled_.setZero(n);
  Hz_.setZero(n, n);
  W_.setZero(n, n);
  dc_plus_.setZero(m_nl_, n);
  lambda_nl_.setZero(m_nl_);
  nl_column_.assign(static_cast<std::size_t>(m_nl_), -1);
  // Sizes the factorisation by computing one (Eigen's LLT(n) leaves its info member
  // uninitialised, and moving that object reads it: UBSan's invalid enum load).
  llt_.compute(MatrixX::Identity(n, n));
  decoupled_.assign(static_cast<std::size_t>(n), 1);
  gz_.setZero(n);
  y_.setZero(n);
  z_.setZero(n);
  last_z_.setZero(n);
  lbz_.setZero(n);
  ubz_.setZero(n);
  x_eval_.setZero(n);
  row_.setZero(n);
  Gi_.setZero(std::max(max_rows, 1), n);
  hi_.setZero(std::max(max_rows, 1));
  Ge_.setZero(std::max(max_rows, 1), n);
  he_.setZero(std::max(max_rows, 1));
  c_.setZero(m_nl_);
  dc_.setZero(m_nl_, n);
  dcz_.setZero(m_nl_, n);
  w_nl_.setZero(m_nl_);
  // Least-squares multipliers: at most one column per constraint side and bound side.
  // Row n of V holds the constraint values (used by the infeasibility certificate).
  const int max_cols = std::max(max_rows + m_nl_ + 2 * n, 1);
  V_.setZero(n + 1, max_cols);
  Q_.setZero(n + 1, max_cols);
  R_.setZero(max_cols, max_cols);
  lambda_.setZero(max_cols);
  rhs_.setZero(max_cols);
  target_.setZero(n + 1);
  is_equality_.assign(static_cast<std::size_t>(max_cols), 0);
  pivots_.assign(static_cast<std::size_t>(max_cols), 0);
  in_set_.assign(static_cast<std::size_t>(max_cols), 0);
  trial_.setZero(max_cols);
  dual_.setZero(max_cols);
  grad_z_.setZero(n);
  residual_.setZero(n);
  added_ineq_ = -1;
  added_eq_ = -1;
  warm_ = false;

  opt_.reset();
  if (n == 0) return;
  opt_.reset(nlopt_create(NLOPT_LD_SLSQP, static_cast<unsigned>(n)));
  if (!opt_) throw InputError("", "NLopt could not create an SLSQP optimiser");
  // Every tolerance below is in the scaled variables z (unit-sized, see README), so it is
  // set once here and holds for every problem scale.
  nlopt_set_min_objective(opt_.get(), &SqpSolver::objective_callback, this);
  // No test on f: near a constrained minimum f changes by the square of the step, so it
  // stagnates in double precision once the step is below about 1e-8 and would stop SLSQP
  // there. Convergence is the step (xtol) and, independently, the KKT check after the run.
  nlopt_set_ftol_rel(opt_.get(), 0.0);
  nlopt_set_ftol_abs(opt_.get(), 0.0);
  nlopt_set_xtol_rel(opt_.get(), params_.tolerance);
  nlopt_set_xtol_abs1(opt_.get(), params_.tolerance);
  // Line-search evaluations are capped too (a safety net; the iteration cap is enforced in
  // the objective callback, where the major iterations are counted).
  max_iterations_ = params_.max_iterations > 0 ? params_.max_iterations : 100 + 10 * n;
  nlopt_set_maxeval(opt_.get(), 20 * max_iterations_ + 20);
  // NLopt's own time test is on the wall clock: only in wall mode (0 disables it).
  nlopt_set_maxtime(opt_.get(), cpu_clock_ ? 0.0 : params_.max_time);  // 0: none
}

SolveInfo SqpSolver::do_solve(const Problem& problem, Eigen::Ref<VectorX> x) noexcept {
  SolveInfo info;
  problem_ = &problem;
  numerical_failure_ = false;
  capped_ = false;
  reason_ = nullptr;
  iterations_done_ = 0;
  start_ = std::chrono::steady_clock::now();
  if (cpu_clock_) cpu_start_ = thread_cpu_seconds();

  if (n_ == 0) {
    info.status = trivial_status(problem);
    return info;
  }
  // A warm start (the last cycle's x and multipliers, and the change of variables built from
  // them) can lead SLSQP to a point where the KKT check fails on every pass while a start from
  // dq = 0 converges (at degenerate vertices of the nonlinear form): that failure is retried
  // once cold, within the same iteration and time caps.
  for (bool cold = !(params_.warm_start && warm_);; cold = true) {
    if (!start_point(problem, x, cold)) {
      info.status = SolverStatus::numerical_error;
      info.reason = "a slack's optimal value was not finite";
      return info;
    }
    info.status = run_passes(problem, x, info.kkt_residual);
    if (cold || info.status != SolverStatus::numerical_error || numerical_failure_ || capped_) {
      break;
    }
    reason_ = nullptr;
  }
  info.iterations = iterations_done_;
  if (info.status != SolverStatus::optimal) info.reason = reason_;
  warm_ = true;
  return info;
}

// The start of a solve: x as given (a warm start) or dq = 0 and no multipliers (`cold`), within
// the bounds, with each slack at its optimal value. False if a slack's value is not finite.
bool SqpSolver::start_point(const Problem& problem, Eigen::Ref<VectorX> x, bool cold) noexcept {
  if (cold) {
    x.head(n_dq_).setZero();
    lambda_nl_.setZero();
  }
  clamp_to_bounds(problem, x);
  set_optimal_slacks(problem, x);
  return !numerical_failure_;
}

// Each pass runs SLSQP from x with the change of variables built from the best estimate of the
// Lagrangian's Hessian; a pass whose result fails the KKT check is followed by one that starts
// there with the multipliers it revealed (README: passes).
SolverStatus SqpSolver::run_passes(const Problem& problem, Eigen::Ref<VectorX> x,
                                   double& kkt_residual) noexcept {
  SolverStatus status = SolverStatus::numerical_error;
  for (int pass = 0; pass < params_.max_passes; ++pass) {
    status = run_pass(problem, x, kkt_residual);
    if (status != SolverStatus::numerical_error || numerical_failure_ || capped_) break;
  }
  return status;
}

SolverStatus SqpSolver::run_pass(const Problem& problem, Eigen::Ref<VectorX> x,
                                 double& kkt_residual) noexcept {
  if (!build_transform(problem, x)) {
    reason_ = "the change of variables could not be built (a non-finite curvature)";
    return SolverStatus::numerical_error;
  }
  // y = T^-1 x, the variables in which the objective's curvature is (about) the identity.
  apply_t_inverse(x, y_);
  gz_.noalias() = T_.transpose() * problem.g;
  if (!build_rows(problem)) return SolverStatus::infeasible;
  if (!scale_nonlinear(problem, x)) {
    reason_ = "a nonlinear constraint's value or gradient was not finite";
    return SolverStatus::numerical_error;
  }
  sigma_ = std::max(step_length(problem), y_.norm());
  sigma_ = std::max(sigma_, initial_violation());
  // The result is judged against the problem's size with each slack in its unscaled
  // Cholesky coordinate (D y): a slack column shrunk by d (scale_slacks) has y_s = y0_s / d,
  // which says nothing about that size: a tiny d (a later pass at a slack whose row has no
  // dq-gradient left) would inflate sigma, and loosen the feasibility test by as much.
  // SLSQP itself keeps sigma.
  const double size = std::max(std::max(step_length(problem), y_.cwiseProduct(col_scale_).norm()),
                               initial_violation());
  feasibility_scale_ = size > 0.0 && std::isfinite(size) ? std::max(1.0, sigma_ / size) : 1.0;
  if (!std::isfinite(sigma_) || sigma_ < 1e-150) sigma_ = 1.0;
  finish_scaling();
  if (m_eq_ > n_) {  // SLSQP takes at most n equalities
    reason_ = "more equality constraints than variables (SLSQP takes at most n)";
    return SolverStatus::invalid_input;
  }
  update_constraint_layout();

  z_ = y_ / sigma_;
  z_ = z_.cwiseMax(lbz_).cwiseMin(ubz_);
  nlopt_set_lower_bounds(opt_.get(), lbz_.data());
  nlopt_set_upper_bounds(opt_.get(), ubz_.data());
  pass_gradients_ = 0;
  double f_min = 0.0;
  const nlopt_result result = nlopt_optimize(opt_.get(), z_.data(), &f_min);
  iterations_done_ += std::max(0, pass_gradients_ - 1);
  if (pass_gradients_ > 0) z_ = last_z_;

  // Back to x; coupled bounds were rows, satisfied to the feasibility tolerance: clamp them.
  x.noalias() = T_ * z_;
  x *= sigma_;
  clamp_to_bounds(problem, x);
  return classify(problem, x, result, kkt_residual);
}

SolverStatus SqpSolver::trivial_status(const Problem& problem) noexcept {
  // No variables: feasible iff every linear row admits 0 (nonlinear rows cannot be
  // evaluated meaningfully without variables and are rejected as invalid).
  for (Eigen::Index r = 0; r < problem.lbA.size(); ++r) {
    if (problem.lbA[r] > 0.0 || problem.ubA[r] < 0.0) return SolverStatus::infeasible;
  }
  return problem.shape.m_nonlinear > 0 ? SolverStatus::invalid_input : SolverStatus::optimal;
}

void SqpSolver::clamp_to_bounds(const Problem& problem, Eigen::Ref<VectorX> x) noexcept {
  x = x.cwiseMax(problem.lb).cwiseMin(problem.ub);
}

/// Each slack appears in one row and its own diagonal entry of H, so its optimum for a
/// given dq is the row's residual (the smallest value making the row hold) or the slack's
/// own unconstrained minimiser, whichever is larger, clamped to its bounds.
void SqpSolver::set_optimal_slacks(const Problem& problem, Eigen::Ref<VectorX> x) noexcept {
  if (problem.slacks.empty()) return;
  bool have_c = false;
  for (int k = 0; k < problem.shape.n_slack; ++k) {
    const SlackLink& link = problem.slacks[static_cast<std::size_t>(k)];
    const int v = n_dq_ + k;
    double low = -std::numeric_limits<double>::infinity();
    double high = std::numeric_limits<double>::infinity();
    if (link.nonlinear && link.row >= 0 && link.row < m_nl_) {
      if (!have_c) {
        if (!problem.nonlinear->evaluate(x, c_, dc_) || !c_.allFinite() || !dc_.allFinite()) {
          numerical_failure_ = true;
          return;
        }
        have_c = true;
      }
      const double a = dc_(link.row, v);
      // c + a (s' - s) <= 0
      if (a < 0.0) low = x[v] - c_[link.row] / a;
      if (a > 0.0) high = x[v] - c_[link.row] / a;
    } else if (!link.nonlinear && link.row >= 0 && link.row < m_lin_) {
      const double a = problem.A(link.row, v);
      if (a == 0.0) continue;
      const double rest = problem.A.row(link.row).dot(x) - a * x[v];
      double s1 = is_infinite(problem.lbA[link.row])
                      ? -std::copysign(std::numeric_limits<double>::infinity(), a)
                      : (problem.lbA[link.row] - rest) / a;
      double s2 = is_infinite(problem.ubA[link.row])
                      ? std::copysign(std::numeric_limits<double>::infinity(), a)
                      : (problem.ubA[link.row] - rest) / a;
      low = std::min(s1, s2);
      high = std::max(s1, s2);
    } else {
      continue;
    }
    const double h = problem.H(v, v);
    double s = h > 0.0 ? -problem.g[v] / h : (problem.g[v] >= 0.0 ? low : high);
    if (!std::isfinite(s)) s = x[v];
    if (low <= high) s = std::clamp(s, low, high);
    x[v] = std::clamp(s, problem.lb[v], problem.ub[v]);
    if (link.nonlinear) have_c = false;  // c depends on the slack just changed
  }
}

/// T with x = T y: the objective in y is 0.5 y' Hz y + gz' y with Hz = T' H T. cholesky:
/// T = L^-T with L L' = W = H + sum_j lambda_j Hess c_j (the Lagrangian's Hessian at the
/// latest multipliers, constraint Hessians by central differences of their gradients), so
/// SLSQP's initial quasi-Newton matrix (the identity in z) is W itself.
bool SqpSolver::build_transform(const Problem& problem,
                                const Eigen::Ref<const VectorX>& x) noexcept {
  const int n = n_;
  mode_used_ = mode_;
  bool curved = false;
  if (mode_used_ == Preconditioning::cholesky) {
    W_ = problem.H;
    if (m_nl_ > 0 && lambda_nl_.maxCoeff() > 0.0) {
      if (!add_constraint_curvature(problem, x)) return false;
      curved = true;
    }
    bool ok = factor_into_t();
    if (!ok && curved) {  // a non-convex constraint: precondition with H alone
      W_ = problem.H;
      curved = false;
      ok = factor_into_t();
    }
    if (!ok) mode_used_ = Preconditioning::diagonal;  // H only semi-definite
  }
  if (mode_used_ == Preconditioning::diagonal) {
    T_.setZero();
    for (int i = 0; i < n; ++i) {
      const double h = problem.H(i, i);
      T_(i, i) = h > 0.0 ? 1.0 / std::sqrt(h) : 1.0;
    }
  } else if (mode_used_ == Preconditioning::none) {
    T_.setIdentity();
  }
  const bool rescaled = scale_slacks(problem, x);
  hz_identity_ = mode_used_ == Preconditioning::cholesky && !curved && !rescaled;
  if (!hz_identity_) {
    W_.noalias() = problem.H * T_;
    Hz_.noalias() = T_.transpose() * W_;
  }
  for (int i = 0; i < n; ++i) {
    bool alone = true;
    for (int j = 0; j < n && alone; ++j) alone = j == i || T_(i, j) == 0.0;
    decoupled_[static_cast<std::size_t>(i)] = alone ? 1 : 0;
  }
  return true;
}

/// Shrinks the column of T of every slack whose row it would otherwise dominate (README:
/// "Slack scaling"). A slack's column of T is its own (its block of H is diagonal and no
/// constraint is curved in it), so T = T0 D with D = diag(col_scale_). In the Cholesky
/// variables a slack moves by 1/sqrt(H_ss) per unit of z; a nearly free slack (tiny H_ss,
/// e.g. w_s = 1e-3 on a slack in m^2: H_ss = 2e-6) then moves its row thousands of times
/// more than dq does, the row's unit normal in z is the slack's axis to within 2e-5, the
/// multipliers are ~5e4 and the row's dq-part sits below every tolerance; at the vertex
/// "slack at its cap, row active" SLSQP and the KKT check then disagree. The column is
/// scaled down until the slack moves the row as much as dq does, when it exceeds that by
/// more than kSlackDominance. Returns true if some column was scaled.
bool SqpSolver::scale_slacks(const Problem& problem, const Eigen::Ref<const VectorX>& x) noexcept {
  col_scale_.setOnes();
  if (problem.slacks.empty() || mode_used_ == Preconditioning::none) return false;
  bool have_dc = false;
  bool any = false;
  for (int k = 0; k < problem.shape.n_slack; ++k) {
    const SlackLink& link = problem.slacks[static_cast<std::size_t>(k)];
    const int v = n_dq_ + k;
    if (link.nonlinear && link.row >= 0 && link.row < m_nl_) {
      if (!have_dc) {
        if (!problem.nonlinear->evaluate(x, c_, dc_) || !dc_.allFinite()) return any;
        dcz_.noalias() = dc_ * T_;
        have_dc = true;
      }
      row_ = dcz_.row(link.row).transpose();
    } else if (!link.nonlinear && link.row >= 0 && link.row < m_lin_) {
      row_.noalias() = T_.transpose() * problem.A.row(link.row).transpose();
    } else {
      continue;
    }
    const double dq_part = row_.head(n_dq_).norm();
    const double slack_part = std::abs(row_[v]);
    if (!(dq_part > 0.0) || !std::isfinite(slack_part) || slack_part <= kSlackDominance * dq_part) {
      continue;
    }
    col_scale_[v] = dq_part / slack_part;
    T_.col(v) *= col_scale_[v];
    if (link.nonlinear) dcz_.col(v) *= col_scale_[v];
    any = true;
  }
  return any;
}

/// LLT of W_ into T = L^-T; false if W_ is not safely positive definite.
bool SqpSolver::factor_into_t() noexcept {
  llt_.compute(W_);
  if (llt_.info() != Eigen::Success) return false;
  const auto& l = llt_.matrixLLT();
  const double d_max = l.diagonal().cwiseAbs().maxCoeff();
  if (!(l.diagonal().minCoeff() > 1e-12 * d_max)) return false;
  T_.setIdentity();
  llt_.matrixU().solveInPlace(T_);  // T = U^-1 = L^-T, upper triangular
  return T_.allFinite();
}

/// W_ += sum_j lambda_j Hess c_j(x), each column by a central difference of the gradients.
bool SqpSolver::add_constraint_curvature(const Problem& problem,
                                         const Eigen::Ref<const VectorX>& x) noexcept {
  const double h = 1e-4 * std::max(x.cwiseAbs().maxCoeff(), 1e-4);
  for (int k = 0; k < n_; ++k) {
    x_eval_ = x;
    x_eval_[k] += h;
    if (!problem.nonlinear->evaluate(x_eval_, c_, dc_plus_)) return false;
    x_eval_[k] = x[k] - h;
    if (!problem.nonlinear->evaluate(x_eval_, c_, dc_)) return false;
    // column k of Hess c_j = (grad c_j(x + h e_k) - grad c_j(x - h e_k)) / 2h
    row_.noalias() = (dc_plus_ - dc_).transpose() * lambda_nl_;
    W_.col(k) += row_ / (2.0 * h);
  }
  if (!W_.allFinite()) return false;
  for (int j = 0; j < n_; ++j) {
    for (int i = 0; i < j; ++i) W_(i, j) = W_(j, i) = 0.5 * (W_(i, j) + W_(j, i));
  }
  return true;
}

/// out = T^-1 v.
void SqpSolver::apply_t_inverse(const Eigen::Ref<const VectorX>& v, VectorX& out) const noexcept {
  if (mode_used_ == Preconditioning::cholesky) {
    out.noalias() = llt_.matrixU() * v;
    out.array() /= col_scale_.array();  // T = U^-1 D
  } else {
    out = v.cwiseQuotient(T_.diagonal());
  }
}

/// out = T^-T v (maps a z-space gradient, times sigma, back to x-space units).
void SqpSolver::apply_t_inverse_transpose(const Eigen::Ref<const VectorX>& v,
                                          VectorX& out) const noexcept {
  if (mode_used_ == Preconditioning::cholesky) {
    scaled_ = v.cwiseQuotient(col_scale_);  // T^-T = L D^-1
    out.noalias() = llt_.matrixL() * scaled_;
  } else {
    out = v.cwiseQuotient(T_.diagonal());
  }
}

/// Adds the row a' x within [lo, hi] (already mapped to y: row_ = T' a) to the scaled rows.
/// Rows are normalised to unit length in y; sigma is applied later (finish_scaling).
bool SqpSolver::add_row(double lo, double hi) noexcept {
  const double norm = row_.norm();
  const bool lo_inf = is_infinite(lo);
  const bool hi_inf = is_infinite(hi);
  if (lo_inf && hi_inf) return true;
  if (norm == 0.0 || !std::isfinite(norm)) {
    // A zero row reads 0 within [lo, hi]; if that fails no x can satisfy it.
    return (lo_inf || lo <= 0.0) && (hi_inf || hi >= 0.0);
  }
  if (!lo_inf && !hi_inf && lo == hi) {
    Ge_.row(m_eq_) = row_ / norm;
    he_[m_eq_] = hi / norm;
    ++m_eq_;
    return true;
  }
  if (!hi_inf) {
    Gi_.row(m_ineq_lin_) = row_ / norm;
    hi_[m_ineq_lin_] = hi / norm;
    ++m_ineq_lin_;
  }
  if (!lo_inf) {
    Gi_.row(m_ineq_lin_) = -row_ / norm;
    hi_[m_ineq_lin_] = -lo / norm;
    ++m_ineq_lin_;
  }
  return true;
}

/// Linear rows and the bounds of coupled variables as rows over y; bounds of decoupled
/// variables stay simple bounds (in y). Returns false if a zero row is infeasible.
bool SqpSolver::build_rows(const Problem& problem) noexcept {
  m_ineq_lin_ = 0;
  m_eq_ = 0;
  for (int r = 0; r < m_lin_; ++r) {
    row_.noalias() = T_.transpose() * problem.A.row(r).transpose();
    if (!add_row(problem.lbA[r], problem.ubA[r])) return false;
  }
  const double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n_; ++i) {
    if (decoupled_[static_cast<std::size_t>(i)]) {
      const double t = T_(i, i);
      lbz_[i] = is_infinite(problem.lb[i]) ? -inf : problem.lb[i] / t;
      ubz_[i] = is_infinite(problem.ub[i]) ? inf : problem.ub[i] / t;
    } else {
      lbz_[i] = -inf;
      ubz_[i] = inf;
      row_ = T_.row(i).transpose();
      if (!add_row(problem.lb[i], problem.ub[i])) return false;
    }
  }
  return true;
}

/// Weights making each nonlinear constraint a distance in y near the start point.
bool SqpSolver::scale_nonlinear(const Problem& problem,
                                const Eigen::Ref<const VectorX>& x) noexcept {
  if (m_nl_ == 0) return true;
  if (!problem.nonlinear->evaluate(x, c_, dc_) || !c_.allFinite() || !dc_.allFinite()) {
    return false;
  }
  dcz_.noalias() = dc_ * T_;
  for (int j = 0; j < m_nl_; ++j) {
    // At the centre of a ball constraint the gradient vanishes; sqrt(2|c|) is then the
    // gradient length a quadratic constraint has on its boundary.
    const double scale = std::max(dcz_.row(j).norm(), std::sqrt(2.0 * std::abs(c_[j])));
    w_nl_[j] = scale > 0.0 && std::isfinite(scale) ? 1.0 / scale : 1.0;
  }
  return true;
}

/// The length of the unconstrained step in y: |gz| where the objective's curvature in y is
/// (about) the identity (cholesky, diagonal). Without a change of variables (none) |g| is a
/// gradient, not a length (at x = 1e-3 y it is 1e3 times too large, and every tolerance in z
/// with it): the step is then estimated coordinate-wise as |g_i / H_ii|.
double SqpSolver::step_length(const Problem& problem) const noexcept {
  if (mode_used_ != Preconditioning::none) return gz_.norm();
  double sum = 0.0;
  for (int i = 0; i < n_; ++i) {
    const double h = problem.H(i, i);
    const double step = h > 0.0 ? problem.g[i] / h : problem.g[i];
    sum += step * step;
  }
  return std::sqrt(sum);
}

/// Largest violation at the start point, as a distance in y.
double SqpSolver::initial_violation() const noexcept {
  double worst = 0.0;
  for (int r = 0; r < m_ineq_lin_; ++r) worst = std::max(worst, Gi_.row(r).dot(y_) - hi_[r]);
  for (int r = 0; r < m_eq_; ++r) worst = std::max(worst, std::abs(Ge_.row(r).dot(y_) - he_[r]));
  for (int j = 0; j < m_nl_; ++j) worst = std::max(worst, w_nl_[j] * c_[j]);
  return std::isfinite(worst) ? worst : 0.0;
}

/// Applies sigma: z = y / sigma, so the unconstrained step and the start have length <= 1.
void SqpSolver::finish_scaling() noexcept {
  const double s = sigma_;
  hi_.head(m_ineq_lin_) /= s;
  he_.head(m_eq_) /= s;
  gz_ /= s;
  lbz_ /= s;
  ubz_ /= s;
}

/// NLopt fixes a constraint's dimension and tolerances when it is added; they are re-added
/// only when the number of finite row sides changes (never in a controller's steady state).
void SqpSolver::update_constraint_layout() noexcept {
  const int m_ineq = m_ineq_lin_ + m_nl_;
  if (m_ineq != added_ineq_) {
    nlopt_remove_inequality_constraints(opt_.get());
    if (m_ineq > 0) {
      // NLopt tests convergence only at points it deems feasible: a tenth of the
      // tolerance the result is checked against.
      tol_ineq_.assign(static_cast<std::size_t>(m_ineq), 0.1 * params_.feasibility_tolerance);
      nlopt_add_inequality_mconstraint(opt_.get(), static_cast<unsigned>(m_ineq),
                                       &SqpSolver::inequality_callback, this, tol_ineq_.data());
    }
    added_ineq_ = m_ineq;
  }
  if (m_eq_ != added_eq_) {
    nlopt_remove_equality_constraints(opt_.get());
    if (m_eq_ > 0) {
      tol_eq_.assign(static_cast<std::size_t>(m_eq_), 0.1 * params_.feasibility_tolerance);
      nlopt_add_equality_mconstraint(opt_.get(), static_cast<unsigned>(m_eq_),
                                     &SqpSolver::equality_callback, this, tol_eq_.data());
    }
    added_eq_ = m_eq_;
  }
}

/// The solving thread's CPU time (s); a system call (about 0.3-2 us), so it is read only
/// at the start of a solve and once the wall clock, which bounds it, exceeds the cap.
double SqpSolver::thread_cpu_seconds() noexcept {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0.0;
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// True once the solve has used max_time: wall time (wall mode), or CPU time of this thread
/// (cpu mode; CPU time never exceeds wall time, so the cheap wall clock is read first).
bool SqpSolver::out_of_time() const noexcept {
  if (params_.max_time == 0.0) return false;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (!(wall > params_.max_time)) return false;
  return !cpu_clock_ || thread_cpu_seconds() - cpu_start_ > params_.max_time;
}

double SqpSolver::objective_callback(unsigned n, const double* z, double* grad, void* data) {
  return static_cast<SqpSolver*>(data)->objective(n, z, grad);
}

void SqpSolver::inequality_callback(unsigned m, double* result, unsigned n, const double* z,
                                    double* grad, void* data) {
  static_cast<SqpSolver*>(data)->inequality(m, result, n, z, grad);
}

void SqpSolver::equality_callback(unsigned m, double* result, unsigned n, const double* z,
                                  double* grad, void* data) {
  static_cast<SqpSolver*>(data)->equality(m, result, n, z, grad);
}

double SqpSolver::objective(unsigned n, const double* z_ptr, double* grad) noexcept {
  const Eigen::Map<const VectorX> z(z_ptr, n);
  double f = 0.0;
  if (hz_identity_) {
    f = 0.5 * z.squaredNorm() + gz_.dot(z);
    if (grad) Eigen::Map<VectorX>(grad, n) = z + gz_;
  } else {
    residual_.noalias() = Hz_ * z;
    f = 0.5 * z.dot(residual_) + gz_.dot(z);
    if (grad) Eigen::Map<VectorX>(grad, n) = residual_ + gz_;
  }
  if (grad) {
    // A gradient is requested at each new SQP iterate (the end of a line search). The
    // last one is the answer: NLopt would return the lowest f among points feasible to
    // the tolerance, which favours points slightly outside the constraints.
    ++pass_gradients_;
    last_z_ = z;
  }
  // The first gradient of a pass is its start point; each further one ends an iteration.
  const bool out_of_iterations = iterations_done_ + pass_gradients_ - 1 >= max_iterations_;
  if (out_of_iterations || out_of_time()) {
    capped_ = true;
    reason_ = out_of_iterations ? "the SLSQP iteration cap (max_iterations) was reached"
                                : "the time cap (max_time) was reached";
    nlopt_force_stop(opt_.get());
  }
  return f;
}

void SqpSolver::inequality(unsigned m, double* result, unsigned n, const double* z_ptr,
                           double* grad) noexcept {
  const Eigen::Map<const VectorX> z(z_ptr, n);
  Eigen::Map<VectorX> out(result, m);
  const int ml = m_ineq_lin_;
  if (ml > 0) out.head(ml).noalias() = Gi_.topRows(ml) * z;
  out.head(ml) -= hi_.head(ml);
  Eigen::Map<RowMajorMatrix> jac(grad, grad ? m : 0, grad ? n : 0);
  if (grad && ml > 0) jac.topRows(ml) = Gi_.topRows(ml);
  if (m_nl_ == 0) return;
  x_eval_.noalias() = T_ * z;
  x_eval_ *= sigma_;
  if (!problem_->nonlinear->evaluate(x_eval_, c_, dc_) || !c_.allFinite() || !dc_.allFinite()) {
    numerical_failure_ = true;
    out.tail(m_nl_).setConstant(std::numeric_limits<double>::quiet_NaN());
    nlopt_force_stop(opt_.get());
    return;
  }
  out.tail(m_nl_) = w_nl_.cwiseProduct(c_) / sigma_;
  if (grad) {
    dcz_.noalias() = dc_ * T_;
    jac.bottomRows(m_nl_) = w_nl_.asDiagonal() * dcz_;
  }
}

void SqpSolver::equality(unsigned m, double* result, unsigned n, const double* z_ptr,
                         double* grad) noexcept {
  const Eigen::Map<const VectorX> z(z_ptr, n);
  Eigen::Map<VectorX> out(result, m);
  out.noalias() = Ge_.topRows(m_eq_) * z;
  out -= he_.head(m_eq_);
  if (grad) Eigen::Map<RowMajorMatrix>(grad, m, n) = Ge_.topRows(m_eq_);
}

}  // namespace vfkit::sqp

VFKIT_SOLVER_PLUGIN(vfkit::sqp::SqpSolver, vfkit::sqp::SqpParams,
                    "Nonlinear form by NLopt's SLSQP (sequential least-squares QP), warm-started")
