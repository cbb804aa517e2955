/// The `lsi` solver plugin: least squares with linear inequality constraints after Lawson and
/// Hanson (Solving Least Squares Problems, 1974, ch. 23), the method of the paper's Table III:
/// the QP is written as an LSI problem with the Cholesky factor of H, reduced to a least
/// distance problem (LDP), and the LDP solved through non-negative least squares (NNLS).
/// See README.md for the derivation.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Cholesky>

#include "vfkit/sdk/errors.h"
#include "vfkit/sdk/plugin.h"

namespace vfkit {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

struct LsiParams {
  int max_iterations = 0;

  static void describe(ParamSchema<LsiParams>& s) {
    s.add("max_iterations", &LsiParams::max_iterations,
          {.unit = "1",
           .description = "most NNLS iterations (passive-set changes) in one solve; 0 means "
                          "3 x the number of one-sided constraints, Lawson and Hanson's cap",
           .min = 0,
           .max = 1e7});
  }
};

// Proximal weight for a semidefinite H, relative to max_i H_ii (to 1 when H = 0), and the most
// outer iterations (see README.md: each is one LSI solve on H + eps I).
constexpr double kProximalWeight = 1e-6;
constexpr int kMaxProximal = 200;
// Convergence of the proximal iteration: the stationarity residual eps |x_k+1 - x_k|_inf of the
// original problem below this fraction of |g|_inf + max H_ii |x|_inf.
constexpr double kProximalTolerance = 1e-12;
constexpr double kProximalStationarity = 1e-10;
// A Farkas vector y >= 0 (sum 1, unit normals) proves infeasibility when y'h > 0 and |G'y|
// times the problem's size is below this fraction of y'h (see infeasibility_certified()).
constexpr double kFarkas = 1e-6;

constexpr const char* kReasonNotConvex =
    "H is not positive semidefinite: a Cholesky pivot of H + eps I (eps = 1e-6 max H_ii) is "
    "not positive (the problem is not convex)";
constexpr const char* kReasonUncertified =
    "NNLS found no feasible point but its Farkas vector does not prove infeasibility "
    "(rounding)";
constexpr const char* kReasonViolates =
    "the point NNLS gives violates a constraint by more than 1e-7 of its scale (NNLS stopped "
    "short)";
constexpr const char* kReasonIterations = "the NNLS iteration cap was reached";
constexpr const char* kReasonProximal =
    "200 proximal-point iterations were reached before x stopped moving (semidefinite H)";
constexpr const char* kReasonUnbounded =
    "the objective is unbounded below: a direction d with H d = 0 and g'd < 0 that no "
    "constraint blocks";

class LsiSolver final : public Solver {
 public:
  explicit LsiSolver(const LsiParams& params) : params_(params) {}
  bool supports_nonlinear() const noexcept override { return false; }

 private:
  void do_configure(const ProblemShape& shape) override {
    n_ = shape.n();
    m_ = shape.m_linear;
    const int nc = 2 * (m_ + n_);  // at most two sides per row and per bound
    L_ = MatrixX::Zero(n_, n_);
    E_ = MatrixX::Zero(n_ + 1, nc);
    h_ = VectorX::Zero(nc);
    h0_ = VectorX::Zero(nc);
    norm_ = VectorX::Zero(nc);
    f_ = VectorX::Zero(n_);
    gk_ = VectorX::Zero(n_);
    xk_ = VectorX::Zero(n_);
    hd_ = VectorX::Zero(n_);
    u_ = VectorX::Zero(nc);
    w_ = VectorX::Zero(nc);
    z_ = VectorX::Zero(n_ + 1);
    r_ = VectorX::Zero(n_ + 1);
    W_ = MatrixX::Zero(n_ + 1, n_ + 1);
    b_ = VectorX::Zero(n_ + 1);
    diag_ = VectorX::Zero(n_ + 1);
    passive_.assign(static_cast<std::size_t>(nc), 0);
    list_.assign(static_cast<std::size_t>(nc), 0);
  }

  // Calls visit(i, index, sign, h_i) for one-sided constraint i, G_i x >= h_i, in the order of
  // the columns of E: the finite sides of the rows (index = row k, G_i = sign a_k'), then of
  // the bounds (index = m + j, G_i = sign e_j').
  template <typename F>
  void for_each_side(const Problem& p, F&& visit) const noexcept {
    int i = 0;
    for (int k = 0; k < m_; ++k) {
      if (p.lbA[k] > -kInfinity) visit(i++, k, +1.0, p.lbA[k]);
      if (p.ubA[k] < kInfinity) visit(i++, k, -1.0, -p.ubA[k]);
    }
    for (int j = 0; j < n_; ++j) {
      if (p.lb[j] > -kInfinity) visit(i++, m_ + j, +1.0, p.lb[j]);
      if (p.ub[j] < kInfinity) visit(i++, m_ + j, -1.0, -p.ub[j]);
    }
  }

  SolveInfo do_solve(const Problem& p, Eigen::Ref<VectorX> x) noexcept override {
    SolveInfo info;
    const int n = n_;
    auto fail = [&](SolverStatus status, const char* reason) -> SolveInfo& {
      info.status = status;
      info.reason = reason;
      return info;
    };
    if (p.lbA.size() > 0 && (p.lbA.array() >= kInfinity).any()) return infeasible(info);
    if (p.ubA.size() > 0 && (p.ubA.array() <= -kInfinity).any()) return infeasible(info);
    // H = L L' = R'R with R = L': 0.5 x'Hx + g'x = 0.5 ||R x - f||^2 + const, f = -L^-1 g.
    // A pivot at the rounding level of H is tried as it stands first (an ill-conditioned but
    // definite H usually solves); if that does not end optimal or certified infeasible, and
    // whenever a pivot is not positive, H is semidefinite for this method: every solve is
    // then on H + eps I, with proximal outer iterations.
    const double hmax = n > 0 ? p.H.diagonal().cwiseAbs().maxCoeff() : 0.0;
    eps_ = 0.0;
    L_ = p.H;
    const Factor factor = factorise(hmax);
    if (factor != Factor::not_positive) {
      solve_factored(p, x, hmax, info);
      if (factor == Factor::ok || info.status == SolverStatus::optimal ||
          info.status == SolverStatus::infeasible) {
        return info;
      }
      info = SolveInfo{};
    }
    eps_ = kProximalWeight * (hmax > 0.0 ? hmax : 1.0);
    L_ = p.H;
    L_.diagonal().array() += eps_;
    if (factorise(0.0) != Factor::ok) return fail(SolverStatus::numerical_error, kReasonNotConvex);
    solve_factored(p, x, hmax, info);
    return info;
  }

  // The LSI solve with the factor in L_ (of H + eps_ I): one pass when eps_ = 0, proximal
  // outer iterations otherwise. Fills info.
  void solve_factored(const Problem& p, Eigen::Ref<VectorX> x, double hmax,
                      SolveInfo& info) noexcept {
    const int n = n_;
    auto fail = [&](SolverStatus status, const char* reason) {
      info.status = status;
      info.reason = reason;
    };
    auto L = L_.triangularView<Eigen::Lower>();

    // One-sided constraints G x >= h as columns of E (normals) and entries of h0.
    int nc = 0;
    for_each_side(p, [&](int i, int index, double sign, double rhs) {
      if (index < m_) {
        E_.col(i).head(n) = sign * p.A.row(index).transpose();
      } else {
        E_.col(i).head(n).setZero();
        E_(index - m_, i) = sign;
      }
      h0_[i] = rhs;
      nc = i + 1;
    });
    // LDP in z = R x - f:  min ||z||  s.t.  G R^-1 z >= h - G R^-1 f.  Column i of E becomes
    // L^-1 G_i' (= (G_i R^-1)'), normalised (norm_ keeps its length; 0 for a zero normal).
    auto G = E_.topLeftCorner(n, nc);
    L.solveInPlace(G);
    for (int i = 0; i < nc; ++i) {
      norm_[i] = G.col(i).norm();
      if (norm_[i] == 0.0) {
        if (h0_[i] > 0.0) {
          infeasible(info);
          return;
        }
        continue;
      }
      G.col(i) /= norm_[i];
    }

    const int max_iterations = params_.max_iterations > 0 ? params_.max_iterations : 3 * nc + 10;
    const double gmax = p.g.lpNorm<Eigen::Infinity>();
    xk_.setZero();
    int unbounded_steps = 0;
    double last_step = std::numeric_limits<double>::infinity();
    for (int outer = 1;; ++outer) {
      gk_ = p.g - eps_ * xk_;
      const SolverStatus status = solve_ldp(p, nc, max_iterations, info, x);
      if (status != SolverStatus::optimal) return;
      if (eps_ == 0.0) break;
      // Proximal path: xk_ becomes the step d = x - x_k, hd_ its curvature H d.
      xk_ = x - xk_;
      hd_.noalias() = p.H * xk_;
      const double step = xk_.lpNorm<Eigen::Infinity>();
      const double residual = eps_ * step, scale = gmax + hmax * x.lpNorm<Eigen::Infinity>();
      // Converged as in solvers/qp: below kProximalTolerance, or below kProximalStationarity
      // and no longer halving (rounding, or a curvature far below eps).
      const bool slow = step > 0.5 * last_step;
      if (residual <= kProximalTolerance * scale ||
          (slow && residual <= kProximalStationarity * scale)) {
        break;
      }
      last_step = step;
      // The next centre moves on along d: to the first blocking constraint for zero
      // curvature (none on two steps in a row: unbounded), to the line minimum when slow.
      const double t = line_step(p, x, hmax, slow);
      unbounded_steps = t == std::numeric_limits<double>::infinity() ? unbounded_steps + 1 : 0;
      if (unbounded_steps >= 2) return fail(SolverStatus::unbounded, kReasonUnbounded);
      if (outer >= kMaxProximal) return fail(SolverStatus::max_iterations, kReasonProximal);
      if (t > 0.0 && t < std::numeric_limits<double>::infinity()) {
        xk_ = x + t * xk_;
      } else {
        xk_ = x;
      }
    }
    // NNLS can stop short of the LDP's optimum: its safeguard refuses a column that rounding
    // made enter with a non-positive coefficient, and when no other column may enter it ends
    // with that column's dual still positive, and the x it gives can then violate constraints
    // by far more than rounding: an x is optimal only if it satisfies them.
    if (!satisfies_constraints(p, x)) return fail(SolverStatus::numerical_error, kReasonViolates);
    info.status = SolverStatus::optimal;
    info.reason = nullptr;
    info.kkt_residual = stationarity(p, x);
  }

  enum class Factor { ok, rounding, not_positive };

  // In-place Cholesky factor of L_ (lower): not_positive if a pivot is not positive, rounding
  // if (for hmax > 0) the smallest pivot squared is at the rounding level of max H_ii.
  Factor factorise(double hmax) noexcept {
    Eigen::LLT<Eigen::Ref<MatrixX>> llt(L_);
    if (llt.info() != Eigen::Success) return Factor::not_positive;
    if (n_ == 0 || hmax == 0.0) return Factor::ok;
    const double pmin = L_.diagonal().minCoeff();
    return pmin * pmin > 1e2 * kEps * hmax ? Factor::ok : Factor::rounding;
  }

  // One LSI solve with the current factor (of H + eps_ I) and gradient gk_, x written on
  // success; the status is left in info.
  SolverStatus solve_ldp(const Problem& p, int nc, int max_iterations, SolveInfo& info,
                         Eigen::Ref<VectorX> x) noexcept {
    const int n = n_;
    auto L = L_.triangularView<Eigen::Lower>();
    f_ = -gk_;
    L.solveInPlace(f_);
    // Right-hand sides of the normalised LDP, divided by their largest magnitude sigma (undone
    // at the end), so the NNLS sees unit-scale data at any problem scale.
    auto G = E_.topLeftCorner(n, nc);
    double sigma = 0.0;
    for (int i = 0; i < nc; ++i) {
      h_[i] = norm_[i] == 0.0 ? 0.0 : h0_[i] / norm_[i] - G.col(i).dot(f_);
      sigma = std::max(sigma, std::abs(h_[i]));
    }
    if (sigma == 0.0) sigma = 1.0;
    E_.row(n).head(nc) = h_.head(nc).transpose() / sigma;
    sigma_ = sigma;

    // LDP -> NNLS:  min ||E u - e_{n+1}||, u >= 0.  With r = E u - e_{n+1}, the problem is
    // infeasible iff r = 0, else z = -r_{1..n} / r_{n+1}.
    // The cap holds per NNLS solve; info.iterations sums the outer iterations' solves.
    int iterations = 0;
    const NnlsOutcome outcome = nnls(nc, max_iterations, iterations);
    info.iterations += iterations;
    if (outcome == NnlsOutcome::max_iterations) {
      info.status = SolverStatus::max_iterations;
      info.reason = kReasonIterations;
      return info.status;
    }
    r_.noalias() = E_.leftCols(nc) * u_.head(nc);
    r_[n] -= 1.0;
    if (!(r_.norm() > 1e3 * kEps) || !(std::abs(r_[n]) > 1e3 * kEps)) {
      // u is a candidate Farkas vector; infeasibility is claimed only if it proves it.
      if (infeasibility_certified(p, nc)) {
        info.status = SolverStatus::infeasible;
        info.reason = nullptr;
      } else {
        info.status = SolverStatus::numerical_error;
        info.reason = kReasonUncertified;
      }
      return info.status;
    }
    // x = R^-1 (z + f) = L^-T (z + f).
    x = (-sigma / r_[n]) * r_.head(n) + f_;
    L.transpose().solveInPlace(x);
    polish(p, nc, x);
    info.status = SolverStatus::optimal;
    return info.status;
  }

  // NNLS's z = -sigma r / r_{n+1} divides by r_{n+1} = -1 / (1 + |z / sigma|^2), so z loses
  // digits in proportion to |z|^2 (far from the origin at unit data: |x| = 2e6 gave x to
  // 5e-6 relative). The passive set P of NNLS is the LDP's active set, and its optimum solves
  // G_P' z = h_P with z = G_P mu, mu >= 0: by Householder QR of G_P = Q R, mu = R^-1 R^-T h_P
  // and z = Q R^-T h_P, exact to cond(G_P) eps. The polished point replaces NNLS's if P is
  // independent (pivots above 1e-10 of the largest), mu >= 0 and it satisfies the
  // constraints; u_ then holds mu in NNLS's units (stationarity() reads it).
  void polish(const Problem& p, int nc, Eigen::Ref<VectorX> x) noexcept {
    const int n = n_;
    int count = 0;
    for (int j = 0; j < nc; ++j) {
      if (u_[j] <= 0.0) continue;
      if (count == n) return;  // more active columns than dimensions: dependent
      list_[static_cast<std::size_t>(count)] = j;
      W_.col(count).head(n) = E_.col(j).head(n);
      ++count;
    }
    if (count == 0) return;
    double rmax = 0.0;
    for (int k = 0; k < count; ++k) {
      auto v = W_.col(k).segment(k, n - k);
      const double alpha = v.norm();
      const double beta = v[0] > 0.0 ? -alpha : alpha;
      diag_[k] = beta;
      rmax = std::max(rmax, alpha);
      if (alpha == 0.0) return;
      v[0] -= beta;  // v = x - beta e1 stays below R's row k: reflector I - 2 v v' / v'v
      const double vv = v.squaredNorm();
      for (int c = k + 1; c < count; ++c) {
        auto y = W_.col(c).segment(k, n - k);
        y -= (2.0 * v.dot(y) / vv) * v;
      }
    }
    for (int k = 0; k < count; ++k)
      if (!(std::abs(diag_[k]) > 1e-10 * rmax)) return;
    // y = R^-T h_P (forward), z = Q [y; 0] (reflectors in reverse), mu = R^-1 y (backward).
    auto y = b_.head(n);
    for (int k = 0; k < count; ++k) {
      double v = h_[list_[static_cast<std::size_t>(k)]];
      for (int j = 0; j < k; ++j) v -= W_(j, k) * y[j];
      y[k] = v / diag_[k];
    }
    auto z = w_.head(n);  // w_ is recomputed by every NNLS iteration
    z.setZero();
    z.head(count) = y.head(count);
    for (int k = count - 1; k >= 0; --k) {
      auto v = W_.col(k).segment(k, n - k);
      auto t = z.segment(k, n - k);
      t -= (2.0 * v.dot(t) / v.squaredNorm()) * v;
    }
    auto mu = z_.head(count);
    for (int k = count - 1; k >= 0; --k) {
      double v = y[k];
      for (int j = k + 1; j < count; ++j) v -= W_(k, j) * mu[j];
      mu[k] = v / diag_[k];
      if (mu[k] < 0.0) return;
    }
    auto candidate = hd_.head(n);  // hd_ is recomputed before its next use
    candidate = z + f_;
    L_.triangularView<Eigen::Lower>().transpose().solveInPlace(candidate);
    if (!candidate.allFinite() || !satisfies_constraints(p, candidate)) return;
    x = candidate;
    const double to_nnls = -r_[n] / sigma_;  // stationarity() maps u back by sigma / -r_{n+1}
    for (int k = 0; k < count; ++k) u_[list_[static_cast<std::size_t>(k)]] = mu[k] * to_nnls;
  }

  // Farkas' lemma on the original data. NNLS ended with sum_i u_i L^-1 G_i' / |L^-1 G_i'| = 0
  // and a positive right-hand side: with unit normals a_i = G_i / |G_i|, offsets
  // c_i = h_i / |G_i| and y_i = u_i |G_i| / |L^-1 G_i'| >= 0, A'y = 0 and y'c > 0, which no x
  // satisfies (y'A x >= y'c for a feasible x, while |y'A x| <= |A'y| |x|). With A'y computed
  // from the problem itself, the certificate excludes every x with |x|_2 < y'c / |A'y|; it is
  // accepted when that radius exceeds 1/kFarkas times the problem's size (1 + the largest
  // |c_i|), far beyond any vertex of the constraints.
  bool infeasibility_certified(const Problem& p, int nc) noexcept {
    const int n = n_;
    auto ay = f_.head(n);  // f_ is recomputed before the next use
    ay.setZero();
    double ysum = 0.0, yc = 0.0, cmax = 0.0;
    for_each_side(p, [&](int i, int index, double sign, double rhs) {
      const double gnorm = index < m_ ? p.A.row(index).norm() : 1.0;
      if (i >= nc || gnorm == 0.0) return;
      const double c = rhs / gnorm;
      cmax = std::max(cmax, std::abs(c));
      const double y = norm_[i] > 0.0 ? u_[i] * gnorm / norm_[i] : 0.0;
      if (!(y > 0.0)) return;
      ysum += y;
      yc += y * c;
      if (index < m_) {
        ay += (y * sign / gnorm) * p.A.row(index).transpose();
      } else {
        ay[index - m_] += y * sign;
      }
    });
    if (!(ysum > 0.0) || !(yc > 0.0)) return false;
    return ay.norm() / ysum * (1.0 + cmax) <= kFarkas * yc / ysum;
  }

  // The line step of solvers/qp's proximal path along d (in xk_, curvature hd_) from x, where
  // the objective falls (slope < -1e-9 |g| |d|): with zero curvature (|H d| <= 1e-10 max H_ii
  // |d|) to the first constraint side turning against d (n'd < -1e-9 |d|, unit n), +inf if
  // none does (two in a row certify an unbounded problem); with curvature and `slow`, to the
  // minimum along d or that side if nearer. -1: no step.
  double line_step(const Problem& p, const Eigen::Ref<const VectorX>& x, double hmax,
                   bool slow) const noexcept {
    const auto& d = xk_;
    const double dinf = d.lpNorm<Eigen::Infinity>();
    if (!(dinf > 0.0)) return -1.0;
    const double d2 = d.norm();
    const double slope = p.g.dot(d) + x.dot(hd_);
    if (!(slope < -1e-9 * p.g.norm() * d2)) return -1.0;
    double t = std::numeric_limits<double>::infinity();
    if (!(hd_.lpNorm<Eigen::Infinity>() <= 1e-10 * hmax * dinf)) {
      const double curvature = d.dot(hd_);
      if (!slow || !(curvature > 0.0)) return -1.0;
      t = -slope / curvature;
    }
    for_each_side(p, [&](int, int index, double sign, double rhs) {
      const double norm = index < m_ ? p.A.row(index).norm() : 1.0;
      if (norm == 0.0) return;
      const double nd = (index < m_ ? sign * p.A.row(index).dot(d) : sign * d[index - m_]) / norm;
      const double nx = (index < m_ ? sign * p.A.row(index).dot(x) : sign * x[index - m_]) / norm;
      if (nd < -1e-9 * d2) t = std::min(t, std::max(0.0, nx - rhs / norm) / -nd);
    });
    return t;
  }

  // ||H x + g - G'lambda||_inf for the original H and g (the problem's own units), lambda the
  // LDP's multipliers mu_i = sigma u_i / (-r_{n+1}) of the unit columns L^-1 G_i' / |L^-1 G_i'|
  // mapped to x-space: lambda_i = mu_i / |L^-1 G_i'|.
  double stationarity(const Problem& p, const Eigen::Ref<const VectorX>& x) noexcept {
    const int n = n_;
    auto res = hd_.head(n);
    res.noalias() = p.H * x;
    res += p.g;
    const double scale = sigma_ / -r_[n];
    for_each_side(p, [&](int i, int index, double sign, double) {
      if (norm_[i] == 0.0 || u_[i] == 0.0) return;
      const double lambda = scale * u_[i] / norm_[i];
      if (index < m_) {
        res -= (lambda * sign) * p.A.row(index).transpose();
      } else {
        res[index - m_] -= lambda * sign;
      }
    });
    return res.lpNorm<Eigen::Infinity>();
  }

  // True if x satisfies every row and bound to 1e-7 relative to the data and x: the row's
  // |b| + |a| |x|, plus the largest finite bound of the problem, the scale of the LDP's
  // right-hand sides (a row with b = 0 at x ~ 0 is otherwise held to 1e-18, below round-off).
  // (On the property test's problems NNLS is within 1e-7 of that scale, not within 1e-9.)
  static bool satisfies_constraints(const Problem& p, const Eigen::Ref<const VectorX>& x) noexcept {
    constexpr double kRelative = 1e-7;
    double scale = 0.0;
    auto widen = [&](const VectorX& v) {
      for (Eigen::Index i = 0; i < v.size(); ++i) {
        if (std::abs(v[i]) < kInfinity) scale = std::max(scale, std::abs(v[i]));
      }
    };
    widen(p.lbA);
    widen(p.ubA);
    widen(p.lb);
    widen(p.ub);
    const double x_norm = x.norm();
    auto violated = [&](double value, double lo, double hi, double norm) {
      const double tol = kRelative * (norm * x_norm + scale);
      return (lo > -kInfinity && value < lo - tol - kRelative * std::abs(lo)) ||
             (hi < kInfinity && value > hi + tol + kRelative * std::abs(hi));
    };
    for (Eigen::Index k = 0; k < p.A.rows(); ++k) {
      if (violated(p.A.row(k).dot(x), p.lbA[k], p.ubA[k], p.A.row(k).norm())) return false;
    }
    for (Eigen::Index j = 0; j < x.size(); ++j) {
      if (violated(x[j], p.lb[j], p.ub[j], 1.0)) return false;
    }
    return true;
  }

  SolveInfo& infeasible(SolveInfo& info) noexcept {
    info.status = SolverStatus::infeasible;
    return info;
  }

  enum class NnlsOutcome { ok, max_iterations };

  // Lawson and Hanson's NNLS (algorithm 23.10) on E (n+1 x nc) and b = e_{n+1}, with the
  // least-squares subproblem on the passive columns solved by a Householder QR in W.
  NnlsOutcome nnls(int nc, int max_iterations, int& iterations) noexcept {
    const int rows = n_ + 1;
    auto E = E_.topLeftCorner(rows, nc);
    u_.head(nc).setZero();
    std::fill(passive_.begin(), passive_.begin() + nc, 0);
    int np = 0;
    int rejected = -1;  // a column refused by the safeguard below, barred until one enters
    const double wtol = 1e2 * kEps * std::sqrt(static_cast<double>(rows));
    for (;;) {
      // w = E'(b - E u), b = e_{n+1}: the dual vector; a positive entry can enter.
      r_.noalias() = E * u_.head(nc);
      r_ = -r_;
      r_[rows - 1] += 1.0;
      w_.head(nc).noalias() = E.transpose() * r_;
      int t = -1;
      double wmax = wtol;
      for (int j = 0; j < nc; ++j) {
        if (!passive_[static_cast<std::size_t>(j)] && j != rejected && w_[j] > wmax) {
          wmax = w_[j];
          t = j;
        }
      }
      if (t < 0 || np >= rows) return NnlsOutcome::ok;
      passive_[static_cast<std::size_t>(t)] = 1;
      ++np;
      for (;;) {
        if (++iterations > max_iterations) return NnlsOutcome::max_iterations;
        const int count = solve_passive(nc);
        bool all_positive = true;
        int t_pos = -1;
        for (int i = 0; i < count; ++i) {
          all_positive = all_positive && z_[i] > 0.0;
          if (list_[static_cast<std::size_t>(i)] == t) t_pos = i;
        }
        if (all_positive) {
          for (int i = 0; i < count; ++i) u_[list_[static_cast<std::size_t>(i)]] = z_[i];
          rejected = -1;
          break;
        }
        // Lawson and Hanson's safeguard: a column entering with a non-positive coefficient
        // (rounding on a nearly dependent column) is refused instead of cycling.
        if (t_pos >= 0 && z_[t_pos] <= 0.0 && u_[t] == 0.0) {
          passive_[static_cast<std::size_t>(t)] = 0;
          --np;
          rejected = t;
          break;
        }
        // Step from u towards z until the first passive coefficient reaches 0. That one
        // leaves exactly: in floating point u + alpha (z - u) can stay a denormal above 0,
        // and a column that never leaves repeats this step forever.
        double alpha = 1.0;
        int blocking = -1;
        for (int i = 0; i < count; ++i) {
          const int j = list_[static_cast<std::size_t>(i)];
          if (z_[i] > 0.0) continue;
          const double step = u_[j] / (u_[j] - z_[i]);  // in [0, 1]: u_j > 0 >= z_i
          if (blocking < 0 || step < alpha) {
            alpha = step;
            blocking = j;
          }
        }
        for (int i = 0; i < count; ++i) {
          const int j = list_[static_cast<std::size_t>(i)];
          u_[j] += alpha * (z_[i] - u_[j]);
          if (j == blocking) u_[j] = 0.0;
          if (u_[j] <= 0.0) {
            u_[j] = 0.0;
            passive_[static_cast<std::size_t>(j)] = 0;
            --np;
          }
        }
      }
    }
  }

  // Least squares min || E_P z - e_{n+1} || over the passive columns (in index order, listed
  // in list_), by Householder QR of E_P copied into W. Returns the number of passive columns.
  int solve_passive(int nc) noexcept {
    const int rows = n_ + 1;
    int count = 0;
    for (int j = 0; j < nc; ++j) {
      if (!passive_[static_cast<std::size_t>(j)]) continue;
      list_[static_cast<std::size_t>(count)] = j;
      W_.col(count) = E_.col(j).head(rows);
      ++count;
    }
    b_.setZero();
    b_[rows - 1] = 1.0;
    for (int k = 0; k < count; ++k) {
      auto v = W_.col(k).segment(k, rows - k);
      const double alpha = v.norm();
      if (alpha == 0.0) continue;
      const double beta = v[0] > 0.0 ? -alpha : alpha;
      v[0] -= beta;  // v = x - beta e1, reflector I - 2 v v' / v'v
      const double vv = v.squaredNorm();
      for (int c = k + 1; c < count; ++c) {
        auto y = W_.col(c).segment(k, rows - k);
        y -= (2.0 * v.dot(y) / vv) * v;
      }
      auto bb = b_.segment(k, rows - k);
      bb -= (2.0 * v.dot(bb) / vv) * v;
      v.setZero();
      v[0] = beta;  // R(k,k); below-diagonal entries are no longer needed
    }
    for (int k = count - 1; k >= 0; --k) {
      double s = b_[k];
      for (int c = k + 1; c < count; ++c) s -= W_(k, c) * z_[c];
      z_[k] = W_(k, k) != 0.0 ? s / W_(k, k) : 0.0;
    }
    return count;
  }

  LsiParams params_;
  int n_ = 0, m_ = 0;
  double eps_ = 0.0;    // proximal weight of this solve (0: H positive definite)
  double sigma_ = 1.0;  // scale of the LDP's right-hand sides in the last NNLS
  MatrixX L_, E_, W_;
  VectorX h_, h0_, norm_, f_, gk_, xk_, hd_, u_, w_, z_, r_, b_, diag_;
  std::vector<char> passive_;
  std::vector<int> list_;
};

}  // namespace
}  // namespace vfkit

VFKIT_SOLVER_PLUGIN(vfkit::LsiSolver, vfkit::LsiParams,
                    "Lawson-Hanson least squares with inequality constraints (LSI -> LDP -> NNLS)")
