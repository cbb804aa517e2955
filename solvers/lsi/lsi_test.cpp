#include <gtest/gtest.h>

#include "allocation_counter.h"
#include "conformance_suite.h"
#include "vfkit/plugin_registry.h"

namespace vfkit {
namespace {

VFKIT_QP_CONFORMANCE(LsiConformance, "lsi", Json::object(), {});

TEST(Lsi, SolveAllocatesNothing) {
  PluginRegistry registry;
  for (const Problem& p :
       {conformance::make_hard_one_frame(16, 4u), conformance::make_soft_two_frame(16, 5u)}) {
    auto solver = registry.create_solver("lsi", Json::object(), {});
    solver->configure(p.shape);
    VectorX x = VectorX::Zero(p.shape.n());
    ASSERT_EQ(solver->solve(p, x).status, SolverStatus::optimal);
    testing::AllocationScope scope;
    const SolveInfo info = solver->solve(p, x);
    EXPECT_EQ(scope.allocations(), 0u) << "n = " << p.shape.n();
    EXPECT_EQ(info.status, SolverStatus::optimal);
  }
}

TEST(Lsi, RejectsNonlinearConstraintsAtConfigure) {
  PluginRegistry registry;
  auto solver = registry.create_solver("lsi", Json::object(), {});
  EXPECT_THROW(
      solver->configure(ProblemShape{.n_dq = 2, .n_slack = 0, .m_linear = 0, .m_nonlinear = 1}),
      InputError);
}

}  // namespace
}  // namespace vfkit
