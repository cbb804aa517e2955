#include "nlp_oracle.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/QR>

namespace vfkit::fuzz {
namespace {

// One constraint side g(y) <= 0 at a point: value, gradient, its distance form (for the
// activity test) and, for a ball, its index (its Hessian C'C enters the Lagrangian's).
struct Side {
  VectorX a;
  double value = 0.0;
  double distance = 0.0;
  int ball = -1;
};

void add_linear(std::vector<Side>& sides, const VectorX& a, double value) {
  Side s;
  s.a = a;
  s.value = value;
  const double norm = a.norm();
  s.distance = norm > 0.0 ? value / norm : value;
  sides.push_back(std::move(s));
}

// Every finite side at y: bounds, row sides (an equality as two sides), nonlinear constraints.
std::vector<Side> sides_at(const NlpInstance& p, const Eigen::Ref<const VectorX>& y) {
  std::vector<Side> sides;
  const int n = p.n;
  for (int i = 0; i < n; ++i) {
    VectorX e = VectorX::Zero(n);
    e[i] = 1.0;
    add_linear(sides, e, y[i] - p.ub[i]);
    add_linear(sides, -e, p.lb[i] - y[i]);
  }
  for (int r = 0; r < p.m; ++r) {
    const VectorX a = p.A.row(r).transpose();
    const double v = a.dot(y);
    if (std::isfinite(p.ubA[r])) add_linear(sides, a, v - p.ubA[r]);
    if (std::isfinite(p.lbA[r])) add_linear(sides, -a, p.lbA[r] - v);
  }
  for (std::size_t j = 0; j < p.nl.size(); ++j) {
    const NlConstraint& c = p.nl[j];
    Side s;
    s.value = nl_value(p, c, y, &s.a);
    if (c.ball) {
      const double sigma = c.slack >= 0 ? y[c.slack] : 0.0;
      const VectorX e = c.C * y.head(p.n_dq) + c.e;
      s.distance = e.norm() - std::sqrt(std::max(0.0, c.r * c.r + 2.0 * sigma));
      s.ball = static_cast<int>(j);
    } else {
      const double norm = s.a.norm();
      s.distance = norm > 0.0 ? s.value / norm : s.value;
    }
    sides.push_back(std::move(s));
  }
  return sides;
}

// Least squares over the columns marked passive (minimum norm if they are dependent).
VectorX solve_passive(const MatrixX& E, const VectorX& f, const std::vector<char>& passive) {
  const int k = static_cast<int>(E.cols());
  std::vector<int> cols;
  for (int j = 0; j < k; ++j) {
    if (passive[static_cast<std::size_t>(j)]) cols.push_back(j);
  }
  MatrixX Ep(E.rows(), static_cast<Eigen::Index>(cols.size()));
  for (std::size_t i = 0; i < cols.size(); ++i)
    Ep.col(static_cast<Eigen::Index>(i)) = E.col(cols[i]);
  const VectorX zp = Ep.completeOrthogonalDecomposition().solve(f);
  VectorX z = VectorX::Zero(k);
  for (std::size_t i = 0; i < cols.size(); ++i) z[cols[i]] = zp[static_cast<Eigen::Index>(i)];
  return z;
}

}  // namespace

double nlp_objective(const NlpInstance& p, const Eigen::Ref<const VectorX>& y) {
  return 0.5 * y.dot(p.H * y) + p.g.dot(y);
}

double nl_value(const NlpInstance& p, const NlConstraint& c, const Eigen::Ref<const VectorX>& y,
                VectorX* gradient) {
  const auto dq = y.head(p.n_dq);
  const double sigma = c.slack >= 0 ? y[c.slack] : 0.0;
  double v = 0.0;
  if (gradient != nullptr) gradient->setZero(p.n);
  if (c.ball) {
    const VectorX e = c.C * dq + c.e;
    v = 0.5 * (e.squaredNorm() - c.r * c.r) - sigma;
    if (gradient != nullptr) gradient->head(p.n_dq) = c.C.transpose() * e;
  } else {
    v = c.C.row(0).dot(dq) - c.r - sigma;
    if (gradient != nullptr) gradient->head(p.n_dq) = c.C.row(0).transpose();
  }
  if (gradient != nullptr && c.slack >= 0) (*gradient)[c.slack] = -1.0;
  return v;
}

double nlp_violation(const NlpInstance& p, const Eigen::Ref<const VectorX>& y) {
  double worst = 0.0;
  for (int i = 0; i < p.n; ++i) worst = std::max({worst, p.lb[i] - y[i], y[i] - p.ub[i]});
  for (int r = 0; r < p.m; ++r) {
    const double norm = p.A.row(r).norm();
    const double v = p.A.row(r).dot(y);
    const double d = norm > 0.0 ? norm : 1.0;
    if (std::isfinite(p.ubA[r])) worst = std::max(worst, (v - p.ubA[r]) / d);
    if (std::isfinite(p.lbA[r])) worst = std::max(worst, (p.lbA[r] - v) / d);
  }
  const std::vector<Side> sides = sides_at(p, y);
  for (std::size_t j = 0; j < p.nl.size(); ++j) {
    worst = std::max(worst, sides[sides.size() - p.nl.size() + j].distance);
  }
  return std::isnan(worst) ? std::numeric_limits<double>::infinity() : worst;
}

VectorX nnls(const MatrixX& E, const VectorX& f) {
  const int k = static_cast<int>(E.cols());
  VectorX x = VectorX::Zero(k);
  if (k == 0) return x;
  std::vector<char> passive(static_cast<std::size_t>(k), 0);
  const double tol = 1e-13 * std::max(1.0, E.cwiseAbs().maxCoeff()) * std::max(1.0, f.norm()) * k;
  const int cap = 3 * k + 10;
  int blocked = -1;  // a column that left at once (dependent): not re-added immediately
  for (int outer = 0; outer < cap; ++outer) {
    const VectorX w = E.transpose() * (f - E * x);
    int t = -1;
    double best = tol;
    for (int j = 0; j < k; ++j) {
      if (!passive[static_cast<std::size_t>(j)] && j != blocked && w[j] > best) {
        best = w[j];
        t = j;
      }
    }
    if (t < 0) break;
    passive[static_cast<std::size_t>(t)] = 1;
    blocked = -1;
    for (int inner = 0; inner < cap; ++inner) {
      const VectorX z = solve_passive(E, f, passive);
      bool positive = true;
      double alpha = 1.0;
      for (int j = 0; j < k; ++j) {
        if (passive[static_cast<std::size_t>(j)] && z[j] <= 0.0) {
          positive = false;
          const double denom = x[j] - z[j];
          alpha = std::min(alpha, denom > 0.0 ? x[j] / denom : 0.0);
        }
      }
      if (positive) {
        x = z;
        break;
      }
      x += alpha * (z - x);
      for (int j = 0; j < k; ++j) {
        if (passive[static_cast<std::size_t>(j)] && x[j] <= 1e-300) {
          passive[static_cast<std::size_t>(j)] = 0;
          x[j] = 0.0;
          if (j == t) blocked = t;
        }
      }
    }
  }
  return x.cwiseMax(0.0);
}

OptimalityCertificate certify_optimal(const NlpInstance& p, const Eigen::Ref<const VectorX>& y) {
  const VectorX grad = p.H * y + p.g;
  const std::vector<Side> sides = sides_at(p, y);
  OptimalityCertificate best;
  best.gap = std::numeric_limits<double>::infinity();
  const double size = 1.0 + y.lpNorm<Eigen::Infinity>();
  const double f_scale = 1.0 + std::abs(nlp_objective(p, y)) + grad.norm() * (1.0 + y.norm());
  // Multipliers by least squares in the metric of H^-1 (H = L L'): min |L^-1 (grad f + E mu)|.
  // W >= H, so the gap's quadratic term 0.5 r'W^-1 r is at most 0.5 |L^-1 r|^2, the quantity
  // minimised; in plain Euclidean least squares a residual of 1e-9 along a nearly free slack
  // (H_ss = 1e-12) would cost 1e-6 of gap.
  const Eigen::LLT<MatrixX> h_llt(p.H);
  const auto L = h_llt.matrixL();
  const VectorX grad_h = L.solve(grad);
  for (const double threshold : {1e-10, 1e-8, 1e-6, 1e-4}) {
    std::vector<int> active;
    for (std::size_t i = 0; i < sides.size(); ++i) {
      if (sides[i].distance >= -threshold * size && sides[i].a.norm() > 0.0) {
        active.push_back(static_cast<int>(i));
      }
    }
    const int k = static_cast<int>(active.size());
    MatrixX E(p.n, k);
    VectorX norms(k);
    for (int i = 0; i < k; ++i) {
      const Side& s = sides[static_cast<std::size_t>(active[static_cast<std::size_t>(i)])];
      E.col(i) = L.solve(s.a);
      norms[i] = E.col(i).norm();
      E.col(i) /= norms[i];
    }
    const VectorX mu = nnls(E, -grad_h);
    // The Lagrangian f + sum lambda c: Hessian W = H + sum_balls lambda C'C, gradient at y r.
    MatrixX W = p.H;
    VectorX r = grad;
    double comp = 0.0;
    for (int i = 0; i < k; ++i) {
      const Side& s = sides[static_cast<std::size_t>(active[static_cast<std::size_t>(i)])];
      const double lambda = mu[i] / norms[i];
      if (lambda == 0.0) continue;
      r += lambda * s.a;
      comp -= lambda * s.value;
      if (s.ball >= 0) {
        const MatrixX& C = p.nl[static_cast<std::size_t>(s.ball)].C;
        W.topLeftCorner(p.n_dq, p.n_dq) += lambda * C.transpose() * C;
      }
    }
    // min over y' of the quadratic L = L(y) - 0.5 r' W^-1 r, so f(y) - d = comp + 0.5 r'W^-1 r.
    const Eigen::LLT<MatrixX> llt(W);
    if (llt.info() != Eigen::Success) continue;
    const double gap = comp + 0.5 * r.dot(llt.solve(r));
    if (gap < best.gap) {
      best.gap = gap;
      best.complementarity = comp;
      best.stationarity = L.solve(r).norm();
      best.active = k;
    }
  }
  best.scale = f_scale;
  return best;
}

bool certify_infeasible(const NlpInstance& p, const Eigen::Ref<const VectorX>& y0, double* margin) {
  if (margin != nullptr) *margin = -std::numeric_limits<double>::infinity();
  const int n = p.n;
  VectorX D(n);  // the largest |y_k - y0_k| over the box
  for (int i = 0; i < n; ++i) D[i] = std::max({p.ub[i] - y0[i], y0[i] - p.lb[i], 0.0});
  const std::vector<Side> sides = sides_at(p, y0);
  std::vector<int> used;
  for (std::size_t i = 0; i < sides.size(); ++i) {
    if (sides[i].a.norm() > 0.0) {
      used.push_back(static_cast<int>(i));
    } else if (sides[i].value > 0.0) {  // a constant side already violated: 0 <= -v fails
      if (margin != nullptr) *margin = 1.0;
      return true;
    }
  }
  const int k = static_cast<int>(used.size());
  MatrixX E(n + 1, k);
  VectorX norms(k);
  for (int i = 0; i < k; ++i) {
    const Side& s = sides[static_cast<std::size_t>(used[static_cast<std::size_t>(i)])];
    norms[i] = s.a.norm();
    E.col(i).head(n) = D.cwiseProduct(s.a) / norms[i];
    E(n, i) = s.value / norms[i];
  }
  VectorX target = VectorX::Zero(n + 1);
  target[n] = 1.0;
  const VectorX mu = nnls(E, target);
  double s = 0.0, size = 0.0;
  VectorX r = VectorX::Zero(n);
  for (int i = 0; i < k; ++i) {
    const Side& side = sides[static_cast<std::size_t>(used[static_cast<std::size_t>(i)])];
    const double lambda = mu[i] / norms[i];
    s += lambda * side.value;
    size += std::abs(lambda * side.value);
    r += lambda * side.a;
  }
  const double spread = r.cwiseAbs().dot(D);
  const double bound = s - spread;
  if (margin != nullptr) *margin = size > 0.0 ? bound / size : -1.0;
  // Rounding in s and r is about 1e-15 of the terms; demand more than that.
  return bound > 1e-12 * (size + spread);
}

namespace {

NlpInstance ball_problem(int n_dq, bool with_slack) {
  NlpInstance p;
  p.n_dq = n_dq;
  p.n = n_dq + (with_slack ? 1 : 0);
  p.m = 0;
  p.H = MatrixX::Identity(p.n, p.n);
  p.g = VectorX::Zero(p.n);
  p.A.resize(0, p.n);
  p.lbA.resize(0);
  p.ubA.resize(0);
  p.lb = VectorX::Constant(p.n, -4.0);
  p.ub = VectorX::Constant(p.n, 4.0);
  NlConstraint c;
  c.C = MatrixX::Identity(n_dq, n_dq);
  c.e = VectorX::Zero(n_dq);
  c.r = 1.0;
  if (with_slack) {
    c.slack = n_dq;
    p.lb[n_dq] = 0.0;
    p.ub[n_dq] = 10.0;
    p.slacks.push_back(SlackLink{0, true});
  }
  p.nl.push_back(c);
  p.var_scale = VectorX::Ones(p.n);
  return p;
}

bool expect(bool ok, const char* what) {
  if (!ok) std::fprintf(stderr, "nlp oracle self-test failed: %s\n", what);
  return ok;
}

bool accepted(const NlpInstance& p, const VectorX& y) {
  const OptimalityCertificate c = certify_optimal(p, y);
  return nlp_violation(p, y) <= 1e-12 && c.gap <= 1e-12 * c.scale;
}

bool rejected(const NlpInstance& p, const VectorX& y) {
  const OptimalityCertificate c = certify_optimal(p, y);
  return nlp_violation(p, y) > 1e-6 || c.gap > 1e-5 * c.scale;
}

}  // namespace

bool self_test() {
  bool ok = true;
  // 1. min 0.5 |y - q|^2 over the unit ball (a linear pull -q on y): y* = q / |q|.
  {
    NlpInstance p = ball_problem(2, false);
    const VectorX q = (VectorX(2) << 3.0, 4.0).finished();
    p.g = -q;
    p.nl[0].e = (VectorX(2) << 0.0, 0.0).finished();
    const VectorX y_star = q / 5.0;
    ok &= expect(accepted(p, y_star), "the projection on a ball is certified optimal");
    const double t = std::atan2(0.8, 0.6) + 0.01;  // on the boundary, 0.01 rad away
    const VectorX y_side = (VectorX(2) << std::cos(t), std::sin(t)).finished();
    ok &= expect(nlp_violation(p, y_side) <= 1e-15, "a boundary point is feasible");
    ok &= expect(rejected(p, y_side), "a boundary point 0.01 rad off is rejected");
    ok &= expect(rejected(p, 0.999 * y_star), "an interior point is rejected");
    ok &= expect(rejected(p, 1.0001 * y_star), "a point outside the ball is rejected");
    ok &= expect(!certify_infeasible(p, y_star, nullptr), "a feasible ball is not infeasible");
    // The same ball as a cylinder in 3-D (C = [I 0]): the third coordinate is free, pulled
    // to its bound 4 by g_3 = -5.
    NlpInstance c3 = ball_problem(3, false);
    c3.g = (VectorX(3) << -3.0, -4.0, -5.0).finished();
    c3.nl[0].C = MatrixX::Zero(2, 3);
    c3.nl[0].C(0, 0) = c3.nl[0].C(1, 1) = 1.0;
    c3.nl[0].e = VectorX::Zero(2);
    ok &= expect(accepted(c3, (VectorX(3) << 0.6, 0.8, 4.0).finished()),
                 "a cylinder's answer at a bound is certified optimal");
    ok &= expect(rejected(c3, (VectorX(3) << 0.6, 0.8, 3.9).finished()),
                 "the cylinder's answer off its bound is rejected");
  }
  // 2. Soft ball: min 0.5 |dq - q|^2 + 0.5 w s^2 s.t. 0.5 (|dq|^2 - 1) - s <= 0, 0 <= s <= U.
  //    On the ray dq = rho q/|q|: phi(rho) = 0.5 (rho - |q|)^2 + 0.5 w (0.5 (rho^2 - 1))^2,
  //    convex for rho >= 1; its minimiser by bisection on phi', capped at sqrt(1 + 2U).
  for (const double cap : {10.0, 0.5}) {
    NlpInstance p = ball_problem(2, true);
    const double w = 0.25;
    const VectorX q = (VectorX(2) << 3.0, 4.0).finished();
    p.H(2, 2) = w;
    p.g.head(2) = -q;
    p.ub[2] = cap;
    auto dphi = [&](double rho) { return (rho - 5.0) + w * 0.5 * (rho * rho - 1.0) * rho; };
    double lo = 1.0, hi = std::min(5.0, std::sqrt(1.0 + 2.0 * cap));
    if (dphi(hi) <= 0.0) {
      lo = hi;
    } else {
      for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (lo + hi);
        (dphi(mid) > 0.0 ? hi : lo) = mid;
      }
    }
    const double rho = lo;
    VectorX y(3);
    y.head(2) = rho * q / 5.0;
    y[2] = std::min(cap, 0.5 * (rho * rho - 1.0));
    ok &= expect(accepted(p, y), cap > 1.0 ? "the soft ball's 1-D answer is certified optimal"
                                           : "the soft ball's answer at its cap is certified");
    VectorX more = y;
    more[2] = std::max(0.0, y[2] - 0.05);  // the slack alone moved: infeasible
    ok &= expect(rejected(p, more), "a soft ball answer with the slack 0.05 short is rejected");
    VectorX back = y;  // dq pulled back along the ray, the slack kept: feasible, suboptimal
    back.head(2) *= 0.95;
    ok &= expect(nlp_violation(p, back) <= 1e-15 && rejected(p, back),
                 "a feasible soft ball point short of the answer is rejected");
  }
  // 3. A ball centred at (10, 0) of radius 1 and the box [-4, 4]^2: infeasible, proved from
  //    points of the box facing the ball (the linearisation at the far corner (-4, 4) is too
  //    weak: it reaches -38.5 on the box; solvers stop near the least violation, not there).
  {
    NlpInstance p = ball_problem(2, false);
    p.nl[0].e = (VectorX(2) << -10.0, 0.0).finished();
    for (const VectorX& y0 : {VectorX((VectorX(2) << 4.0, 0.0).finished()),
                              VectorX((VectorX(2) << 0.0, 0.0).finished()),
                              VectorX((VectorX(2) << 4.0, 3.0).finished())}) {
      ok &= expect(certify_infeasible(p, y0, nullptr), "a ball beyond the box is infeasible");
    }
    p.ub[0] = 9.5;  // now they meet
    ok &= expect(!certify_infeasible(p, (VectorX(2) << 9.5, 0.0).finished(), nullptr),
                 "a ball meeting the box is not infeasible");
  }
  return ok;
}

}  // namespace vfkit::fuzz
