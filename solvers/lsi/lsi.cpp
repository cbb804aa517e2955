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

#include "vfkit/errors.h"
#include "vfkit/plugin.h"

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
    f_ = VectorX::Zero(n_);
    u_ = VectorX::Zero(nc);
    w_ = VectorX::Zero(nc);
    z_ = VectorX::Zero(n_ + 1);
    r_ = VectorX::Zero(n_ + 1);
    W_ = MatrixX::Zero(n_ + 1, n_ + 1);
    b_ = VectorX::Zero(n_ + 1);
    passive_.assign(static_cast<std::size_t>(nc), 0);
    list_.assign(static_cast<std::size_t>(nc), 0);
  }

  SolveInfo do_solve(const Problem& p, Eigen::Ref<VectorX> x) noexcept override {
    SolveInfo info;
    const int n = n_;
    // H = L L' = R'R with R = L': 0.5 x'Hx + g'x = 0.5 ||R x - f||^2 + const, f = -L^-1 g.
    L_ = p.H;
    Eigen::LLT<Eigen::Ref<MatrixX>> llt(L_);
    if (llt.info() != Eigen::Success) {
      info.status = SolverStatus::numerical_error;
      return info;
    }
    auto L = L_.triangularView<Eigen::Lower>();
    f_ = -p.g;
    L.solveInPlace(f_);

    // One-sided constraints G x >= h as columns of E (normals) and entries of h.
    int nc = 0;
    auto push = [&](auto normal, double rhs) {
      E_.col(nc).head(n) = normal;
      h_[nc] = rhs;
      ++nc;
    };
    for (int k = 0; k < m_; ++k) {
      if (p.lbA[k] > -kInfinity) push(p.A.row(k).transpose(), p.lbA[k]);
      if (p.ubA[k] < kInfinity) push(-p.A.row(k).transpose(), -p.ubA[k]);
    }
    for (int j = 0; j < n; ++j) {
      if (p.lb[j] > -kInfinity) push(VectorX::Unit(n, j), p.lb[j]);
      if (p.ub[j] < kInfinity) push(-VectorX::Unit(n, j), -p.ub[j]);
    }
    if (p.lbA.size() > 0 && (p.lbA.array() >= kInfinity).any()) return infeasible(info);
    if (p.ubA.size() > 0 && (p.ubA.array() <= -kInfinity).any()) return infeasible(info);

    // LDP in z = R x - f:  min ||z||  s.t.  G R^-1 z >= h - G R^-1 f.  Column i of E becomes
    // L^-1 G_i' (= (G_i R^-1)'); each column is normalised and the right-hand sides scaled
    // by their largest magnitude, so the NNLS below sees unit-scale data at any problem scale.
    auto G = E_.topLeftCorner(n, nc);
    L.solveInPlace(G);
    double sigma = 0.0;
    for (int i = 0; i < nc; ++i) {
      h_[i] -= G.col(i).dot(f_);
      const double norm = G.col(i).norm();
      if (norm == 0.0) {
        if (h_[i] > 0.0) return infeasible(info);
        h_[i] = 0.0;
        continue;
      }
      G.col(i) /= norm;
      h_[i] /= norm;
      sigma = std::max(sigma, std::abs(h_[i]));
    }
    if (sigma == 0.0) sigma = 1.0;
    E_.row(n).head(nc) = h_.head(nc).transpose() / sigma;

    // LDP -> NNLS:  min ||E u - e_{n+1}||, u >= 0.  With r = E u - e_{n+1}, the problem is
    // infeasible iff r = 0, else z = -r_{1..n} / r_{n+1}.
    const int max_iterations = params_.max_iterations > 0 ? params_.max_iterations : 3 * nc + 10;
    const NnlsOutcome outcome = nnls(nc, max_iterations, info.iterations);
    if (outcome == NnlsOutcome::max_iterations) {
      info.status = SolverStatus::max_iterations;
      return info;
    }
    r_.noalias() = E_.leftCols(nc) * u_.head(nc);
    r_[n] -= 1.0;
    if (!(r_.norm() > 1e3 * kEps) || !(std::abs(r_[n]) > 1e3 * kEps)) return infeasible(info);
    // x = R^-1 (z + f) = L^-T (z + f).
    x = (-sigma / r_[n]) * r_.head(n) + f_;
    L_.triangularView<Eigen::Lower>().transpose().solveInPlace(x);
    // NNLS can stop short of the LDP's optimum: its safeguard refuses a column that rounding
    // made enter with a non-positive coefficient, and when no other column may enter it ends
    // with that column's dual still positive. The x it gives then violates constraints (found
    // by tests/fuzz/fuzz_qp_solver: infeasible by 23 at a scale of 10); never call it optimal.
    info.status =
        satisfies_constraints(p, x) ? SolverStatus::optimal : SolverStatus::numerical_error;
    return info;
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
        double alpha = 1.0;
        for (int i = 0; i < count; ++i) {
          const int j = list_[static_cast<std::size_t>(i)];
          if (z_[i] <= 0.0) alpha = std::min(alpha, u_[j] / (u_[j] - z_[i]));
        }
        for (int i = 0; i < count; ++i) {
          const int j = list_[static_cast<std::size_t>(i)];
          u_[j] += alpha * (z_[i] - u_[j]);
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
  MatrixX L_, E_, W_;
  VectorX h_, f_, u_, w_, z_, r_, b_;
  std::vector<char> passive_;
  std::vector<int> list_;
};

}  // namespace
}  // namespace vfkit

VFKIT_SOLVER_PLUGIN(vfkit::LsiSolver, vfkit::LsiParams,
                    "Lawson-Hanson least squares with inequality constraints (LSI -> LDP -> NNLS)")
