#include "vfkit/sdk/problem.h"

#include <algorithm>
#include <cmath>

namespace vfkit {

void Problem::resize(const ProblemShape& new_shape) {
  shape = new_shape;
  const int n = shape.n();
  const int m = shape.m_linear;
  H.setZero(n, n);
  g.setZero(n);
  A.setZero(m, n);
  lbA.setConstant(m, -kInfinity);
  ubA.setConstant(m, kInfinity);
  lb.setConstant(n, -kInfinity);
  ub.setConstant(n, kInfinity);
  slacks.assign(static_cast<std::size_t>(shape.n_slack), SlackLink{});
}

double Problem::objective(const Eigen::Ref<const VectorX>& x) const noexcept {
  // x'Hx without a temporary vector: sum over the upper triangle. Up to kScalarSize variables as
  // plain loops: Eigen's vectorised dot costs more in set-up per column than the arithmetic.
  constexpr Eigen::Index kScalarSize = 16;
  const Eigen::Index n = H.cols();
  double quadratic = 0.0;
  if (n <= kScalarSize) {
    const double* xd = x.data();
    double linear = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) {
      const double* hj = H.data() + j * n;
      double below = 0.0;
      for (Eigen::Index i = 0; i < j; ++i) below += hj[i] * xd[i];
      quadratic += xd[j] * (below * 2.0 + hj[j] * xd[j]);
      linear += g[j] * xd[j];
    }
    return 0.5 * quadratic + linear;
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    quadratic += x[j] * (H.col(j).head(j).dot(x.head(j)) * 2.0 + H(j, j) * x[j]);
  }
  return 0.5 * quadratic + g.dot(x);
}

double Problem::linear_violation(const Eigen::Ref<const VectorX>& x) const noexcept {
  // A side at +-kInfinity is no side: with |a'x| past 1e20 (a fuzzed row of 6e117) comparing
  // with the sentinel reported a violation of 6e112 for a satisfied one-sided row.
  auto excess = [](double lo, double v, double hi) {
    return std::max(lo > -kInfinity ? lo - v : 0.0, hi < kInfinity ? v - hi : 0.0);
  };
  double worst = 0.0;
  for (Eigen::Index i = 0; i < x.size(); ++i) worst = std::max(worst, excess(lb[i], x[i], ub[i]));
  for (Eigen::Index r = 0; r < A.rows(); ++r) {
    worst = std::max(worst, excess(lbA[r], A.row(r).dot(x), ubA[r]));
  }
  return worst;
}

}  // namespace vfkit
