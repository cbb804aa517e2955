#include <gtest/gtest.h>

#include <vfkit/qp_dump.h>

namespace vfkit {
namespace {

Problem small_problem() {
  ProblemShape shape{.n_dq = 2, .n_slack = 1, .m_linear = 1, .m_nonlinear = 0};
  Problem p;
  p.resize(shape);
  p.H << 2, 0.5, 0, 0.5, 1, 0, 0, 0, 4;
  p.g << -1, 0.25, 0;
  p.A << 1, 1, -1;
  p.ubA << 0.1;
  p.lb << -1, -kInfinity, 0;
  p.ub << 1, 2, 0.05;
  p.slacks[0] = SlackLink{0, false};
  return p;
}

std::string error_of(const Json& j) {
  try {
    problem_from_json(j);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(QpDump, RoundTripsValuesInfinitiesAndSlackStructure) {
  const Problem p = small_problem();
  const Json dump = problem_to_json(p);
  EXPECT_TRUE(dump["lbA"][0].is_null());
  EXPECT_TRUE(dump["lb"][1].is_null());
  const Problem q = problem_from_json(dump);
  EXPECT_EQ(q.shape, p.shape);
  EXPECT_EQ(q.H, p.H);
  EXPECT_EQ(q.g, p.g);
  EXPECT_EQ(q.A, p.A);
  EXPECT_EQ(q.lbA[0], -kInfinity);
  EXPECT_EQ(q.ub, p.ub);
  ASSERT_EQ(q.slacks.size(), 1u);
  EXPECT_EQ(q.slacks[0].row, 0);
}

TEST(QpDump, PlainDumpsWithoutStructureAreAllDq) {
  Json dump = problem_to_json(small_problem());
  dump.erase("n_dq");
  dump.erase("slacks");
  const Problem q = problem_from_json(dump);
  EXPECT_EQ(q.shape.n_dq, 3);
  EXPECT_EQ(q.shape.n_slack, 0);
}

TEST(QpDump, HugeBoundsMeanInfinity) {
  Json dump = problem_to_json(small_problem());
  dump["ub"][0] = 1e25;
  EXPECT_EQ(problem_from_json(dump).ub[0], kInfinity);
}

TEST(QpDump, BadDumpsArePathQualified) {
  const Json good = problem_to_json(small_problem());
  Json d = good;
  d["H"][2][1] = "x";
  EXPECT_EQ(error_of(d), "H[2][1]: expected a number, got \"x\"");
  d = good;
  d["H"][0][1] = 3.0;
  EXPECT_EQ(error_of(d), "H[0][1]: H must be symmetric: H[r][c] differs from H[c][r]");
  d = good;
  d["lb"][0] = 5;
  EXPECT_EQ(error_of(d), "lb[0]: lower bound exceeds the upper bound");
  d = good;
  d["g"] = {1, 2};
  EXPECT_EQ(error_of(d), "g: expected an array of 3 numbers");
  d = good;
  d["n"] = -1;
  EXPECT_EQ(error_of(d), "n: expected an integer in [0, 10000], got -1");
  d = good;
  d.erase("A");
  EXPECT_EQ(error_of(d), "A: required key is missing");
  d = good;
  d["Q"] = 1;
  EXPECT_EQ(error_of(d).rfind("Q: unknown key", 0), 0u);
}

TEST(Problem, ObjectiveAndViolationMatchTheirDefinitions) {
  const Problem p = small_problem();
  VectorX x(3);
  x << 0.5, -0.25, 0.1;
  const double expected = 0.5 * x.dot(p.H * x) + p.g.dot(x);
  EXPECT_NEAR(p.objective(x), expected, 1e-15);
  // Row: 0.5 - 0.25 - 0.1 = 0.15 > 0.1; slack bound 0.1 > 0.05.
  EXPECT_NEAR(p.linear_violation(x), 0.05, 1e-15);
}

}  // namespace
}  // namespace vfkit
