#include "qp_problems.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/QR>

namespace vfkit::conformance {
namespace {

constexpr double kInf = kInfinity;

Problem blank(int n, int m, int n_slack = 0) {
  Problem p;
  p.resize(ProblemShape{.n_dq = n - n_slack, .n_slack = n_slack, .m_linear = m, .m_nonlinear = 0});
  p.H.setZero();
  p.g.setZero();
  p.A.setZero();
  p.lbA.setConstant(-kInf);
  p.ubA.setConstant(kInf);
  p.lb.setConstant(-kInf);
  p.ub.setConstant(kInf);
  return p;
}

double objective_of(const Problem& p, const VectorX& x) {
  return 0.5 * x.dot(p.H * x) + p.g.dot(x);
}

/// One side of a constraint in the form n'x >= b (equality: n'x = b).
struct Side {
  VectorX n;
  double b = 0.0;
  bool equality = false;
  int group = 0;  // the row or bound it comes from: two sides of one group are never both active
};

std::vector<Side> sides_of(const Problem& p) {
  std::vector<Side> out;
  const int n = static_cast<int>(p.g.size());
  const int m = static_cast<int>(p.A.rows());
  auto push = [&](const VectorX& a, double lo, double hi, int group) {
    if (lo > -kInf && lo == hi) {
      out.push_back({a, lo, true, group});
      return;
    }
    if (lo > -kInf) out.push_back({a, lo, false, group});
    if (hi < kInf) out.push_back({-a, -hi, false, group});
  };
  for (int k = 0; k < m; ++k) push(p.A.row(k).transpose(), p.lbA[k], p.ubA[k], k);
  for (int j = 0; j < n; ++j) push(VectorX::Unit(n, j), p.lb[j], p.ub[j], m + j);
  return out;
}

MatrixX random_spd(std::mt19937& rng, int n, double shift) {
  std::normal_distribution<double> N(0.0, 1.0);
  MatrixX M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = N(rng);
  return M.transpose() * M + shift * MatrixX::Identity(n, n);
}

VectorX random_vector(std::mt19937& rng, int n, double scale) {
  std::normal_distribution<double> N(0.0, scale);
  VectorX v(n);
  for (int i = 0; i < n; ++i) v[i] = N(rng);
  return v;
}

/// A problem whose rows and bounds are all satisfied by a random point x0, so it is feasible.
/// Some rows are one-sided, some two-sided, some free on one side; g pulls far from x0 so that
/// several constraints are active at the optimum.
Problem random_feasible(std::mt19937& rng, int n, int m) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Problem p = blank(n, m);
  p.H = random_spd(rng, n, 0.1);
  p.g = random_vector(rng, n, 3.0);
  const VectorX x0 = random_vector(rng, n, 0.3);
  for (int k = 0; k < m; ++k) {
    p.A.row(k) = random_vector(rng, n, 1.0).transpose();
    const double v = p.A.row(k).dot(x0);
    const double kind = U(rng);
    if (kind < 0.4) {
      p.ubA[k] = v + 0.5 * U(rng);
    } else if (kind < 0.7) {
      p.lbA[k] = v - 0.5 * U(rng);
    } else {
      p.lbA[k] = v - 0.5 * U(rng);
      p.ubA[k] = v + 0.5 * U(rng);
    }
  }
  for (int j = 0; j < n; ++j) {
    if (U(rng) < 0.7) p.lb[j] = x0[j] - 0.2 - U(rng);
    if (U(rng) < 0.7) p.ub[j] = x0[j] + 0.2 + U(rng);
  }
  return p;
}

/// Points spread evenly on the unit sphere (Fibonacci lattice): polytope normals.
Vector3 sphere_normal(int i, int count) {
  const double y = 1.0 - 2.0 * (i + 0.5) / count;
  const double r = std::sqrt(std::max(0.0, 1.0 - y * y));
  const double theta = i * std::numbers::pi * (3.0 - std::sqrt(5.0));
  return Vector3(r * std::cos(theta), y, r * std::sin(theta));
}

/// A smoothly varying Jacobian of `dof` joints: position rows ~0.3 m/rad, rotation rows ~1.
MatrixX jacobian(std::mt19937& rng, int dof, double phase) {
  MatrixX J0(6, dof), J1(6, dof), J2(6, dof);
  std::normal_distribution<double> N(0.0, 1.0);
  for (MatrixX* M : {&J0, &J1, &J2})
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < dof; ++j) (*M)(i, j) = N(rng) * (i < 3 ? 0.3 : 1.0);
  return J0 + 0.1 * (std::cos(phase) - 1.0) * J1 + 0.1 * std::sin(phase) * J2;
}

Problem with_scaled_rhs(const Problem& p, double f) {
  Problem q = p;
  q.g *= f;
  for (VectorX* v : {&q.lbA, &q.ubA, &q.lb, &q.ub})
    for (Eigen::Index i = 0; i < v->size(); ++i)
      if (std::abs((*v)[i]) < kInf) (*v)[i] *= f;
  return q;
}

QpCase enumerated(std::string name, Problem p) {
  QpCase c;
  c.name = std::move(name);
  c.reference = Reference::enumeration;
  if (enumerate_active_sets(p, c.x_ref, c.objective_ref)) {
    c.expected = SolverStatus::optimal;
  } else {
    c.expected = SolverStatus::infeasible;
  }
  c.problem = std::move(p);
  return c;
}

QpCase closed_form(std::string name, Problem p, VectorX x) {
  QpCase c;
  c.name = std::move(name);
  c.reference = Reference::closed_form;
  c.objective_ref = objective_of(p, x);
  c.x_ref = std::move(x);
  c.problem = std::move(p);
  return c;
}

QpCase certificate(std::string name, Problem p) {
  QpCase c;
  c.name = std::move(name);
  c.reference = Reference::certificate;
  c.problem = std::move(p);
  return c;
}

QpCase infeasible(std::string name, Problem p) {
  QpCase c;
  c.name = std::move(name);
  c.expected = SolverStatus::infeasible;
  c.reference = Reference::closed_form;
  c.problem = std::move(p);
  return c;
}

}  // namespace

Problem without_slack_links(const Problem& p) {
  Problem q = p;
  q.slacks.clear();
  q.shape.n_dq = p.shape.n();
  q.shape.n_slack = 0;
  return q;
}

bool enumerate_active_sets(const Problem& p, VectorX& x_out, double& f_out) {
  const int n = static_cast<int>(p.g.size());
  if (n > 6) throw std::invalid_argument("enumerate_active_sets: at most 6 variables");
  const std::vector<Side> all = sides_of(p);
  std::vector<int> eq, ineq;
  for (int i = 0; i < static_cast<int>(all.size()); ++i) (all[i].equality ? eq : ineq).push_back(i);
  const double gscale = std::max(1.0, p.g.lpNorm<Eigen::Infinity>());
  std::vector<int> chosen;
  bool found = false;

  auto try_set = [&]() {
    const int k = static_cast<int>(eq.size() + chosen.size());
    MatrixX K = MatrixX::Zero(n + k, n + k);
    VectorX rhs(n + k);
    K.topLeftCorner(n, n) = p.H;
    rhs.head(n) = -p.g;
    int c = 0;
    for (int list = 0; list < 2; ++list) {
      for (int i : (list == 0 ? eq : chosen)) {
        K.block(0, n + c, n, 1) = -all[i].n;
        K.block(n + c, 0, 1, n) = all[i].n.transpose();
        rhs[n + c] = all[i].b;
        ++c;
      }
    }
    Eigen::FullPivLU<MatrixX> lu(K);
    if (lu.rank() < n + k) return;
    const VectorX sol = lu.solve(rhs);
    const VectorX x = sol.head(n);
    for (int i = 0; i < static_cast<int>(chosen.size()); ++i)
      if (sol[n + static_cast<int>(eq.size()) + i] < -1e-9 * gscale) return;
    if (relative_violation(p, x) > 1e-10) return;
    x_out = x;
    f_out = objective_of(p, x);
    found = true;
  };

  std::function<void(int)> recurse = [&](int start) {
    if (found) return;
    try_set();
    if (found || static_cast<int>(eq.size() + chosen.size()) >= n) return;
    for (int i = start; i < static_cast<int>(ineq.size()) && !found; ++i) {
      bool clash = false;
      for (int j : chosen) clash = clash || all[j].group == all[ineq[i]].group;
      if (clash) continue;
      chosen.push_back(ineq[i]);
      recurse(i + 1);
      chosen.pop_back();
    }
  };
  recurse(0);
  return found;
}

double relative_violation(const Problem& p, const VectorX& x) {
  double worst = 0.0;
  const double xn2 = x.norm(), xinf = x.lpNorm<Eigen::Infinity>();
  for (Eigen::Index k = 0; k < p.A.rows(); ++k) {
    const double v = p.A.row(k).dot(x);
    const double an = p.A.row(k).norm();
    if (p.lbA[k] > -kInf && v < p.lbA[k])
      worst = std::max(worst, (p.lbA[k] - v) / std::max(std::abs(p.lbA[k]) + an * xn2, 1e-300));
    if (p.ubA[k] < kInf && v > p.ubA[k])
      worst = std::max(worst, (v - p.ubA[k]) / std::max(std::abs(p.ubA[k]) + an * xn2, 1e-300));
  }
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    if (p.lb[j] > -kInf && x[j] < p.lb[j])
      worst = std::max(worst, (p.lb[j] - x[j]) / std::max(std::abs(p.lb[j]) + xinf, 1e-300));
    if (p.ub[j] < kInf && x[j] > p.ub[j])
      worst = std::max(worst, (x[j] - p.ub[j]) / std::max(std::abs(p.ub[j]) + xinf, 1e-300));
  }
  return worst;
}

VectorX nnls(const MatrixX& C, const VectorX& c) {
  const int n = static_cast<int>(C.cols());
  VectorX u = VectorX::Zero(n);
  std::vector<char> in_p(n, 0);
  const double tol = 10.0 * std::numeric_limits<double>::epsilon() * C.lpNorm<1>() *
                     std::max(1.0, static_cast<double>(n)) * std::max(c.norm(), 1e-300);
  for (int outer = 0; outer < 3 * n + 10; ++outer) {
    const VectorX w = C.transpose() * (c - C * u);
    int t = -1;
    double wmax = tol;
    for (int j = 0; j < n; ++j)
      if (!in_p[j] && w[j] > wmax) {
        wmax = w[j];
        t = j;
      }
    if (t < 0) break;
    in_p[t] = 1;
    for (int inner = 0; inner < 3 * n + 10; ++inner) {
      std::vector<int> P;
      for (int j = 0; j < n; ++j)
        if (in_p[j]) P.push_back(j);
      MatrixX CP(C.rows(), static_cast<Eigen::Index>(P.size()));
      for (std::size_t i = 0; i < P.size(); ++i) CP.col(static_cast<Eigen::Index>(i)) = C.col(P[i]);
      const VectorX zP = CP.colPivHouseholderQr().solve(c);
      bool all_positive = true;
      for (std::size_t i = 0; i < P.size(); ++i) all_positive = all_positive && zP[i] > 0.0;
      if (all_positive) {
        u.setZero();
        for (std::size_t i = 0; i < P.size(); ++i) u[P[i]] = zP[i];
        break;
      }
      double alpha = 1.0;
      for (std::size_t i = 0; i < P.size(); ++i)
        if (zP[i] <= 0.0) alpha = std::min(alpha, u[P[i]] / (u[P[i]] - zP[i]));
      for (std::size_t i = 0; i < P.size(); ++i) u[P[i]] += alpha * (zP[i] - u[P[i]]);
      for (std::size_t i = 0; i < P.size(); ++i)
        if (u[P[i]] <= 1e-300) {
          u[P[i]] = 0.0;
          in_p[P[i]] = 0;
        }
    }
  }
  return u;
}

KktReport kkt_certificate(const Problem& p, const VectorX& x, double active_tol) {
  KktReport report;
  report.primal = relative_violation(p, x);
  const std::vector<Side> all = sides_of(p);
  const double xn = x.norm();
  std::vector<VectorX> cols;
  std::vector<double> rhs;
  for (const Side& s : all) {
    const double v = s.n.dot(x);
    if (!(std::abs(v - s.b) <= active_tol * (std::abs(s.b) + s.n.norm() * xn))) continue;
    ++report.active;
    cols.push_back(s.n);
    rhs.push_back(s.b);
    if (s.equality) {
      cols.push_back(-s.n);
      rhs.push_back(-s.b);
    }
  }
  const int n = static_cast<int>(x.size());
  MatrixX C(n, static_cast<Eigen::Index>(cols.size()));
  VectorX b(static_cast<Eigen::Index>(cols.size()));
  for (std::size_t i = 0; i < cols.size(); ++i) {
    C.col(static_cast<Eigen::Index>(i)) = cols[i];
    b[static_cast<Eigen::Index>(i)] = rhs[i];
  }
  const VectorX Hx = p.H * x;
  const VectorX grad = Hx + p.g;
  const VectorX u = cols.empty() ? VectorX() : nnls(C, grad);
  const VectorX Nu = cols.empty() ? VectorX::Zero(n) : VectorX(C * u);
  // The scale of Hx's rounding: ||H||_max ||x||_inf (see KktReport).
  const double hx_scale = p.H.cwiseAbs().maxCoeff() * x.lpNorm<Eigen::Infinity>();
  report.stationarity = (grad - Nu).lpNorm<Eigen::Infinity>() /
                        std::max(hx_scale + p.g.lpNorm<Eigen::Infinity>(), 1e-300);
  // Lagrangian dual value D(u) = -0.5 (g - Nu)' H^-1 (g - Nu) + b'u  <=  f*  <=  f(x).
  const VectorX gr = p.g - Nu;
  const double dual = -0.5 * gr.dot(p.H.ldlt().solve(gr)) + (cols.empty() ? 0.0 : b.dot(u));
  const double f = objective_of(p, x);
  const double scale =
      std::abs(f) + 0.5 * hx_scale * x.lpNorm<Eigen::Infinity>() + std::abs(p.g.dot(x));
  report.gap = std::abs(f - dual) / std::max(scale, 1e-300);
  return report;
}

Problem make_hard_one_frame(int hyperplanes, unsigned seed, double phase) {
  std::mt19937 rng(seed);
  const int n = 7;
  Problem p = blank(n, hyperplanes);
  const MatrixX J = jacobian(rng, n, phase);
  const double a = std::uniform_real_distribution<double>(0.0, 6.28)(rng);
  const Vector3 offset =
      1e-4 * Vector3(std::cos(phase + a), std::sin(phase + a), 0.5 * std::sin(2.0 * phase));
  VectorX dx_desired = VectorX::Zero(6);
  dx_desired.head(3) =
      1e-3 * Vector3(std::cos(0.7 * phase + a), std::sin(0.7 * phase + a), 0.3).normalized();
  const double eps = 2e-4;
  p.H = 2.0 * (J.transpose() * J + 1e-4 * MatrixX::Identity(n, n));
  p.g = -2.0 * J.transpose() * dx_desired;
  for (int k = 0; k < hyperplanes; ++k) {
    const Vector3 nk = sphere_normal(k, hyperplanes);
    p.A.row(k) = nk.transpose() * J.topRows(3);
    p.ubA[k] = eps - nk.dot(offset);
  }
  p.lb.setConstant(-1.5e-3);
  p.ub.setConstant(1.5e-3);
  return p;
}

Problem make_soft_two_frame(int hyperplanes, unsigned seed, double phase) {
  std::mt19937 rng(seed);
  const int nq = 7, m = 2 * hyperplanes, n = nq + m;
  Problem p = blank(n, m, m);
  const MatrixX J_tip = jacobian(rng, nq, phase);
  const MatrixX J_shaft = jacobian(rng, nq, phase);
  const double a = std::uniform_real_distribution<double>(0.0, 6.28)(rng);
  const Vector3 offset_tip = 1e-4 * Vector3(std::cos(phase + a), std::sin(phase + a), 0.2);
  const Vector3 offset_shaft = 0.8e-4 * Vector3(std::sin(phase - a), 0.3, std::cos(phase - a));
  VectorX dx_desired = VectorX::Zero(6);
  dx_desired.head(3) =
      1e-3 * Vector3(std::cos(0.7 * phase + a), std::sin(0.7 * phase + a), 0.3).normalized();
  const double eps_inner = 1e-4, eps_outer = 4e-4, w_shaft = 0.3, w_slack = 3.0;
  const MatrixX Jsp = J_shaft.topRows(3);
  p.H.topLeftCorner(nq, nq) = 2.0 * (J_tip.transpose() * J_tip + w_shaft * Jsp.transpose() * Jsp +
                                     1e-4 * MatrixX::Identity(nq, nq));
  p.g.head(nq) = -2.0 * J_tip.transpose() * dx_desired;
  for (int k = 0; k < m; ++k) {
    const bool tip = k < hyperplanes;
    const Vector3 nk = sphere_normal(tip ? k : k - hyperplanes, hyperplanes);
    p.A.block(k, 0, 1, nq) = nk.transpose() * (tip ? J_tip.topRows(3) : Jsp);
    p.A(k, nq + k) = -1.0;
    p.ubA[k] = eps_inner - nk.dot(tip ? offset_tip : offset_shaft);
    p.H(nq + k, nq + k) = 2.0 * w_slack * w_slack;
    p.lb[nq + k] = 0.0;
    p.ub[nq + k] = eps_outer - eps_inner;
    p.slacks[static_cast<std::size_t>(k)] = SlackLink{.row = k, .nonlinear = false};
  }
  p.lb.head(nq).setConstant(-1.5e-3);
  p.ub.head(nq).setConstant(1.5e-3);
  return p;
}

Problem make_chain(int dof, int rows, unsigned seed, double phase) {
  std::mt19937 rng(seed);
  Problem p = blank(dof, rows);
  const MatrixX J = jacobian(rng, dof, phase);
  const double a = std::uniform_real_distribution<double>(0.0, 6.28)(rng);
  const Vector3 offset = 1e-4 * Vector3(std::cos(phase + a), std::sin(phase + a), 0.1);
  VectorX dx_desired = VectorX::Zero(6);
  dx_desired.head(3) =
      1e-3 * Vector3(std::cos(0.7 * phase + a), std::sin(0.7 * phase + a), 0.3).normalized();
  p.H = 2.0 * (J.transpose() * J + 1e-3 * MatrixX::Identity(dof, dof));
  p.g = -2.0 * J.transpose() * dx_desired;
  for (int k = 0; k < rows; ++k) {
    const Vector3 nk = sphere_normal(k, rows);
    p.A.row(k) = nk.transpose() * J.topRows(3);
    p.ubA[k] = 2e-4 - nk.dot(offset);
  }
  p.lb.setConstant(-1.5e-3);
  p.ub.setConstant(1.5e-3);
  return p;
}

std::vector<QpCase> qp_cases() {
  std::vector<QpCase> cases;
  std::mt19937 rng(20260513u);

  {  // Diagonal H, bounds only: x_i = clamp(-g_i / h_i, lb_i, ub_i).
    Problem p = blank(5, 0);
    p.H.diagonal() << 1.0, 2.0, 3.0, 4.0, 5.0;
    p.g << -3.0, 1.0, -0.5, 8.0, 0.0;
    p.lb.setConstant(-1.0);
    p.ub.setConstant(1.0);
    VectorX x(5);
    x << 1.0, -0.5, 0.5 / 3.0, -1.0, 0.0;
    cases.push_back(closed_form("bounds_only_diagonal", p, x));
  }
  {  // Dense H, bounds only.
    Problem p = blank(4, 0);
    p.H = random_spd(rng, 4, 0.2);
    p.g = random_vector(rng, 4, 3.0);
    p.lb.setConstant(-0.5);
    p.ub.setConstant(0.5);
    cases.push_back(enumerated("bounds_only_dense", p));
  }
  {  // Dense H, one-sided bounds and a free variable.
    Problem p = blank(4, 0);
    p.H = random_spd(rng, 4, 0.2);
    p.g = random_vector(rng, 4, 3.0);
    p.lb << -0.3, -kInf, -0.2, -kInf;
    p.ub << kInf, 0.1, 0.2, kInf;
    cases.push_back(enumerated("bounds_one_sided", p));
  }
  {  // Unconstrained optimum strictly inside every row and bound: x* = -H^-1 g.
    Problem p = blank(5, 4);
    p.H = random_spd(rng, 5, 0.5);
    p.g = random_vector(rng, 5, 1.0);
    const VectorX x = p.H.ldlt().solve(-p.g);
    for (int k = 0; k < 4; ++k) {
      p.A.row(k) = random_vector(rng, 5, 1.0).transpose();
      const double v = p.A.row(k).dot(x);
      p.lbA[k] = v - 1.0 - k;
      p.ubA[k] = k == 2 ? kInf : v + 0.5 + k;
    }
    p.lb = x.array() - 2.0;
    p.ub = x.array() + 1.0;
    cases.push_back(closed_form("unconstrained_optimum_feasible", p, x));
  }
  {  // No constraints at all.
    Problem p = blank(3, 0);
    p.H = random_spd(rng, 3, 0.5);
    p.g = random_vector(rng, 3, 1.0);
    cases.push_back(closed_form("no_constraints", p, p.H.ldlt().solve(-p.g)));
  }
  {  // Equality-like rows (lbA == ubA) with inequality rows and bounds.
    Problem p = random_feasible(rng, 5, 5);
    const VectorX x0 = random_vector(rng, 5, 0.1);
    for (int k = 0; k < 2; ++k) {
      p.lbA[k] = p.ubA[k] = p.A.row(k).dot(x0);
    }
    p.lb = (x0.array() - 1.0).matrix();
    p.ub = (x0.array() + 1.0).matrix();
    for (int k = 2; k < 5; ++k) {
      const double v = p.A.row(k).dot(x0);
      p.lbA[k] = v - 0.3;
      p.ubA[k] = v + 0.3;
    }
    cases.push_back(enumerated("equality_rows", p));
  }
  {  // A fixed variable (lb == ub) among box-bounded ones.
    Problem p = random_feasible(rng, 4, 3);
    p.lb[1] = p.ub[1] = 0.05;
    p.lbA.setConstant(-kInf);
    p.ubA.setConstant(kInf);
    p.ubA[0] = 0.1 + std::abs(p.A(0, 1)) * 0.05;
    cases.push_back(enumerated("fixed_variable", p));
  }
  {  // Degenerate vertex in 2-D: four rows active at x* = (1, 1).
    Problem p = blank(2, 4);
    p.H.setIdentity();
    p.g << -2.0, -2.0;
    p.A << 1, 0, 0, 1, 1, 1, 1, -1;
    p.ubA << 1, 1, 2, 0;
    cases.push_back(closed_form("degenerate_vertex_2d", p, VectorX::Ones(2)));
  }
  {  // Degenerate vertex in 3-D: five rows active at x* = (1, 1, 1), plus bounds touching it.
    Problem p = blank(3, 5);
    p.H.setIdentity();
    p.g << -2.0, -2.0, -2.0;
    p.A << 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0;
    p.ubA << 1, 1, 1, 3, 2;
    p.ub << 1.0, 2.0, 1.0;
    cases.push_back(closed_form("degenerate_vertex_3d", p, VectorX::Ones(3)));
  }
  {  // Redundant rows: a duplicate, a scaled copy, and an implied sum of two rows.
    Problem p = random_feasible(rng, 4, 6);
    p.A.row(3) = p.A.row(0);
    p.lbA[3] = p.lbA[0];
    p.ubA[3] = p.ubA[0];
    p.A.row(4) = 2.5 * p.A.row(1);
    p.lbA[4] = p.lbA[1] > -kInf ? 2.5 * p.lbA[1] : -kInf;
    p.ubA[4] = p.ubA[1] < kInf ? 2.5 * p.ubA[1] : kInf;
    p.A.row(5) = p.A.row(0) + p.A.row(2);
    p.lbA[5] = -kInf;
    p.ubA[5] = (p.ubA[0] < kInf && p.ubA[2] < kInf) ? p.ubA[0] + p.ubA[2] : kInf;
    cases.push_back(enumerated("redundant_rows", p));
  }
  {  // Rows that duplicate bounds (x = 0 is feasible; g pulls out of the box).
    Problem p = blank(3, 3);
    p.H = random_spd(rng, 3, 0.2);
    p.g = random_vector(rng, 3, 3.0);
    p.lb << -0.2, -0.3, -kInf;
    p.ub << 0.2, kInf, 0.1;
    p.A << 1, 0, 0, 0, 1, 1, 0.5, -1, 2;
    p.lbA << -0.2, -kInf, -1.0;
    p.ubA << 0.2, 0.25, 1.0;
    cases.push_back(enumerated("rows_duplicating_bounds", p));
  }
  {  // Soft row, slack in the interior: x = (2 + h)/(1 + h), s = x - 1.
    Problem p = blank(2, 1, 1);
    p.H(0, 0) = 1.0;
    p.H(1, 1) = 1.0;
    p.g << -2.0, 0.0;
    p.A << 1.0, -1.0;
    p.ubA[0] = 1.0;
    p.lb[1] = 0.0;
    p.ub[1] = 1.0;
    p.slacks[0] = SlackLink{.row = 0};
    VectorX x(2);
    x << 1.5, 0.5;
    cases.push_back(closed_form("soft_row_slack_interior", p, x));
  }
  {  // Soft row, slack saturated at s_up = 0.2: the row is hard at 1 + 0.2.
    Problem p = blank(2, 1, 1);
    p.H(0, 0) = 1.0;
    p.H(1, 1) = 1.0;
    p.g << -2.0, 0.0;
    p.A << 1.0, -1.0;
    p.ubA[0] = 1.0;
    p.lb[1] = 0.0;
    p.ub[1] = 0.2;
    p.slacks[0] = SlackLink{.row = 0};
    VectorX x(2);
    x << 1.2, 0.2;
    cases.push_back(closed_form("soft_row_slack_saturated", p, x));
  }
  {  // Soft row that is not reached: the slack stays at 0.
    Problem p = blank(2, 1, 1);
    p.H(0, 0) = 1.0;
    p.H(1, 1) = 4.0;
    p.g << -0.5, 0.0;
    p.A << 1.0, -1.0;
    p.ubA[0] = 1.0;
    p.lb[1] = 0.0;
    p.ub[1] = 1.0;
    p.slacks[0] = SlackLink{.row = 0};
    VectorX x(2);
    x << 0.5, 0.0;
    cases.push_back(closed_form("soft_row_inactive", p, x));
  }
  {  // Two coupled dq, three soft rows with slacks and a hard row (enumerated).
    Problem p = blank(5, 4, 3);
    p.H.topLeftCorner(2, 2) << 2.0, 0.5, 0.5, 1.0;
    p.H.diagonal().tail(3) << 3.0, 1.0, 0.5;
    p.g << -2.0, -3.0, 0.0, 0.1, 0.0;
    p.A.row(0) << 1.0, 0.0, -1.0, 0.0, 0.0;
    p.A.row(1) << 0.0, 1.0, 0.0, -1.0, 0.0;
    p.A.row(2) << 1.0, 1.0, 0.0, 0.0, -1.0;
    p.A.row(3) << 1.0, -1.0, 0.0, 0.0, 0.0;
    p.ubA << 0.5, 0.5, 1.0, kInf;
    p.lbA[3] = -0.2;
    p.lb.tail(3).setZero();
    p.ub.tail(3) << 0.3, 0.3, 10.0;
    for (int k = 0; k < 3; ++k) p.slacks[static_cast<std::size_t>(k)] = SlackLink{.row = k};
    cases.push_back(enumerated("soft_rows_mixed", p));
  }

  // Infeasible problems (constructed so, by hand).
  {
    Problem p = blank(2, 1);
    p.H.setIdentity();
    p.A << 1.0, 1.0;
    p.lbA[0] = 3.0;
    p.lb.setConstant(-1.0);
    p.ub.setConstant(1.0);
    cases.push_back(infeasible("infeasible_row_vs_bounds", p));
  }
  {
    Problem p = blank(3, 2);
    p.H.setIdentity();
    p.g << 0.3, -0.2, 0.1;
    p.A.row(0) << 1.0, 2.0, -1.0;
    p.A.row(1) << 1.0, 2.0, -1.0;
    p.lbA[0] = 1.0;
    p.ubA[1] = 0.0;
    cases.push_back(infeasible("infeasible_opposed_rows", p));
  }
  {
    Problem p = blank(2, 2);
    p.H.setIdentity();
    p.A << 1.0, 1.0, 1.0, 1.0;
    p.lbA << 1.0, 2.0;
    p.ubA << 1.0, 2.0;
    cases.push_back(infeasible("infeasible_equalities", p));
  }
  {
    Problem p = blank(2, 1);
    p.H.setIdentity();
    p.A << 1.0, 0.0;
    p.lbA[0] = p.ubA[0] = 2.0;
    p.ub.setConstant(1.0);
    cases.push_back(infeasible("infeasible_equality_vs_bound", p));
  }
  {
    Problem p = blank(2, 3);
    p.H.setIdentity();
    p.g << 1.0, -1.0;
    p.A << 1.0, 0.0, 0.0, 1.0, 1.0, 1.0;
    p.lbA << 1.0, 1.0, -kInf;
    p.ubA << kInf, kInf, 1.5;
    cases.push_back(infeasible("infeasible_triangle", p));
  }
  {  // A soft row whose slack cannot stretch far enough to meet a hard bound.
    Problem p = blank(2, 1, 1);
    p.H.setIdentity();
    p.A << 1.0, -1.0;
    p.ubA[0] = 0.0;
    p.lb[0] = 1.0;
    p.lb[1] = 0.0;
    p.ub[1] = 0.5;
    p.slacks[0] = SlackLink{.row = 0};
    cases.push_back(infeasible("infeasible_soft_row_saturated", p));
  }
  {  // Empty row with a positive lower bound.
    Problem p = blank(2, 1);
    p.H.setIdentity();
    p.lbA[0] = 1e-3;
    cases.push_back(infeasible("infeasible_empty_row", p));
  }

  // Badly scaled rows: rows times 1e-6 ... 1e6 leave x* unchanged.
  {
    Problem p = random_feasible(rng, 4, 5);
    QpCase ref = enumerated("badly_scaled_rows", p);
    const double f[5] = {1e-6, 1e6, 1e-3, 1e4, 1.0};
    for (int k = 0; k < 5; ++k) {
      ref.problem.A.row(k) *= f[k];
      if (ref.problem.lbA[k] > -kInf) ref.problem.lbA[k] *= f[k];
      if (ref.problem.ubA[k] < kInf) ref.problem.ubA[k] *= f[k];
    }
    cases.push_back(std::move(ref));
  }
  // Badly scaled variables and objective: H with entries from 1e-4 to 1e4.
  {
    Problem p = random_feasible(rng, 4, 4);
    VectorX d(4);
    d << 1e-2, 1.0, 1e2, 1.0;
    p.H = d.asDiagonal() * p.H * d.asDiagonal();
    p.g = d.asDiagonal() * p.g;
    for (int j = 0; j < 4; ++j) {
      p.A.col(j) *= d[j];
      if (p.lb[j] > -kInf) p.lb[j] /= d[j];
      if (p.ub[j] < kInf) p.ub[j] /= d[j];
    }
    cases.push_back(enumerated("badly_scaled_variables", p));
  }

  // Random small problems, enumerated.
  for (int i = 0; i < 12; ++i) {
    const int n = 2 + i % 4, m = 2 + (i * 7) % 5;
    cases.push_back(enumerated("random_" + std::to_string(i), random_feasible(rng, n, m)));
  }

  // Radians scale: every optimal case with a reference, with g, b and bounds times 1e-3.
  const std::size_t unit_count = cases.size();
  for (std::size_t i = 0; i < unit_count; ++i) {
    const QpCase& c = cases[i];
    if (c.expected != SolverStatus::optimal || c.reference == Reference::certificate) continue;
    QpCase r = c;
    r.name = c.name + "_radians";
    r.problem = with_scaled_rhs(c.problem, 1e-3);
    r.x_ref = 1e-3 * c.x_ref;
    r.objective_ref = objective_of(r.problem, r.x_ref);
    cases.push_back(std::move(r));
  }
  // Infeasible problems stay infeasible at radians scale.
  for (std::size_t i = 0; i < unit_count; ++i) {
    const QpCase& c = cases[i];
    if (c.expected != SolverStatus::infeasible) continue;
    QpCase r = c;
    r.name = c.name + "_radians";
    r.problem = with_scaled_rhs(c.problem, 1e-3);
    cases.push_back(std::move(r));
  }

  // The realistic fixtures (already at radians scale), checked by KKT certificate.
  for (unsigned seed : {1u, 2u, 3u}) {
    const std::string s = std::to_string(seed);
    cases.push_back(certificate("fixture_hard_one_frame_n16_s" + s, make_hard_one_frame(16, seed)));
    cases.push_back(certificate("fixture_soft_two_frame_n16_s" + s, make_soft_two_frame(16, seed)));
    cases.push_back(certificate("fixture_soft_two_frame_n16_dump_s" + s,
                                without_slack_links(make_soft_two_frame(16, seed))));
  }
  cases.push_back(certificate("fixture_soft_two_frame_n32", make_soft_two_frame(32, 7u)));
  for (unsigned seed : {11u, 12u, 13u, 14u}) {
    cases.push_back(certificate("fixture_soft_two_frame_n4_s" + std::to_string(seed),
                                make_soft_two_frame(4, seed, 0.3 * seed)));
    cases.push_back(certificate("fixture_soft_two_frame_n8_s" + std::to_string(seed),
                                make_soft_two_frame(8, seed, 0.3 * seed)));
  }
  // Random medium problems (beyond enumeration), feasible by construction, by certificate.
  std::mt19937 medium(4242u);
  for (int i = 0; i < 16; ++i) {
    const int n = 6 + i % 10, m = 8 + (i * 7) % 18;
    cases.push_back(
        certificate("random_medium_" + std::to_string(i), random_feasible(medium, n, m)));
  }
  cases.push_back(certificate("fixture_hard_one_frame_n64", make_hard_one_frame(64, 8u)));
  cases.push_back(certificate("fixture_chain_100dof_32rows", make_chain(100, 32, 9u)));
  return cases;
}

}  // namespace vfkit::conformance
