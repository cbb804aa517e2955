#include "qp_oracle.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/QR>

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
  SmallMatrix N, Q, reduced;
  SmallVector b, yp, w, y, u;
  Eigen::ColPivHouseholderQR<SmallMatrix> qr(8, 8);
  const auto leaf = [&] {
    N.resize(k, n);
    b.resize(k);
    for (int a = 0; a < k; ++a) {
      const int it = active[a] / 3;
      const int side = active[a] % 3;
      const double t = lo[it] == hi[it] ? 0.0 : tighten * norms[it];
      N.row(a) = normals.row(it) / norms[it];
      b[a] = (side == 1 ? lo[it] + t : hi[it] - t) / norms[it];
    }
    // The null-space method, whose error is governed by the conditioning of the unit normals
    // and of the reduced Hessian (the KKT matrix's also carries the multipliers' size: cond 1e10
    // and objectives wrong in the 6th digit at vertices of nearly opposite rows). With
    // N' P = Q R: y = yp + Z w, yp = Q1 R^-T P' b satisfies N y = b, Z = Q2 spans null(N),
    // and w minimises the objective over that plane: (Z'HZ) w = -Z'(g + H yp).
    yp.setZero(n);
    Q = SmallMatrix::Identity(n, n);
    if (k > 0) {
      qr.compute(N.transpose());
      qr.setThreshold(1e-10);
      if (qr.rank() < k) return;  // dependent normals
      Q = qr.householderQ();
      w = qr.colsPermutation().transpose() * b;
      qr.matrixR().topLeftCorner(k, k).triangularView<Eigen::Upper>().transpose().solveInPlace(w);
      yp = Q.leftCols(k) * w;
    }
    y = yp;
    if (k < n) {
      const auto Z = Q.rightCols(n - k);
      reduced = Z.transpose() * p.H * Z;
      w = -(Z.transpose() * (p.g + p.H * yp));
      w = reduced.ldlt().solve(w);
      y += Z * w;
    }
    if (!y.allFinite()) return;
    if (violation(p, y, tighten) > 1e-9 * (1.0 + y.lpNorm<Eigen::Infinity>())) return;
    const double f = objective(p, y);
    if (f < best.f) {
      best.feasible = true;
      best.f = f;
      best.y = y;
      // The multipliers of the unit normals: N'u = Hy + g, u = P R^-1 Q1' (Hy + g).
      best.u.setZero(items);
      if (k > 0) {
        w = Q.leftCols(k).transpose() * (p.H * y + p.g);
        qr.matrixR().topLeftCorner(k, k).triangularView<Eigen::Upper>().solveInPlace(w);
        u = qr.colsPermutation() * w;
        for (int a = 0; a < k; ++a) best.u[active[a] / 3] = std::abs(u[a]);
      }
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

double excused_gain(const QpInstance& p, const Oracle& oracle,
                    const Eigen::Ref<const VectorX>& y) {
  double gain = 0.0;
  auto add = [&](double multiplier, double value, double norm, double lo, double hi) {
    if (multiplier == 0.0 || norm == 0.0) return;
    const double below = std::isfinite(lo) ? (lo - value) / norm : 0.0;
    const double above = std::isfinite(hi) ? (value - hi) / norm : 0.0;
    gain += multiplier * std::max({0.0, below, above});
  };
  for (int i = 0; i < p.n; ++i) add(oracle.u[i], y[i], 1.0, p.lb[i], p.ub[i]);
  for (int r = 0; r < p.m; ++r)
    add(oracle.u[p.n + r], p.A.row(r).dot(y), p.A.row(r).norm(), p.lbA[r], p.ubA[r]);
  return gain;
}

}  // namespace vfkit::fuzz
