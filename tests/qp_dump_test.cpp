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
  d = good;
  d[""] = 1;  // an empty key: the message still shows a path
  EXPECT_EQ(error_of(d).rfind("\"\": unknown key", 0), 0u);
}

// An empty problem (n = m = 0) is valid: nothing reads an entry of its empty H.
TEST(QpDump, EmptyProblemIsRead) {
  const Problem p = problem_from_json(
      Json::parse(R"({"n":0,"m":0,"H":[],"g":[],"A":[],"lbA":[],"ubA":[],"lb":[],"ub":[]})"));
  EXPECT_EQ(p.shape.n(), 0);
  EXPECT_EQ(p.shape.m_linear, 0);
}

// A few bytes claiming n = m = 10000 are refused before anything is sized from them (the
// problem would have taken 1.6 GB).
TEST(QpDump, SizesAreCheckedAgainstTheArraysBeforeAllocating) {
  Json d = problem_to_json(small_problem());
  d["n"] = 10000;
  d["m"] = 10000;
  d.erase("n_dq");
  d.erase("slacks");
  EXPECT_EQ(error_of(d), "H: expected 10000 rows");
  d["H"] = Json::array();
  for (int i = 0; i < 10000; ++i) d["H"].push_back(Json::array());
  EXPECT_EQ(error_of(d), "H[0]: expected a row of 10000 numbers");
}

// Declared slacks must have the structure solvers exploit (problem.h).
TEST(QpDump, DeclaredSlacksMustKeepTheirStructure) {
  const Json good = problem_to_json(small_problem());
  const std::string rule =
      "slacks[0]: slack variable 2 must have A = -1 in its row and 0 in every other, H[2][2] > 0 "
      "and no other entry in its row and column of H";
  Json d = good;
  d["A"][0][2] = -2.0;
  EXPECT_EQ(error_of(d), rule);
  d = good;
  d["H"][0][2] = 0.5;
  d["H"][2][0] = 0.5;
  EXPECT_EQ(error_of(d), rule);
  d = good;
  d["H"][2][2] = 0.0;
  EXPECT_EQ(error_of(d), rule);
  // Two slacks on one row.
  ProblemShape shape{.n_dq = 1, .n_slack = 2, .m_linear = 1, .m_nonlinear = 0};
  Problem two;
  two.resize(shape);
  two.H.diagonal() << 1, 1, 1;
  two.A << 1, -1, -1;
  two.slacks[0] = SlackLink{0, false};
  two.slacks[1] = SlackLink{0, false};
  EXPECT_EQ(error_of(problem_to_json(two)), "slacks[1]: row 0 is relaxed by two slacks");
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

// The objective reads H's upper triangle, in plain loops up to 16 variables and with Eigen's
// dot products above: both agree with the definition on a random symmetric H.
TEST(Problem, ObjectiveMatchesItsDefinitionAtEverySize) {
  std::srand(7);
  for (int n : {1, 2, 7, 16, 17, 40}) {
    Problem p;
    p.resize(ProblemShape{.n_dq = n, .n_slack = 0, .m_linear = 0, .m_nonlinear = 0});
    const MatrixX B = MatrixX::Random(n, n);
    p.H = B * B.transpose();
    p.g = VectorX::Random(n);
    const VectorX x = VectorX::Random(n);
    const double expected = 0.5 * x.dot(p.H * x) + p.g.dot(x);
    EXPECT_NEAR(p.objective(x), expected, 1e-13 * (1.0 + std::abs(expected))) << "n = " << n;
  }
}

// A side at +-kInfinity is no side, however far a'x goes: a row of 6e117 puts a'x at -6e112,
// "below" the -1e20 sentinel of a one-sided row, and that is still no violation.
TEST(Problem, ViolationIgnoresInfiniteSidesWhateverTheValue) {
  Problem p;
  p.resize(ProblemShape{.n_dq = 1, .n_slack = 0, .m_linear = 1, .m_nonlinear = 0});
  p.A(0, 0) = 6e117;
  p.ubA[0] = 1e-3;  // lbA stays -kInfinity, lb and ub too
  VectorX x(1);
  x << -1e-5;
  EXPECT_EQ(p.linear_violation(x), 0.0);
  x << 1e-10;  // a'x = 6e107 > 1e-3: a real violation still counts
  EXPECT_NEAR(p.linear_violation(x), 6e107, 1e93);
  p.ub[0] = 1e-11;
  x << -1e300;
  EXPECT_EQ(p.linear_violation(x), 0.0);
}

}  // namespace
}  // namespace vfkit
