#pragma once
// Nonlinear test problems with known answers, and an independent KKT check, shared by the
// tests of the nonlinear solvers (sqp, ipopt). Header-only; test code, may allocate.

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include <Eigen/QR>

#include "vfkit/sdk/problem.h"

namespace vfkit::testing {

/// One ball constraint 0.5 ||x(0:d) - center||^2 <= 0.5 radius^2 (+ slack_coefficient *
/// x[slack] on the left when slack >= 0), d = center.size().
struct Ball {
  VectorX center;
  double radius = 1.0;
  int slack = -1;
  double slack_coefficient = -1.0;
};

/// c_j(x) = 0.5 ||x(0:d) - c_j||^2 - 0.5 r_j^2 + a_j x[s_j].
class BallConstraints final : public NonlinearConstraints {
 public:
  explicit BallConstraints(std::vector<Ball> balls) : balls_(std::move(balls)) {}
  bool evaluate(const Eigen::Ref<const VectorX>& x, Eigen::Ref<VectorX> c,
                Eigen::Ref<MatrixX> dc_dx) const noexcept override {
    ++evaluations_;
    dc_dx.setZero();
    for (std::size_t j = 0; j < balls_.size(); ++j) {
      const Ball& b = balls_[j];
      const Eigen::Index d = b.center.size();
      const auto e = x.head(d) - b.center;
      const auto r = static_cast<Eigen::Index>(j);
      c[r] = 0.5 * e.squaredNorm() - 0.5 * b.radius * b.radius;
      dc_dx.row(r).head(d) = e.transpose();
      if (b.slack >= 0) {
        c[r] += b.slack_coefficient * x[b.slack];
        dc_dx(r, b.slack) = b.slack_coefficient;
      }
    }
    return c.allFinite() && dc_dx.allFinite() && !fail_;
  }
  const std::vector<Ball>& balls() const { return balls_; }
  void set_failure(bool fail) { fail_ = fail; }
  long evaluations() const { return evaluations_; }

 private:
  std::vector<Ball> balls_;
  bool fail_ = false;
  mutable long evaluations_ = 0;
};

/// min 0.5 ||x - p||^2 (H = I, g = -p) over n free variables, no rows.
inline Problem projection_problem(const VectorX& p, int n_slack = 0, int m_linear = 0,
                                  int m_nonlinear = 0) {
  Problem problem;
  ProblemShape shape;
  shape.n_dq = static_cast<int>(p.size());
  shape.n_slack = n_slack;
  shape.m_linear = m_linear;
  shape.m_nonlinear = m_nonlinear;
  problem.resize(shape);
  problem.H.topLeftCorner(p.size(), p.size()).setIdentity();
  problem.g.head(p.size()) = -p;
  return problem;
}

/// Projection of p onto the ball (center, r).
inline VectorX project_on_ball(const VectorX& p, const VectorX& center, double r) {
  const VectorX d = p - center;
  const double norm = d.norm();
  if (norm <= r) return p;
  return center + r * d / norm;
}

/// Result of an independent KKT check at x.
struct KktReport {
  double stationarity = 0.0;     ///< |grad f + sum lambda grad c|_inf / scale
  double min_multiplier = 0.0;   ///< smallest inequality multiplier / scale (>= 0 at a KKT point)
  double complementarity = 0.0;  ///< max |lambda_i c_i| / (scale * |x|) over the active set
  double violation = 0.0;        ///< largest relative violation (see below)
  int active = 0;
};

/// Checks the KKT conditions of `problem` at x with multipliers computed here, by least
/// squares (column-pivoting QR) on the constraints active within `active_tol` (relative).
/// Violations are relative: a linear row's or bound's by max(|bound|, |a| |x|, 1e-300);
/// a nonlinear constraint's as its first-order distance c / |grad c| over max(|x|, 1e-300).
inline KktReport check_kkt(const Problem& problem, const VectorX& x, double active_tol = 1e-7) {
  const int n = problem.shape.n();
  KktReport report;
  std::vector<VectorX> gradients;
  std::vector<double> values;  // relative constraint values (<= 0 feasible)
  const double x_norm = std::max(x.norm(), 1e-300);
  auto add = [&](const VectorX& gradient, double value, double scale) {
    const double rel = value / std::max(scale, 1e-300);
    report.violation = std::max(report.violation, rel);
    if (rel >= -active_tol) {
      gradients.push_back(gradient);
      values.push_back(value);
    }
  };
  for (int i = 0; i < n; ++i) {
    VectorX e = VectorX::Zero(n);
    e[i] = 1.0;
    const double scale_i = std::max(std::abs(x[i]), x_norm);
    if (std::abs(problem.ub[i]) < kInfinity) add(e, x[i] - problem.ub[i], scale_i);
    if (std::abs(problem.lb[i]) < kInfinity) add(-e, problem.lb[i] - x[i], scale_i);
  }
  for (int r = 0; r < problem.shape.m_linear; ++r) {
    const VectorX a = problem.A.row(r).transpose();
    const double ax = a.dot(x);
    const double scale = std::max(a.norm() * x_norm, 1e-300);
    if (std::abs(problem.ubA[r]) < kInfinity) add(a, ax - problem.ubA[r], scale);
    if (std::abs(problem.lbA[r]) < kInfinity) add(-a, problem.lbA[r] - ax, scale);
  }
  if (problem.shape.m_nonlinear > 0) {
    VectorX c(problem.shape.m_nonlinear);
    MatrixX dc(problem.shape.m_nonlinear, n);
    problem.nonlinear->evaluate(x, c, dc);
    for (int j = 0; j < problem.shape.m_nonlinear; ++j) {
      const VectorX gj = dc.row(j).transpose();
      add(gj, c[j], std::max(gj.norm(), 1e-300) * x_norm);
    }
  }
  const VectorX grad_f = problem.H * x + problem.g;
  const double scale = std::max({grad_f.cwiseAbs().maxCoeff(), problem.g.cwiseAbs().maxCoeff(),
                                 (problem.H * x).cwiseAbs().maxCoeff(), 1e-300});
  report.active = static_cast<int>(gradients.size());
  VectorX residual = grad_f;
  if (!gradients.empty()) {
    MatrixX G(n, static_cast<Eigen::Index>(gradients.size()));
    for (std::size_t k = 0; k < gradients.size(); ++k) {
      G.col(static_cast<Eigen::Index>(k)) = gradients[k];
    }
    const VectorX lambda = G.colPivHouseholderQr().solve(-grad_f);
    residual += G * lambda;
    report.min_multiplier = lambda.minCoeff() / scale;
    for (std::size_t k = 0; k < gradients.size(); ++k) {
      report.complementarity =
          std::max(report.complementarity,
                   std::abs(lambda[static_cast<Eigen::Index>(k)] * values[k]) / (scale * x_norm));
    }
  }
  report.stationarity = residual.cwiseAbs().maxCoeff() / scale;
  return report;
}

inline VectorX random_vector(std::mt19937& rng, int n, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  VectorX v(n);
  for (int i = 0; i < n; ++i) v[i] = scale * u(rng);
  return v;
}

/// Candidates for the projection of p on {ball 1} and {ball 2}: p, each ball's projection, and
/// the closest point of the circle where the two spheres meet; the answer is the feasible
/// candidate nearest to p (the projection on a convex set lies on one of these faces).
inline VectorX project_on_two_balls(const VectorX& p, const Ball& a, const Ball& b) {
  auto inside = [](const VectorX& x, const Ball& ball) {
    return (x - ball.center).norm() <= ball.radius * (1.0 + 1e-12);
  };
  std::vector<VectorX> candidates = {p, project_on_ball(p, a.center, a.radius),
                                     project_on_ball(p, b.center, b.radius)};
  const VectorX axis = b.center - a.center;
  const double d = axis.norm();
  const VectorX u = axis / d;
  const double t = (d * d + a.radius * a.radius - b.radius * b.radius) / (2.0 * d);
  const double rho2 = a.radius * a.radius - t * t;
  if (rho2 > 0.0) {
    const VectorX m = a.center + t * u;
    VectorX w = p - m;
    w -= w.dot(u) * u;
    if (w.norm() > 0.0) candidates.push_back(m + std::sqrt(rho2) * w / w.norm());
  }
  VectorX best;
  double best_distance = std::numeric_limits<double>::infinity();
  for (const VectorX& c : candidates) {
    if (inside(c, a) && inside(c, b) && (c - p).norm() < best_distance) {
      best = c;
      best_distance = (c - p).norm();
    }
  }
  return best;
}

// Soft ball: min 0.5 |x - p|^2 + 0.5 w s^2 s.t. 0.5 |x - c|^2 <= 0.5 r^2 + s, 0 <= s <= s_max.
// By symmetry x = c + t u on the ray to p; t solves the 1-D problem
// min 0.5 (d - t)^2 + 0.5 w (0.5 (t^2 - r^2))^2 over r <= t <= sqrt(r^2 + 2 s_max).
inline double soft_ball_radius(double d, double r, double w, double s_max) {
  const double t_max = std::sqrt(r * r + 2.0 * s_max);
  auto derivative = [&](double t) { return -(d - t) + w * 0.5 * (t * t - r * r) * t; };
  double lo = r, hi = std::min(d, t_max);
  if (d <= r) return d;
  if (derivative(hi) <= 0.0) return hi;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (derivative(mid) > 0.0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

// A random strictly convex objective (H = M'M + I) with a ball, rows and bounds: KKT at the
// returned point with independently computed multipliers.
struct RandomProblem {
  Problem problem;
  std::unique_ptr<BallConstraints> balls;
};

inline RandomProblem random_problem(std::mt19937& rng, int n, double scale) {
  RandomProblem out;
  const MatrixX M = MatrixX::NullaryExpr(n, n, [&] { return random_vector(rng, 1, 1.0)[0]; });
  Ball ball{random_vector(rng, n, 0.3 * scale), 0.6 * scale};
  out.balls = std::make_unique<BallConstraints>(std::vector<Ball>{ball});
  Problem& p = out.problem;
  p = projection_problem(VectorX::Zero(n), 0, 2, 1);
  p.H = M.transpose() * M + MatrixX::Identity(n, n);
  p.g = random_vector(rng, n, 2.0 * scale);
  p.A = MatrixX::NullaryExpr(2, n, [&] { return random_vector(rng, 1, 1.0)[0]; });
  // Rows through points inside the ball so the feasible set is never empty.
  for (int r = 0; r < 2; ++r) p.ubA[r] = p.A.row(r).dot(ball.center) + 0.2 * scale;
  p.lbA[1] = p.A.row(1).dot(ball.center) - 0.3 * scale;
  for (int i = 0; i < n; ++i) {
    p.lb[i] = ball.center[i] - 0.4 * scale;
    p.ub[i] = ball.center[i] + 0.45 * scale;
  }
  p.nonlinear = out.balls.get();
  return out;
}

}  // namespace vfkit::testing
