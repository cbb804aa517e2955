// Fuzz target: the `qp` solver on fuzzed but well-formed problems, against an exact oracle.
//
// The bytes decode into a small dense strictly convex QP (1-4 variables, 0-4 rows)
//
//     min 0.5 y'Hy + g'y   s.t.  lbA <= A y <= ubA,  lb <= y <= ub
//
// with H = M M' + d I (d >= 0.05, so cond(H) is at most about 1300), rows and bounds of every
// kind (free, one-sided, two-sided, equality, a duplicated row), and in two of the four
// structure modes variables the qp eliminates from its factorisation: separable columns
// (diagonal H, at most one row), or slacks declared through Problem::slacks exactly as the
// controller builds them (coefficient -1 in one upper-bounded row, bounds [0, s_up]). The
// problem is then posed in x = s y for a scale s from 1e-4 to 1e2 (the controller's dq are
// 1e-3), so the solvers see H / s^2, g / s and bounds times s; answers are compared in y.
//
// The oracle enumerates every active set of at most n linearly independent constraint sides,
// solves each equality-constrained QP by the null-space method and keeps the feasible candidate
// of least objective: for a strictly convex QP that is the unique minimiser, and no candidate
// means the problem is infeasible. Checked for the qp solver (default, without structure
// exploitation, and with L^-T applied by triangular solves) and for lsi:
//  - optimal: x finite, feasible to 1e-8 (unit-normalised rows), objective and x equal to the
//    oracle's to 1e-6 relative, beyond which only what y's own violation can buy (by duality)
//    is excused; so must a warm re-solve of the same problem;
//  - infeasible: the oracle finds no point even with every inequality tightened by 1e-6;
//  - max_iterations, numerical_error, invalid_input: never from qp, on these small,
//    well-conditioned, well-formed problems; accepted from lsi, the comparison, which is held
//    to a solver's contract only (a correct answer or a reported failure).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include <vfkit/plugin_registry.h>
#include <vfkit/sdk/problem.h>
#include <vfkit/sdk/solver.h>

#include "fuzz_check.h"
#include "qp_oracle.h"

namespace {

using vfkit::Json;
using vfkit::MatrixX;
using vfkit::VectorX;
using vfkit::fuzz::brute_force;
using vfkit::fuzz::objective;
using vfkit::fuzz::Oracle;
using vfkit::fuzz::QpInstance;
using vfkit::fuzz::violation;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Reads the input a byte at a time; zeros once it is used up (so every input decodes).
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  int next() { return pos_ < size_ ? data_[pos_++] : 0; }
  // A value in [-range, range) in steps of range / 128: exact binary fractions.
  double signed_unit(double range) { return (next() - 128) * (range / 128.0); }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

// Two finite bounds or infinities of one kind: 0 free, 1 lower, 2 upper, 3 both, 4 equal.
void decode_bounds(Bytes& in, double& lo, double& hi) {
  const int kind = in.next() % 5;
  const double a = in.signed_unit(4.0);
  const double width = in.next() / 32.0;
  lo = kind == 1 || kind == 3 || kind == 4 ? a : -kInf;
  hi = kind == 2 ? a : kind == 3 ? a + width : kind == 4 ? a : kInf;
}

QpInstance decode(Bytes& in) {
  QpInstance p;
  p.n = 1 + in.next() % 4;
  p.m = in.next() % 5;
  p.scale = std::pow(10.0, in.next() % 7 - 4);
  const int mode = in.next() % 4;  // 0, 1 generic; 2 separable columns; 3 declared slacks
  const int n = p.n, m = p.m;
  MatrixX M(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) M(i, j) = in.signed_unit(2.0);
  }
  p.H = M * M.transpose();
  p.H.diagonal().array() += 0.05 + in.next() / 128.0;
  p.g.resize(n);
  for (int i = 0; i < n; ++i) p.g[i] = in.signed_unit(8.0);
  p.A.resize(m, n);
  p.lbA.resize(m);
  p.ubA.resize(m);
  for (int r = 0; r < m; ++r) {
    if (r > 0 && in.next() % 6 == 0) {  // a duplicate of the previous row: degenerate
      p.A.row(r) = p.A.row(r - 1);
      p.lbA[r] = p.lbA[r - 1];
      p.ubA[r] = p.ubA[r - 1];
      continue;
    }
    for (int j = 0; j < n; ++j) p.A(r, j) = in.signed_unit(2.0);
    decode_bounds(in, p.lbA[r], p.ubA[r]);
  }
  p.lb.resize(n);
  p.ub.resize(n);
  for (int i = 0; i < n; ++i) decode_bounds(in, p.lb[i], p.ub[i]);

  if (mode == 2) {  // the last k variables separable: diagonal H, at most one row
    const int k = std::min(n - 1, 1 + in.next() % 2);
    for (int j = n - k; j < n; ++j) {
      const double h = p.H(j, j);
      p.H.row(j).setZero();
      p.H.col(j).setZero();
      p.H(j, j) = h;
      const int keep = m > 0 ? in.next() % (m + 1) : 0;  // m: no row
      for (int r = 0; r < m; ++r) {
        if (r != keep) p.A(r, j) = 0.0;
      }
    }
  } else if (mode == 3 && m > 0 && n > 1) {  // declared slacks, as the controller builds them
    p.n_slack = std::min({n - 1, m, 1 + in.next() % 2});
    for (int k = 0; k < p.n_slack; ++k) {
      const int j = n - p.n_slack + k;
      const int row = k;  // slack k relaxes row k: A y - s <= ubA
      p.H.row(j).setZero();
      p.H.col(j).setZero();
      p.H(j, j) = 0.01 + in.next() / 16.0;
      p.g[j] = 0.0;
      p.A.col(j).setZero();
      p.A(row, j) = -1.0;
      p.lbA[row] = -kInf;
      if (!std::isfinite(p.ubA[row])) p.ubA[row] = in.signed_unit(4.0);
      p.lb[j] = 0.0;
      p.ub[j] = (1 + in.next()) / 64.0;
      p.slacks.push_back(vfkit::SlackLink{row, false});
    }
    // Rows relaxed by a slack are one-sided; the duplicate rule above may have copied one.
    for (int r = p.n_slack; r < m; ++r) {
      for (int k = 0; k < p.n_slack; ++k) p.A(r, n - p.n_slack + k) = 0.0;
    }
  }
  return p;
}

// The problem the solvers see: x = s y.
vfkit::Problem pose(const QpInstance& p) {
  vfkit::Problem q;
  vfkit::ProblemShape shape;
  shape.n_dq = p.n - p.n_slack;
  shape.n_slack = p.n_slack;
  shape.m_linear = p.m;
  q.resize(shape);
  const double s = p.scale;
  q.H = p.H / (s * s);
  q.g = p.g / s;
  q.A = p.A;
  auto scaled = [&](const VectorX& v, double infinity) {
    VectorX out = v * s;
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      if (std::isinf(v[i])) out[i] = infinity;
    }
    return out;
  };
  q.lbA = scaled(p.lbA, -vfkit::kInfinity);
  q.ubA = scaled(p.ubA, vfkit::kInfinity);
  q.lb = scaled(p.lb, -vfkit::kInfinity);
  q.ub = scaled(p.ub, vfkit::kInfinity);
  q.slacks = p.slacks;
  return q;
}

// Prints the problem (in y units) to stderr: the context of a failed check.
void print(const QpInstance& p) {
  std::fprintf(stderr, "problem: n %d (slacks %d), m %d, scale %g\n", p.n, p.n_slack, p.m, p.scale);
  for (int i = 0; i < p.n; ++i) {
    std::fprintf(stderr, "  H[%d] =", i);
    for (int j = 0; j < p.n; ++j) std::fprintf(stderr, " %.17g", p.H(i, j));
    std::fprintf(stderr, "   g = %.17g   y in [%.17g, %.17g]\n", p.g[i], p.lb[i], p.ub[i]);
  }
  for (int r = 0; r < p.m; ++r) {
    std::fprintf(stderr, "  A[%d] =", r);
    for (int j = 0; j < p.n; ++j) std::fprintf(stderr, " %.17g", p.A(r, j));
    std::fprintf(stderr, "   in [%.17g, %.17g]\n", p.lbA[r], p.ubA[r]);
  }
}

const QpInstance* g_current = nullptr;

// VFKIT_FUZZ_CHECK, printing the problem first.
#define CHECK(condition, ...)                                    \
  do {                                                           \
    if (!(condition) && g_current != nullptr) print(*g_current); \
    VFKIT_FUZZ_CHECK(condition, __VA_ARGS__);                    \
  } while (false)

struct Candidate {
  const char* name;
  vfkit::PluginPtr<vfkit::Solver> solver;
  bool warm;  // re-solve warm and expect the same answer
};

std::vector<Candidate>& candidates() {
  static const vfkit::PluginRegistry registry;
  static std::vector<Candidate> all = [] {
    std::vector<Candidate> c;
    c.push_back({"qp", registry.create_solver("qp", Json::object(), {}), true});
    c.push_back({"qp (exploit_structure false)",
                 registry.create_solver("qp", Json{{"exploit_structure", false}}, {}), true});
    c.push_back({"qp (explicit_inverse_max 0)",
                 registry.create_solver("qp", Json{{"explicit_inverse_max", 0}}, {}), false});
    c.push_back({"lsi", registry.create_solver("lsi", Json::object(), {}), false});
    return c;
  }();
  return all;
}

void check(const char* name, const QpInstance& p, const vfkit::SolveInfo& info, const VectorX& x,
           const Oracle& oracle) {
  const char* status = vfkit::to_string(info.status);
  switch (info.status) {
    case vfkit::SolverStatus::optimal: {
      CHECK(x.allFinite(), "%s: optimal with a non-finite x", name);
      const VectorX y = x / p.scale;
      const double ynorm = y.lpNorm<Eigen::Infinity>();
      const double v = violation(p, y, 0.0);
      if (std::getenv("VFKIT_FUZZ_VERBOSE") != nullptr || !oracle.feasible ||
          v > 1e-8 * (1.0 + ynorm)) {
        std::fprintf(stderr, "%s: optimal, y =", name);
        for (int i = 0; i < p.n; ++i) std::fprintf(stderr, " %.17g", y[i]);
        std::fprintf(stderr, "   oracle: %s", oracle.feasible ? "y =" : "infeasible");
        for (int i = 0; oracle.feasible && i < p.n; ++i)
          std::fprintf(stderr, " %.17g", oracle.y[i]);
        std::fprintf(stderr, "\n");
      }
      CHECK(v <= 1e-8 * (1.0 + ynorm), "%s: optimal but infeasible by %g", name, v);

      // The oracle's infeasibility is absolute (no point within 1e-6), the tolerance y is held
      // to relative to |y|: a problem infeasible by less than 1e-8 |y| (nearly opposite rows
      // with a direction free of every row: qp reached |y| = 2e16 on one infeasible by more
      // than 1e-6, regressions/qp_solver/optimal_at_2e16_on_a_nearly_feasible_problem) is
      // judged by the oracle loosened as much.
      if (!oracle.feasible) {
        const double loosen = std::max(1e-6, 1e-8 * (1.0 + ynorm));
        const Oracle loose = brute_force(p, -loosen);
        CHECK(loose.feasible, "%s: optimal, but no point satisfies the constraints loosened by %g",
              name, loosen);
        return;
      }
      // Within the tolerance above, y may violate a constraint and gain objective by it, by
      // at most `excuse` (duality: f(y) >= f* - sum u_i viol_i(y)); strong convexity then
      // bounds its distance: mu/2 |y - y*|^2 <= f(y) - f* + excuse, mu = lambda_min(H). At
      // vertices of nearly opposite rows the multipliers reach 1e12 and a violation of 4e-5
      // (within 1e-8 |y| at |y| = 2e6) moves lsi's objective by 1e-5 relative
      // (regressions/qp_solver/lsi_within_tolerance_at_an_ill_conditioned_vertex).
      const double f = objective(p, y);
      const double excuse = vfkit::fuzz::excused_gain(p, oracle, y);
      const double f_tol = 1e-6 * (1.0 + std::abs(oracle.f));
      CHECK(f - oracle.f <= f_tol && oracle.f - f <= f_tol + excuse,
            "%s: objective %.17g, the oracle's %.17g (excused by violation: %g)", name, f, oracle.f,
            excuse);
      const double dy = (y - oracle.y).lpNorm<Eigen::Infinity>();
      double dy_excused = 0.0;
      if (excuse > 0.0) {
        const double mu = Eigen::SelfAdjointEigenSolver<MatrixX>(p.H).eigenvalues()[0];
        dy_excused = std::sqrt(2.0 * (std::max(0.0, f - oracle.f) + excuse) / mu);
      }
      CHECK(dy <= 1e-6 * (1.0 + oracle.y.lpNorm<Eigen::Infinity>()) + dy_excused,
            "%s: x differs from the oracle's by %g (in y units; excused by violation: %g)", name,
            dy, dy_excused);
      return;
    }
    case vfkit::SolverStatus::infeasible: {
      const Oracle tight = brute_force(p, 1e-6);
      CHECK(!tight.feasible,
            "%s: infeasible, but y = [%g ...] satisfies the constraints tightened "
            "by 1e-6 (objective %g)",
            name, tight.y[0], tight.f);
      return;
    }
    default: {
      // qp must decide every such problem. lsi is the comparison, held to the weaker contract
      // of a solver: an answer or a reported failure. Its NNLS stops at Lawson and Hanson's
      // iteration cap before its proof of infeasibility on some infeasible problems, and
      // reports numerical_error where its safeguard stops it short of the optimum.
      CHECK(std::string(name) == "lsi",
            "%s: status %s (%d iterations) on a small well-formed "
            "problem",
            name, status, info.iterations);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  const QpInstance p = decode(in);
  const vfkit::Problem problem = pose(p);
  g_current = &p;
  const Oracle oracle = brute_force(p, 0.0);
  for (Candidate& c : candidates()) {
    c.solver->configure(problem.shape);
    c.solver->reset();
    VectorX x = VectorX::Zero(p.n);
    const vfkit::SolveInfo info = c.solver->solve(problem, x);
    check(c.name, p, info, x, oracle);
    if (c.warm && info.status == vfkit::SolverStatus::optimal) {
      VectorX again = x;
      const vfkit::SolveInfo warm = c.solver->solve(problem, again);
      CHECK(warm.status == vfkit::SolverStatus::optimal,
            "%s: optimal cold, %s warm on the same problem", c.name, vfkit::to_string(warm.status));
      // The warm answer is held to the oracle like the cold one. Not to the cold answer's
      // last digits: where the active rows are nearly parallel the hot start's equality
      // solve differs from the cold path by a few 1e-9 relative (regressions/qp_solver/
      // warm_start_near_parallel_rows: 2e-9 of |y| = 200).
      const std::string name = std::string(c.name) + " (warm re-solve)";
      check(name.c_str(), p, warm, again, oracle);
    }
  }
  return 0;
}
