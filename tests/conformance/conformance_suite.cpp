#include "conformance_suite.h"

#include <algorithm>
#include <cmath>

#include "vfkit/plugin_registry.h"

namespace vfkit::conformance {
namespace {

double objective_of(const Problem& p, const VectorX& x) {
  return 0.5 * x.dot(p.H * x) + p.g.dot(x);
}

void check_answer(const QpCase& c, const SolveInfo& info, const VectorX& x, const Tolerances& tol) {
  const Problem& p = c.problem;
  ASSERT_EQ(info.status, c.expected)
      << "status " << to_string(info.status) << ", expected " << to_string(c.expected);
  if (c.expected != SolverStatus::optimal) return;
  ASSERT_TRUE(x.allFinite());
  EXPECT_LE(relative_violation(p, x), tol.feasibility);
  const double f = objective_of(p, x);
  EXPECT_NEAR(info.objective, f, 1e-12 * (std::abs(f) + 1e-300)) << "reported objective";
  if (c.reference != Reference::certificate) {
    const double scale = std::abs(c.objective_ref) + 0.5 * std::abs(c.x_ref.dot(p.H * c.x_ref)) +
                         std::abs(p.g.dot(c.x_ref));
    EXPECT_LE(std::abs(f - c.objective_ref), tol.objective * std::max(scale, 1e-300))
        << "objective " << f << " vs reference " << c.objective_ref;
    EXPECT_LE((x - c.x_ref).lpNorm<Eigen::Infinity>(),
              tol.x * std::max(c.x_ref.lpNorm<Eigen::Infinity>(), 1e-300))
        << "x =\n"
        << x.transpose() << "\nreference =\n"
        << c.x_ref.transpose();
  }
  const KktReport kkt = kkt_certificate(p, x);
  EXPECT_LE(kkt.stationarity, tol.stationarity) << "KKT stationarity, " << kkt.active << " active";
  EXPECT_LE(kkt.gap, tol.objective) << "duality gap, " << kkt.active << " active";
}

}  // namespace

const std::vector<QpCase>& cases() {
  static const std::vector<QpCase> all = qp_cases();
  return all;
}

std::size_t case_count() { return cases().size(); }

std::string case_name(std::size_t index) { return cases().at(index).name; }

void run_case(const std::string& plugin, const Json& params, std::size_t index,
              const Tolerances& tolerances) {
  const QpCase& c = cases().at(index);
  PluginRegistry registry;
  PluginPtr<Solver> solver = registry.create_solver(plugin, params, {});
  solver->configure(c.problem.shape);
  {
    SCOPED_TRACE("cold solve from x = 0");
    VectorX x = VectorX::Zero(c.problem.shape.n());
    const SolveInfo info = solver->solve(c.problem, x);
    check_answer(c, info, x, tolerances);
  }
  {
    SCOPED_TRACE("second solve from x = 1, keeping the solver's warm-start state");
    VectorX x = VectorX::Ones(c.problem.shape.n());
    const SolveInfo info = solver->solve(c.problem, x);
    check_answer(c, info, x, tolerances);
  }
}

}  // namespace vfkit::conformance
