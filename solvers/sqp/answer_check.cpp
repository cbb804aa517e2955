/// @file answer_check.cpp
/// The verification of the point SLSQP returns, which alone decides the `sqp` plugin's status:
/// the constraints active or violated at x, a feasibility restoration step, least-squares
/// (and non-negative least-squares) multipliers, the KKT residual, and a certificate of
/// infeasibility. README.md holds the derivation.

#include <algorithm>
#include <cmath>
#include <limits>

#include "sqp_solver.h"

namespace vfkit::sqp {

/// Fills V with the z-gradients (rows 0..n-1) and values (row n) of the constraints that
/// are active or violated at x (z = x / (sigma T)); returns the number of columns and the
/// largest violation in `violation`. False if the nonlinear constraints fail to evaluate.
bool SqpSolver::collect(const Problem& problem, const Eigen::Ref<const VectorX>& x, int& cols,
                        double& violation) noexcept {
  apply_t_inverse(x, y_);
  z_ = y_ / sigma_;
  cols = 0;
  violation = 0.0;
  const double active_tol = std::max(1e3 * params_.feasibility_tolerance, 1e-7);
  auto consider = [&](double value, bool equality, const auto& gradient, double distance) {
    violation = std::max(violation, equality ? std::abs(distance) : distance);
    if (equality || value >= -active_tol) {
      V_.col(cols).head(n_) = gradient;
      V_(n_, cols) = value;
      is_equality_[static_cast<std::size_t>(cols)] = equality ? 1 : 0;
      ++cols;
    }
  };
  for (int r = 0; r < m_ineq_lin_; ++r) {
    const double v = Gi_.row(r).dot(z_) - hi_[r];
    consider(v, false, Gi_.row(r).transpose(), v);
  }
  for (int r = 0; r < m_eq_; ++r) {
    const double v = Ge_.row(r).dot(z_) - he_[r];
    consider(v, true, Ge_.row(r).transpose(), v);
  }
  for (int i = 0; i < n_; ++i) {
    if (!decoupled_[static_cast<std::size_t>(i)]) continue;
    row_.setZero();
    row_[i] = 1.0;
    if (std::isfinite(lbz_[i]) && lbz_[i] == ubz_[i]) {
      consider(z_[i] - lbz_[i], true, row_, z_[i] - lbz_[i]);
      continue;
    }
    if (std::isfinite(ubz_[i])) consider(z_[i] - ubz_[i], false, row_, z_[i] - ubz_[i]);
    if (std::isfinite(lbz_[i])) consider(lbz_[i] - z_[i], false, -row_, lbz_[i] - z_[i]);
  }
  if (m_nl_ > 0) {
    if (!problem.nonlinear->evaluate(x, c_, dc_) || !c_.allFinite() || !dc_.allFinite()) {
      return false;
    }
    dcz_.noalias() = dc_ * T_;
    for (int j = 0; j < m_nl_; ++j) {
      const int before = cols;
      // The column is weighted as at the start (w_nl); the violation is the distance to the
      // linearised boundary at x itself, c / |grad_z c(x)|. The start's weight is not a
      // distance here: where it came from sqrt(2|c|) (a length in x, not in z) it would
      // understate violations by the problem's scale.
      // A slack counts at most kSlackDominance times dq's part of the gradient, as in
      // scale_slacks: a start where the row's dq-gradient vanished (a ball's centre) leaves
      // a nearly free slack unscaled, its z-gradient 1e4 times dq's, which would make a
      // violation the slack could fix look negligible. And it counts only for the part of c
      // it can take up before its cap: beyond that dq alone must move, and the violation
      // stays, for restore_feasibility to fix.
      const double v = w_nl_[j] * c_[j] / sigma_;
      double distance = v;
      if (c_[j] > 0.0) {
        const double dq_part = dcz_.row(j).head(n_dq_).norm();
        double gradient2 = dq_part * dq_part;
        double room = 0.0;  // how far the row's slack can still rise (c falls as much)
        for (int k = 0; k < problem.shape.n_slack; ++k) {
          const SlackLink& link = problem.slacks[static_cast<std::size_t>(k)];
          if (!link.nonlinear || link.row != j) continue;
          const int s = n_dq_ + k;
          const double slack_part = std::min(std::abs(dcz_(j, s)), kSlackDominance * dq_part);
          gradient2 += slack_part * slack_part;
          room += is_infinite(problem.ub[s]) ? std::numeric_limits<double>::infinity()
                                             : std::max(0.0, problem.ub[s] - x[s]);
        }
        // The slack's share (at most its room) along the whole gradient, the rest along dq.
        const double inf = std::numeric_limits<double>::infinity();
        const double gradient = std::sqrt(gradient2);
        const double share = std::min(room, c_[j]);
        distance = gradient > 0.0 ? share / (gradient * sigma_) : inf;
        if (c_[j] > share) distance += dq_part > 0.0 ? (c_[j] - share) / (dq_part * sigma_) : inf;
      }
      consider(v, false, (w_nl_[j] * dcz_.row(j)).transpose(), distance);
      nl_column_[static_cast<std::size_t>(j)] = cols > before ? before : -1;
    }
  }
  return true;
}

/// SLSQP may stop a hair outside a curved constraint (its line search accepts merit
/// decrease, not feasibility). Up to three Gauss-Newton steps, each the shortest z-step
/// that zeroes the violated constraints' linearisation and keeps the active ones, restore
/// feasibility; they move x by about the violation, so optimality is unaffected to first
/// order. Returns the violation reached.
double SqpSolver::restore_feasibility(const Problem& problem, Eigen::Ref<VectorX> x, int& cols,
                                      double violation) noexcept {
  for (int step = 0;
       step < 3 && violation * feasibility_scale_ > 0.1 * params_.feasibility_tolerance &&
       violation < 1e-3;
       ++step) {
    const int rank = orthogonalise(cols, n_);
    // R' y = b over the kept columns, b = -max(v, 0) (equalities: -v); d = Q y.
    for (int i = 0; i < rank; ++i) {
      const int k = pivots_[static_cast<std::size_t>(i)];
      const double v = V_(n_, k);
      double b = is_equality_[static_cast<std::size_t>(k)] ? -v : -std::max(v, 0.0);
      for (int j = 0; j < i; ++j) b -= R_(j, i) * rhs_[j];
      rhs_[i] = b / R_(i, i);
    }
    grad_z_.noalias() = Q_.topLeftCorner(n_, rank) * rhs_.head(rank);
    z_ += grad_z_;
    x.noalias() = T_ * z_;
    x *= sigma_;
    clamp_to_bounds(problem, x);
    if (!collect(problem, x, cols, violation)) return violation;
  }
  return violation;
}

/// Reports the outcome from an independent check of the returned point: feasibility of
/// every constraint and stationarity with least-squares multipliers on the active ones,
/// both in z (relative to the problem's scale).
SolverStatus SqpSolver::classify(const Problem& problem, Eigen::Ref<VectorX> x, nlopt_result result,
                                 double& kkt_residual) noexcept {
  if (numerical_failure_) {
    reason_ = "a function value or gradient was not finite";
    return SolverStatus::numerical_error;
  }
  int cols = 0;
  double violation = 0.0;
  if (!collect(problem, x, cols, violation)) return SolverStatus::numerical_error;
  violation = restore_feasibility(problem, x, cols, violation);
  if (numerical_failure_) return SolverStatus::numerical_error;
  // Objective gradient in z: T' (H x + g) / sigma.
  residual_.noalias() = problem.H * x;
  residual_ += problem.g;
  target_.head(n_).noalias() = T_.transpose() * residual_;
  target_.head(n_) /= sigma_;
  target_[n_] = 0.0;
  // Complementarity too: a constraint counted active within active_tol that is not quite
  // active may not carry a large multiplier. Two nearly parallel ones (a nearly free
  // slack's cap and its row, whose whole range in z is 1e-9 when the slack column is left
  // unscaled) could otherwise cancel with huge multipliers and supply any dq-gradient,
  // making a point that is not optimal pass the stationarity test.
  auto complementarity_of = [&]() {
    double c = 0.0;
    for (int k = 0; k < cols; ++k) {
      if (is_equality_[static_cast<std::size_t>(k)]) continue;
      c = std::max(c, lambda_[k] * std::max(0.0, -V_(n_, k)));
    }
    return c;
  };
  const double kkt = params_.kkt_tolerance;
  double stationarity = stationarity_residual(cols);
  double complementarity = complementarity_of();
  if (stationarity > kkt || complementarity > kkt) {
    // Clipping the least-squares multipliers at zero is not the sign-constrained fit at a
    // degenerate point (more active sides than the gradient needs); the fit itself is,
    // first over every near-active side, then over those active to feasibility_tolerance
    // only (the fit may lean on a side that is not quite active).
    bool accepted = false;
    for (const double max_slack :
         {std::numeric_limits<double>::infinity(), params_.feasibility_tolerance}) {
      const double fitted = nnls_multipliers(cols, max_slack);
      const double fitted_complementarity = complementarity_of();
      if (fitted <= kkt && fitted_complementarity <= kkt) {
        stationarity = fitted;
        complementarity = fitted_complementarity;
        accepted = true;
        break;
      }
    }
    if (!accepted) {  // report the least-squares multipliers' residuals
      stationarity = stationarity_residual(cols);
      complementarity = complementarity_of();
    }
  }
  // Multipliers in x units (lambda_x = lambda_z w sigma) for the next pass or cycle.
  for (int j = 0; j < m_nl_; ++j) {
    const int col = nl_column_[static_cast<std::size_t>(j)];
    lambda_nl_[j] = col >= 0 ? lambda_[col] * w_nl_[j] * sigma_ : 0.0;
  }
  // The z residual r maps to x units as sigma T^-T r.
  apply_t_inverse_transpose(grad_z_, residual_);
  kkt_residual = sigma_ * residual_.cwiseAbs().maxCoeff();

  const bool feasible = violation * feasibility_scale_ <= params_.feasibility_tolerance;
  const bool stationary =
      stationarity <= params_.kkt_tolerance && complementarity <= params_.kkt_tolerance;
  if (feasible && stationary) return SolverStatus::optimal;
  if (!feasible && infeasibility_certified(cols)) return SolverStatus::infeasible;
  reason_ = !feasible ? "SLSQP stopped at a point outside the constraints (beyond "
                        "feasibility_tolerance) without a proof of infeasibility"
            : stationarity > params_.kkt_tolerance
                ? "the KKT check failed: no sign-correct multipliers on the active "
                  "constraints fit the gradient to kkt_tolerance"
                : "the KKT check failed: a constraint counted active but not quite active "
                  "carries a large multiplier (complementarity)";
  if (capped_ || result == NLOPT_MAXEVAL_REACHED || result == NLOPT_MAXTIME_REACHED) {
    return SolverStatus::max_iterations;
  }
  return SolverStatus::numerical_error;
}

/// Least-squares multipliers for g + V lambda = 0 (g = target_, first n rows of the first
/// `cols` columns of V), inequality multipliers clipped at zero. Leaves the residual in
/// grad_z_ and returns its infinity norm.
double SqpSolver::stationarity_residual(int cols) noexcept {
  least_squares(cols, n_);
  grad_z_ = target_.head(n_);
  grad_z_.noalias() += V_.topLeftCorner(n_, cols) * lambda_.head(cols);
  return grad_z_.cwiseAbs().maxCoeff();
}

/// The multipliers of the sign-constrained fit min |target + V lambda|, lambda_k >= 0 on the
/// inequality columns, equality columns free: Lawson and Hanson's NNLS (algorithm 23.10)
/// with the equality columns always passive, each least-squares subproblem by Gram-Schmidt
/// on the passive columns. Inequality columns whose slack -v exceeds max_slack never enter.
/// Leaves lambda_ and the residual in grad_z_; returns |residual|_inf.
double SqpSolver::nnls_multipliers(int cols, double max_slack) noexcept {
  const int rows = n_;
  lambda_.head(cols).setZero();
  for (int k = 0; k < cols; ++k)
    in_set_[static_cast<std::size_t>(k)] = is_equality_[static_cast<std::size_t>(k)];
  auto residual = [&]() {
    grad_z_ = target_.head(rows);
    grad_z_.noalias() += V_.topLeftCorner(rows, cols) * lambda_.head(cols);
  };
  const double tol =
      1e2 * std::numeric_limits<double>::epsilon() * std::max(1.0, target_.head(rows).norm());
  bool fit = true;  // the passive set has to be fitted before the first dual test
  for (int outer = 0; outer < 3 * cols + 10; ++outer) {
    if (!fit) {
      residual();
      dual_.head(cols).noalias() = -V_.topLeftCorner(rows, cols).transpose() * grad_z_;
      int enter = -1;
      double best = tol;
      for (int k = 0; k < cols; ++k) {
        if (!in_set_[static_cast<std::size_t>(k)] && dual_[k] > best &&
            (is_equality_[static_cast<std::size_t>(k)] || -V_(n_, k) <= max_slack)) {
          best = dual_[k];
          enter = k;
        }
      }
      if (enter < 0) break;
      in_set_[static_cast<std::size_t>(enter)] = 1;
    }
    fit = false;
    for (int inner = 0; inner <= cols; ++inner) {
      subset_least_squares(cols, rows);
      double alpha = 1.0;
      bool feasible = true;
      for (int k = 0; k < cols; ++k) {
        if (!in_set_[static_cast<std::size_t>(k)] || is_equality_[static_cast<std::size_t>(k)] ||
            trial_[k] > 0.0)
          continue;
        feasible = false;
        const double denominator = lambda_[k] - trial_[k];
        alpha = std::min(alpha, denominator > 0.0 ? lambda_[k] / denominator : 0.0);
      }
      if (feasible) {
        for (int k = 0; k < cols; ++k)
          lambda_[k] = in_set_[static_cast<std::size_t>(k)] ? trial_[k] : 0.0;
        break;
      }
      for (int k = 0; k < cols; ++k) {
        if (!in_set_[static_cast<std::size_t>(k)]) continue;
        lambda_[k] += alpha * (trial_[k] - lambda_[k]);
        if (!is_equality_[static_cast<std::size_t>(k)] && lambda_[k] <= 0.0) {
          lambda_[k] = 0.0;
          in_set_[static_cast<std::size_t>(k)] = 0;
        }
      }
    }
  }
  residual();
  return grad_z_.cwiseAbs().maxCoeff();
}

/// Least squares min |target + V_P t| over the passive columns P (in_set_), by modified
/// Gram-Schmidt (a column dependent on earlier ones gets t = 0); t in trial_ per column.
void SqpSolver::subset_least_squares(int cols, int rows) noexcept {
  int rank = 0;
  trial_.head(cols).setZero();
  for (int k = 0; k < cols && rank < rows; ++k) {
    if (!in_set_[static_cast<std::size_t>(k)]) continue;
    auto q = Q_.col(rank).head(rows);
    q = V_.col(k).head(rows);
    const double original = q.norm();
    for (int pass = 0; pass < 2; ++pass) {
      for (int i = 0; i < rank; ++i) {
        const double r = Q_.col(i).head(rows).dot(q);
        R_(i, rank) = pass == 0 ? r : R_(i, rank) + r;
        q -= r * Q_.col(i).head(rows);
      }
    }
    const double remaining = q.norm();
    if (original == 0.0 || remaining <= 1e-10 * original) continue;
    R_(rank, rank) = remaining;
    q /= remaining;
    pivots_[static_cast<std::size_t>(rank)] = k;
    ++rank;
  }
  rhs_.head(rank).noalias() = -Q_.topLeftCorner(rows, rank).transpose() * target_.head(rows);
  for (int i = rank - 1; i >= 0; --i) {
    double s = rhs_[i];
    for (int j = i + 1; j < rank; ++j) s -= R_(i, j) * rhs_[j];
    rhs_[i] = s / R_(i, i);
  }
  for (int i = 0; i < rank; ++i) trial_[pivots_[static_cast<std::size_t>(i)]] = rhs_[i];
}

/// Modified Gram-Schmidt on the first `rows` rows of V's first `cols` columns into Q and
/// upper-triangular R; a column dependent on the earlier ones is skipped. pivots_[i] is the
/// column of V behind Q's column i. Returns the rank.
int SqpSolver::orthogonalise(int cols, int rows) noexcept {
  int rank = 0;
  for (int k = 0; k < cols && rank < rows; ++k) {
    Q_.col(rank).head(rows) = V_.col(k).head(rows);
    const double original = Q_.col(rank).head(rows).norm();
    for (int i = 0; i < rank; ++i) {
      const double r = Q_.col(i).head(rows).dot(Q_.col(rank).head(rows));
      R_(i, rank) = r;
      Q_.col(rank).head(rows) -= r * Q_.col(i).head(rows);
    }
    const double remaining = Q_.col(rank).head(rows).norm();
    if (original == 0.0 || remaining <= 1e-10 * original) continue;
    R_(rank, rank) = remaining;
    Q_.col(rank).head(rows) /= remaining;
    pivots_[static_cast<std::size_t>(rank)] = k;
    ++rank;
  }
  return rank;
}

/// lambda = argmin ||V(0:rows, 0:cols) lambda + target(0:rows)|| (dependent columns get
/// lambda = 0), then inequality multipliers clipped at zero.
void SqpSolver::least_squares(int cols, int rows) noexcept {
  const int rank = orthogonalise(cols, rows);
  rhs_.head(rank).noalias() = -Q_.topLeftCorner(rows, rank).transpose() * target_.head(rows);
  for (int i = rank - 1; i >= 0; --i) {
    double s = rhs_[i];
    for (int j = i + 1; j < rank; ++j) s -= R_(i, j) * rhs_[j];
    rhs_[i] = s / R_(i, i);
  }
  lambda_.head(cols).setZero();
  for (int i = 0; i < rank; ++i) lambda_[pivots_[static_cast<std::size_t>(i)]] = rhs_[i];
  for (int k = 0; k < cols; ++k) {
    if (!is_equality_[static_cast<std::size_t>(k)] && lambda_[k] < 0.0) lambda_[k] = 0.0;
  }
}

/// Farkas certificate for a point where SLSQP stopped infeasible: weights lambda >= 0 on
/// the active and violated constraints (values v, z-gradients a) with s = sum lambda v > 0
/// and r = sum lambda a small. Any step d satisfying the linearised constraints
/// v + a' d <= 0 would then have |d| >= s / |r|; above 1e6 (a million times the problem's
/// scale) the problem is reported infeasible. For convex constraints the linearisation
/// contains the feasible set, so this also proves the constraints themselves incompatible.
bool SqpSolver::infeasibility_certified(int cols) noexcept {
  if (cols == 0) return false;
  target_.setZero();
  target_[n_] = -1.0;  // aim at V lambda = [0; 1]
  least_squares(cols, n_ + 1);
  const double s = V_.row(n_).head(cols).dot(lambda_.head(cols));
  grad_z_.noalias() = V_.topLeftCorner(n_, cols) * lambda_.head(cols);
  const double r = grad_z_.norm();
  return s > 0.0 && r <= 1e-6 * s;
}

}  // namespace vfkit::sqp
