#include "qp_oracle.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>

namespace vfkit::fuzz {

namespace {
// Fixed capacity (no heap allocation in the enumeration): n <= 4 variables, k <= 4 active.
using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 8, 8>;
using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 8, 1>;
}  // namespace

double objective(const QpInstance& p, const Eigen::Ref<const VectorX>& y) {
  double f = 0.0;
  for (int i = 0; i < p.n; ++i) f += y[i] * (0.5 * p.H.row(i).dot(y) + p.g[i]);
  return f;
}

double violation(const QpInstance& p, const Eigen::Ref<const VectorX>& y, double tighten) {
  double worst = 0.0;
  auto side = [&](double value, double norm, double lo, double hi) {
    const bool equality = lo == hi;
    const double t = equality ? 0.0 : tighten;
    if (norm == 0.0) {  // a zero row: 0 must lie within its bounds
      worst = std::max({worst, lo, -hi});
      return;
    }
    if (std::isfinite(lo)) worst = std::max(worst, (lo - value) / norm + t);
    if (std::isfinite(hi)) worst = std::max(worst, (value - hi) / norm + t);
  };
  for (int i = 0; i < p.n; ++i) side(y[i], 1.0, p.lb[i], p.ub[i]);
  for (int r = 0; r < p.m; ++r) side(p.A.row(r).dot(y), p.A.row(r).norm(), p.lbA[r], p.ubA[r]);
  return worst;
}

Oracle brute_force(const QpInstance& p, double tighten) {
  const int n = p.n;
  const int items = n + p.m;  // variables 0..n-1, then rows
  Oracle best;
  best.f = std::numeric_limits<double>::infinity();
  // Normal and bounds of every item.
  SmallMatrix normals = SmallMatrix::Zero(items, n);
  SmallVector lo(items), hi(items), norms(items);
  for (int it = 0; it < items; ++it) {
    if (it < n) {
      normals(it, it) = 1.0;
      lo[it] = p.lb[it];
      hi[it] = p.ub[it];
    } else {
      normals.row(it) = p.A.row(it - n);
      lo[it] = p.lbA[it - n];
      hi[it] = p.ubA[it - n];
    }
    norms[it] = normals.row(it).norm();
  }
  int active[8];  // item * 3 + side (1 lower, 2 upper)
  int k = 0;
  SmallMatrix N, K;
  SmallVector b, rhs, sol, y;
  const auto leaf = [&] {
    N.resize(k, n);
    b.resize(k);
    for (int a = 0; a < k; ++a) {
      const int it = active[a] / 3;
      const int side = active[a] % 3;
      const double t = lo[it] == hi[it] ? 0.0 : tighten * norms[it];
      N.row(a) = normals.row(it);
      b[a] = side == 1 ? lo[it] + t : hi[it] - t;
    }
    K.setZero(n + k, n + k);
    K.topLeftCorner(n, n) = p.H;
    K.topRightCorner(n, k) = N.transpose();
    K.bottomLeftCorner(k, n) = N;
    rhs.resize(n + k);
    rhs.head(n) = -p.g;
    rhs.tail(k) = b;
    // With H positive definite, K is singular exactly when the active normals are dependent.
    Eigen::FullPivLU<SmallMatrix> lu(K);
    lu.setThreshold(1e-10);
    if (!lu.isInvertible()) return;
    sol = lu.solve(rhs);
    y = sol.head(n);
    if (!y.allFinite()) return;
    if (violation(p, y, tighten) > 1e-9 * (1.0 + y.lpNorm<Eigen::Infinity>())) return;
    const double f = objective(p, y);
    if (f < best.f) {
      best.feasible = true;
      best.f = f;
      best.y = y;
    }
  };
  const auto visit = [&](const auto& self, int it) -> void {
    if (it == items) {
      leaf();
      return;
    }
    // Inactive (the final feasibility test still enforces it), or active on a finite side;
    // an equality has one side. Zero rows are never active.
    self(self, it + 1);
    if (k == n || norms[it] == 0.0) return;
    for (int side : {1, 2}) {
      if (!std::isfinite(side == 1 ? lo[it] : hi[it])) continue;
      if (side == 2 && lo[it] == hi[it]) continue;
      active[k++] = it * 3 + side;
      self(self, it + 1);
      --k;
    }
  };
  visit(visit, 0);
  return best;
}

}  // namespace vfkit::fuzz
