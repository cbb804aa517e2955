// Fuzz target: the `sqp` solver (NLopt SLSQP and the plugin's own wrapper: change of
// variables, slack column scaling, Gauss-Newton restoration, passes, time cap, its KKT and
// Farkas checks) on fuzzed but well-formed convex nonlinear problems, judged by certificates.
//
// The bytes decode into a small problem in the form of core/include/vfkit/sdk/problem.h over
// y = [dq; s]:
//
//     min 0.5 y'Hy + g'y   s.t.  lbA <= A y <= ubA,  c_j(y) <= 0,  lb <= y <= ub
//
// with 1-4 dq, H's dq block M M' + d I (d >= 0.05), 0-3 linear rows over dq (upper, lower,
// two-sided, equality), 1-3 nonlinear constraints shaped like the primitives' nonlinear
// forms: a ball 0.5 (|C dq + e|^2 - r^2) <= 0 with C of 1-3 rows (one or two rows: a slab or
// a cylinder; the controller's stay_on_point, move_along_line, port) or an affine a'dq <= b
// (the plane of stay_above_plane, passed as a nonlinear constraint). Any upper-bounded row
// and any nonlinear constraint may be relaxed by a slack declared as the controller declares
// one (core/src/controller.cpp, size_problem and evaluate): coefficient -1 on its row (the
// linear row's A entry, or dc/ds = -1), in no other row, bounds [0, s_up], its own diagonal
// entry of H (2^-40 to 2^7: nearly free to stiff; the configs' soft port is 2e-18 in these
// units), g = 0. The dq box is always finite, as the controller's step bounds are. Half of
// the inputs plant a point strictly inside every curved constraint and satisfying every row
// ("planted": the problem is feasible, and Slater's condition holds, so KKT multipliers
// exist); the others are free and often infeasible (a ball that misses the box or a row).
//
// The problem is posed in the solver's units for a scale s from 1e-4 to 1e2: dq and the
// slacks of linear rows and affine constraints are x = s y, a ball's slack (length^2, as
// the controller's 0.5 |e|^2 <= 0.5 r^2 + s) is x = s^2 y; H, g, A, bounds and the
// constraint data follow, so that f and every constraint are the same functions of y.
//
// Checks (nlp_oracle.h derives the certificates):
//  - optimal: x finite; y feasible to kFeasibility (1 + |y|) as distances in y units; and
//    the Lagrangian duality gap of y, with multipliers found by NNLS on the near-active
//    constraints, at most kGap times the objective's natural size. The gap bounds f(y) - f*
//    from above for any multipliers, so a suboptimal y cannot pass, and for the exact
//    optimum it is 0 (KKT holds: the problem is convex and, planted, strictly feasible).
//    A warm re-solve of the same problem, if optimal, is held to the same checks.
//  Solvers: sqp with max_time 10 (the time cap out of the way) cold, then warm from its own
//  answer; and one of eight settings picked by the byte after the problem (the defaults with
//  the 1 ms CPU cap, diagonal, none, max_passes 1, tolerance 1e-6, the wall-clock cap,
//  max_iterations 5 and 7).
//  - infeasible: never on a planted problem; otherwise confirmed by a Farkas certificate at
//    the returned point where one is found (counted "proved"), else counted "unconfirmed".
//  - max_iterations: a reported failure; x must be finite and within the bounds (the
//    plugin's documented fail-safe). numerical_error: a reported failure, x not used.
//  - invalid_input: only when the equality rows and fixed variables outnumber the variables
//    (SLSQP takes at most n equalities); otherwise a failure of the check.
// Every status is counted per solver setting; the counts and the largest relative
// violation and gap seen are printed at exit and at every power of two of inputs.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <vfkit/plugin_registry.h>
#include <vfkit/sdk/problem.h>
#include <vfkit/sdk/solver.h>

#include "fuzz_check.h"
#include "nlp_oracle.h"

namespace {

using vfkit::Json;
using vfkit::MatrixX;
using vfkit::VectorX;
using vfkit::fuzz::NlConstraint;
using vfkit::fuzz::NlpInstance;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Feasibility of an `optimal` answer, as a distance in y units relative to 1 + |y|. sqp
// accepts a violation of feasibility_tolerance (1e-9) in its scaled variables z, where a unit
// is sigma (the size of the start, step and violation in T^-1 units) and a step of z moves x
// by sigma |T|: up to about 1e2 times 1e-9 here (|T| <= 1/sqrt(0.05) on dq, slack columns
// scaled so that they move their row at most 100 times as much as dq does). The controller's
// own check (kFeasibilityTolerance 1e-9 in m or rad) is absolute; at its scales (dq ~ 1e-3,
// s <= 1e-2 here) that is 1e-7 or more relative, the same bound. Measured after the sqp fixes
// this target found (docs/safety.md): at most 8.9e-10 on 5755 replayed inputs; the wrong
// answers it caught were 2e-7 to 1 (relative).
constexpr double kFeasibility = 1e-7;
// Duality gap of an `optimal` answer relative to 1 + |f| + |grad f| (1 + |y|): a first-order
// change of f under the feasibility error above is |grad f| times it, and sqp's stationarity
// test (kkt_tolerance 1e-7 relative in z) contributes its square. A wrong active set or a
// stop short of the optimum is off by orders more (self_test: 0.01 rad along a ball gives
// 2.5e-4 relative).
constexpr double kGap = 1e-7;
// `preconditioning: none` is not scale-invariant by design: one scale sigma for variables in
// m and in m^2 (a ball's slack), so its KKT test is relative to the largest of them and a
// nearly free slack's optimality can sit below it (regressions/nonlinear/
// none_slack_below_kkt_test: 8.5e-5). It is held to feasibility and to this gap only.
constexpr double kGapUnscaled = 1e-3;

// Reads the input a byte at a time; zeros once it is used up (so every input decodes).
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  int next() { return pos_ < size_ ? data_[pos_++] : 0; }
  std::size_t position() const { return pos_; }
  // A value in [-range, range) in steps of range / 128: exact binary fractions.
  double signed_unit(double range) { return (next() - 128) * (range / 128.0); }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

// A slack column for the constraint that `link` names: H entry 2^-40..2^7, bounds [0, up].
int add_slack(NlpInstance& p, Bytes& in, const vfkit::SlackLink& link, double var_scale,
              std::vector<double>& h, std::vector<double>& up, std::vector<double>& vs) {
  const int index = p.n_dq + static_cast<int>(p.slacks.size());
  p.slacks.push_back(link);
  const int exponent = in.next() % 48 - 40;  // two statements: the order of reads is fixed
  const double mantissa = 1.0 + (in.next() % 4) / 4.0;
  h.push_back(std::ldexp(mantissa, exponent));
  up.push_back((1 + in.next()) / 64.0);
  vs.push_back(var_scale);
  return index;
}

NlpInstance decode(Bytes& in) {
  NlpInstance p;
  const int n_dq = 1 + in.next() % 4;
  const int m = in.next() % 4;
  const int m_nl = 1 + in.next() % 3;
  p.scale = std::pow(10.0, in.next() % 7 - 4);
  const double s = p.scale;
  p.planted = in.next() % 2 == 1;
  p.n_dq = n_dq;
  p.m = m;

  MatrixX M(n_dq, n_dq);
  for (int i = 0; i < n_dq; ++i) {
    for (int j = 0; j < n_dq; ++j) M(i, j) = in.signed_unit(2.0);
  }
  MatrixX Hdq = M * M.transpose();
  Hdq.diagonal().array() += 0.05 + in.next() / 128.0;
  VectorX gdq(n_dq), lb(n_dq), ub(n_dq), yp(n_dq);
  for (int i = 0; i < n_dq; ++i) gdq[i] = in.signed_unit(8.0);
  for (int i = 0; i < n_dq; ++i) {
    lb[i] = in.signed_unit(4.0);
    const double width = in.next() / 32.0;  // 0: a fixed variable
    ub[i] = lb[i] + width;
    yp[i] = lb[i] + width * (1 + in.next() % 255) / 256.0;
  }

  // Slack columns, in the order their rows are decoded.
  std::vector<double> slack_h, slack_up, slack_vs;
  MatrixX A = MatrixX::Zero(m, n_dq);
  VectorX lbA(m), ubA(m);
  std::vector<int> row_slack(static_cast<std::size_t>(m), -1);
  for (int r = 0; r < m; ++r) {
    for (int j = 0; j < n_dq; ++j) A(r, j) = in.signed_unit(2.0);
    const int kind = in.next() % 4;  // 0 upper, 1 lower, 2 two-sided, 3 equality
    const double v = A.row(r).dot(yp);
    const double margin = (1 + in.next()) / 64.0;
    const double other = (1 + in.next()) / 64.0;
    const double a = p.planted ? v : in.signed_unit(4.0);
    const double lo = p.planted ? v - margin : a;
    const double hi = p.planted ? v + margin : a + other;
    lbA[r] = kind == 1 || kind == 2 ? lo : kind == 3 ? a : -kInf;
    ubA[r] = kind == 0 ? hi : kind == 2 ? (p.planted ? v + other : hi) : kind == 3 ? a : kInf;
    if (kind == 0 && in.next() % 3 == 0) {
      row_slack[static_cast<std::size_t>(r)] =
          add_slack(p, in, vfkit::SlackLink{r, false}, s, slack_h, slack_up, slack_vs);
    }
  }
  for (int j = 0; j < m_nl; ++j) {
    NlConstraint c;
    const int kind = in.next() % 4;  // 0-2: a ball with 1-3 rows in C; 3: affine
    c.ball = kind < 3;
    const int k = c.ball ? kind + 1 : 1;
    c.C.resize(k, n_dq);
    for (int i = 0; i < k; ++i) {
      for (int q = 0; q < n_dq; ++q) c.C(i, q) = in.signed_unit(2.0);
    }
    const double margin = (1 + in.next()) / 64.0;
    if (c.ball) {
      c.e.resize(k);
      for (int i = 0; i < k; ++i) c.e[i] = in.signed_unit(4.0);
      c.r = p.planted ? (c.C * yp + c.e).norm() + margin : margin;
    } else {
      c.r = p.planted ? c.C.row(0).dot(yp) + margin : in.signed_unit(4.0);
    }
    if (in.next() % 2 == 0) {
      c.slack = add_slack(p, in, vfkit::SlackLink{j, true}, c.ball ? s * s : s, slack_h, slack_up,
                          slack_vs);
    }
    p.nl.push_back(c);
  }

  const int n_slack = static_cast<int>(p.slacks.size());
  const int n = n_dq + n_slack;
  p.n = n;
  p.H = MatrixX::Zero(n, n);
  p.H.topLeftCorner(n_dq, n_dq) = Hdq;
  p.g = VectorX::Zero(n);
  p.g.head(n_dq) = gdq;
  p.lb.resize(n);
  p.ub.resize(n);
  p.lb.head(n_dq) = lb;
  p.ub.head(n_dq) = ub;
  p.var_scale = VectorX::Constant(n, s);
  for (int k = 0; k < n_slack; ++k) {
    const int v = n_dq + k;
    p.H(v, v) = slack_h[static_cast<std::size_t>(k)];
    p.lb[v] = 0.0;
    p.ub[v] = slack_up[static_cast<std::size_t>(k)];
    p.var_scale[v] = slack_vs[static_cast<std::size_t>(k)];
  }
  p.A = MatrixX::Zero(m, n);
  p.A.leftCols(n_dq) = A;
  for (int r = 0; r < m; ++r) {
    const int v = row_slack[static_cast<std::size_t>(r)];
    if (v >= 0) p.A(r, v) = -1.0;
  }
  p.lbA = lbA;
  p.ubA = ubA;
  p.y_planted = VectorX::Zero(n);
  p.y_planted.head(n_dq) = yp;
  return p;
}

// The nonlinear constraints in the solver's units, evaluated as the controller evaluates
// its primitives' (allocation-free loops): 0.5 (|C dq + e|^2 - r^2) - s or a'dq - b - s.
class Constraints final : public vfkit::NonlinearConstraints {
 public:
  struct Row {
    bool ball = true;
    MatrixX C;
    VectorX e;
    double r = 0.0;
    int slack = -1;
  };
  std::vector<Row> rows;
  int n_dq = 0;

  bool evaluate(const Eigen::Ref<const VectorX>& x, Eigen::Ref<VectorX> c,
                Eigen::Ref<MatrixX> dc_dx) const noexcept override {
    dc_dx.setZero();
    for (std::size_t j = 0; j < rows.size(); ++j) {
      const Row& row = rows[j];
      const auto jj = static_cast<Eigen::Index>(j);
      double v = 0.0;
      if (row.ball) {
        for (Eigen::Index i = 0; i < row.C.rows(); ++i) {
          double e = row.e[i];
          for (int q = 0; q < n_dq; ++q) e += row.C(i, q) * x[q];
          v += 0.5 * e * e;
          for (int q = 0; q < n_dq; ++q) dc_dx(jj, q) += row.C(i, q) * e;
        }
        v -= 0.5 * row.r * row.r;
      } else {
        for (int q = 0; q < n_dq; ++q) {
          v += row.C(0, q) * x[q];
          dc_dx(jj, q) = row.C(0, q);
        }
        v -= row.r;
      }
      if (row.slack >= 0) {
        v -= x[row.slack];
        dc_dx(jj, row.slack) = -1.0;
      }
      c[jj] = v;
    }
    return c.allFinite() && dc_dx.allFinite();
  }
};

// The problem the solver sees (x = var_scale .* y; see the file comment).
struct Posed {
  vfkit::Problem problem;
  Constraints constraints;
};

void pose(const NlpInstance& p, Posed& out) {
  vfkit::Problem& q = out.problem;
  vfkit::ProblemShape shape;
  shape.n_dq = p.n_dq;
  shape.n_slack = p.n - p.n_dq;
  shape.m_linear = p.m;
  shape.m_nonlinear = static_cast<int>(p.nl.size());
  q.resize(shape);
  const double s = p.scale;
  const VectorX& vs = p.var_scale;
  q.H = p.H.cwiseQuotient(vs * vs.transpose());
  q.g = p.g.cwiseQuotient(vs);
  q.lb = p.lb.cwiseProduct(vs);
  q.ub = p.ub.cwiseProduct(vs);
  for (int r = 0; r < p.m; ++r) {
    q.A.row(r) = s * p.A.row(r).cwiseQuotient(vs.transpose());
    q.lbA[r] = std::isinf(p.lbA[r]) ? -vfkit::kInfinity : s * p.lbA[r];
    q.ubA[r] = std::isinf(p.ubA[r]) ? vfkit::kInfinity : s * p.ubA[r];
  }
  q.slacks = p.slacks;
  out.constraints.n_dq = p.n_dq;
  out.constraints.rows.clear();
  for (const NlConstraint& c : p.nl) {
    Constraints::Row row;
    row.ball = c.ball;
    row.C = c.C;
    row.e = c.ball ? VectorX(s * c.e) : VectorX();
    row.r = s * c.r;
    row.slack = c.slack;
    out.constraints.rows.push_back(row);
  }
  q.nonlinear = &out.constraints;
}

void print(const NlpInstance& p) {
  std::fprintf(stderr, "problem: n_dq %d, n %d, m %d, nonlinear %zu, scale %g, %s\n", p.n_dq, p.n,
               p.m, p.nl.size(), p.scale, p.planted ? "planted" : "free");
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
  for (std::size_t j = 0; j < p.nl.size(); ++j) {
    const NlConstraint& c = p.nl[j];
    std::fprintf(stderr, "  c[%zu]: %s, slack %d, r/b %.17g\n", j, c.ball ? "ball" : "affine",
                 c.slack, c.r);
    for (Eigen::Index i = 0; i < c.C.rows(); ++i) {
      std::fprintf(stderr, "    C[%ld] =", static_cast<long>(i));
      for (Eigen::Index q = 0; q < c.C.cols(); ++q) std::fprintf(stderr, " %.17g", c.C(i, q));
      if (c.ball) std::fprintf(stderr, "   e = %.17g", c.e[i]);
      std::fprintf(stderr, "\n");
    }
  }
}

const NlpInstance* g_current = nullptr;
const std::uint8_t* g_data = nullptr;  // the input, printed with a new worst case
std::size_t g_size = 0;

// Prints the input in hex (it may not be kept in the corpus: it added no coverage).
void print_input(const char* what, double value) {
  std::fprintf(stderr, "fuzz_nonlinear: new worst %s %.3g, input:", what, value);
  for (std::size_t i = 0; i < g_size; ++i) std::fprintf(stderr, "%02x", g_data[i]);
  std::fprintf(stderr, "\n");
}

// VFKIT_FUZZ_CHECK, printing the problem first.
#define CHECK(condition, ...)                                    \
  do {                                                           \
    if (!(condition) && g_current != nullptr) print(*g_current); \
    VFKIT_FUZZ_CHECK(condition, __VA_ARGS__);                    \
  } while (false)

// What the solvers said, per setting; printed at exit (libFuzzer exits through exit()).
// Entries of a setting's counts after the six statuses (indexed by SolverStatus).
constexpr std::size_t kProvedInfeasible = 6, kProvedFailures = 7;
struct Tally {
  std::map<std::string, std::array<long, 8>>
      counts;                                    // statuses, proved infeasible, proved failures
  std::map<std::string, long> planted_failures;  // max_iterations or numerical_error
  long inputs = 0, planted = 0, oracle_disagreements = 0;
  double worst_violation = 0.0, worst_gap = 0.0, worst_controller_violation = 0.0;
  void print() const {
    std::fprintf(stderr,
                 "fuzz_nonlinear: %ld inputs (%ld planted); worst relative violation %.3g, "
                 "gap %.3g; at scale <= 1e-2 worst violation %.3g (solver units); %ld oracle "
                 "disagreements\n",
                 inputs, planted, worst_violation, worst_gap, worst_controller_violation,
                 oracle_disagreements);
    for (const auto& [name, c] : counts) {
      std::fprintf(stderr,
                   "  %-34s optimal %ld, infeasible %ld (%ld proved), unbounded %ld, "
                   "max_iterations %ld, numerical_error %ld, invalid_input %ld; failures on "
                   "planted %ld, on provably infeasible %ld\n",
                   name.c_str(), c[0], c[1], c[kProvedInfeasible], c[2], c[3], c[4], c[5],
                   planted_failures.count(name) ? planted_failures.at(name) : 0L,
                   c[kProvedFailures]);
    }
  }
  ~Tally() { print(); }
};
Tally g_tally;

bool too_many_equalities(const NlpInstance& p) {
  int equalities = 0;
  for (int r = 0; r < p.m; ++r) equalities += p.lbA[r] == p.ubA[r] ? 1 : 0;
  for (int i = 0; i < p.n; ++i) equalities += p.lb[i] == p.ub[i] ? 1 : 0;
  return equalities > p.n;
}

void check(const std::string& name, const NlpInstance& p, const vfkit::SolveInfo& info,
           const VectorX& x, double gap_tolerance = kGap) {
  auto& count = g_tally.counts[name];
  ++count[static_cast<std::size_t>(info.status)];
  const VectorX y = x.cwiseQuotient(p.var_scale);
  if (info.status == vfkit::SolverStatus::max_iterations ||
      info.status == vfkit::SolverStatus::numerical_error) {
    // A reported failure. Counted: on planted (feasible) problems, and where a certificate at
    // the returned point proves the problem infeasible (sqp could have said so).
    if (p.planted) ++g_tally.planted_failures[name];
    if (!p.planted && x.allFinite() && vfkit::fuzz::certify_infeasible(p, y, nullptr)) {
      ++count[kProvedFailures];
    }
  }
  switch (info.status) {
    case vfkit::SolverStatus::optimal: {
      CHECK(x.allFinite(), "%s: optimal with a non-finite x", name.c_str());
      const double size = 1.0 + y.lpNorm<Eigen::Infinity>();
      const double v = vfkit::fuzz::nlp_violation(p, y);
      vfkit::fuzz::OptimalityCertificate cert = vfkit::fuzz::certify_optimal(p, y);
      if (!(cert.gap <= gap_tolerance * cert.scale)) {
        // Run 6 (docs/safety.md) stopped on a gap of 1e-6 that the same binary computes as
        // -1e-16 for the same y outside the fuzzing process: a failing certificate is
        // computed again, and a disagreement counted and printed, not taken as sqp's fault.
        const vfkit::fuzz::OptimalityCertificate again = vfkit::fuzz::certify_optimal(p, y);
        if (again.gap != cert.gap) {
          ++g_tally.oracle_disagreements;
          std::fprintf(stderr, "fuzz_nonlinear: the oracle computed gaps %.3g and %.3g\n", cert.gap,
                       again.gap);
          if (again.gap < cert.gap) cert = again;
        }
      }
      const double rel_gap = cert.gap / cert.scale;
      if (v / size > g_tally.worst_violation) {
        g_tally.worst_violation = v / size;
        if (v / size > 1e-8) print_input("relative violation", v / size);
      }
      if (gap_tolerance == kGap && rel_gap > g_tally.worst_gap) {
        g_tally.worst_gap = rel_gap;
        if (rel_gap > 1e-8) print_input("relative gap", rel_gap);
      }
      if (p.scale <= 1e-2) {
        g_tally.worst_controller_violation =
            std::max(g_tally.worst_controller_violation, v * p.scale);
      }
      if (std::getenv("VFKIT_FUZZ_VERBOSE") != nullptr || v > kFeasibility * size ||
          !(rel_gap <= gap_tolerance)) {
        std::fprintf(stderr, "%s: optimal (%d iterations), y =", name.c_str(), info.iterations);
        for (int i = 0; i < p.n; ++i) std::fprintf(stderr, " %.17g", y[i]);
        std::fprintf(stderr,
                     "\n  violation %.3g, gap %.3g of %.3g (complementarity %.3g, stationarity "
                     "%.3g, %d active)\n",
                     v, cert.gap, cert.scale, cert.complementarity, cert.stationarity, cert.active);
      }
      CHECK(v <= kFeasibility * size, "%s: optimal but infeasible by %g (y units)", name.c_str(),
            v);
      CHECK(rel_gap <= gap_tolerance,
            "%s: optimal but the duality gap is %g of the objective's size", name.c_str(), rel_gap);
      return;
    }
    case vfkit::SolverStatus::infeasible: {
      CHECK(!p.planted, "%s: infeasible, but the planted point is feasible", name.c_str());
      double margin = 0.0;
      if (x.allFinite() && vfkit::fuzz::certify_infeasible(p, y, &margin)) {
        ++count[kProvedInfeasible];
      }
      return;
    }
    case vfkit::SolverStatus::unbounded:
      CHECK(false, "%s: unbounded, but every problem here has a positive definite H", name.c_str());
      return;
    case vfkit::SolverStatus::max_iterations: {
      CHECK(x.allFinite(), "%s: max_iterations with a non-finite x", name.c_str());
      const VectorX& vs = p.var_scale;
      const bool inside = (x.array() >= p.lb.cwiseProduct(vs).array()).all() &&
                          (x.array() <= p.ub.cwiseProduct(vs).array()).all();
      CHECK(inside, "%s: max_iterations with an x outside its bounds", name.c_str());
      return;
    }
    case vfkit::SolverStatus::numerical_error:
      return;
    case vfkit::SolverStatus::invalid_input:
      CHECK(too_many_equalities(p), "%s: invalid_input on a well-formed problem", name.c_str());
      return;
  }
}

struct Setting {
  const char* name;
  Json params;
};

// The reference setting (time cap out of the way) and the variants one input byte picks.
const std::vector<Setting>& variants() {
  static const std::vector<Setting> all = {
      {"sqp (defaults: 1 ms CPU cap)", Json::object()},
      {"sqp (preconditioning diagonal)", Json{{"preconditioning", "diagonal"}, {"max_time", 10}}},
      {"sqp (preconditioning none)", Json{{"preconditioning", "none"}, {"max_time", 10}}},
      {"sqp (max_passes 1)", Json{{"max_passes", 1}, {"max_time", 10}}},
      {"sqp (tolerance 1e-6)", Json{{"tolerance", 1e-6}, {"max_time", 10}}},
      {"sqp (wall clock cap 1 ms)", Json{{"time_cap_clock", "wall"}}},
      {"sqp (max_iterations 5)", Json{{"max_iterations", 5}, {"max_time", 10}}},
      // Stops SLSQP mid-solve as the time cap does under load (fix 7 of docs/safety.md).
      {"sqp (max_iterations 7)", Json{{"max_iterations", 7}, {"max_time", 10}}},
  };
  return all;
}

vfkit::PluginPtr<vfkit::Solver>& solver(std::size_t index) {
  static const vfkit::PluginRegistry registry;
  static std::vector<vfkit::PluginPtr<vfkit::Solver>> solvers = [] {
    VFKIT_FUZZ_CHECK(vfkit::fuzz::self_test(), "the oracle failed its self-test");
    std::vector<vfkit::PluginPtr<vfkit::Solver>> all;
    all.push_back(registry.create_solver("sqp", Json{{"max_time", 10}}, {}));
    for (const Setting& s : variants()) all.push_back(registry.create_solver("sqp", s.params, {}));
    return all;
  }();
  return solvers[index];
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  g_data = data;
  g_size = size;
  const NlpInstance p = decode(in);
  const std::size_t variant_byte = in.position();
  const std::size_t variant = static_cast<std::size_t>(in.next()) % variants().size();
  if (std::getenv("VFKIT_FUZZ_VERBOSE") != nullptr) {
    std::fprintf(stderr, "setting: %s (byte %zu of %zu)\n", variants()[variant].name, variant_byte,
                 size);
  }
  static Posed posed;
  pose(p, posed);
  g_current = &p;
  if (std::getenv("VFKIT_FUZZ_VERBOSE") != nullptr) print(p);
  ++g_tally.inputs;
  if (p.planted) ++g_tally.planted;
  CHECK(!p.planted || vfkit::fuzz::nlp_violation(p, p.y_planted) <= 0.0,
        "decode: the planted point is not feasible");

  // The reference: time cap out of the way, cold, then warm from its own answer.
  {
    auto& s = solver(0);
    s->configure(posed.problem.shape);
    s->reset();
    VectorX x = VectorX::Zero(p.n);
    const vfkit::SolveInfo info = s->solve(posed.problem, x);
    check("sqp (max_time 10)", p, info, x);
    if (info.status == vfkit::SolverStatus::optimal) {
      const vfkit::SolveInfo warm = s->solve(posed.problem, x);
      check("sqp (max_time 10, warm re-solve)", p, warm, x);
    }
  }
  {
    auto& s = solver(1 + variant);
    s->configure(posed.problem.shape);
    s->reset();
    VectorX x = VectorX::Zero(p.n);
    const Setting& setting = variants()[variant];
    const bool unscaled = setting.params.value("preconditioning", "") == "none";
    check(setting.name, p, s->solve(posed.problem, x), x, unscaled ? kGapUnscaled : kGap);
  }
  if ((g_tally.inputs & (g_tally.inputs - 1)) == 0 && g_tally.inputs >= 1024) g_tally.print();
  return 0;
}
