// Fixtures that move (fixture_pose.h): a fixture placed by a pose gives the dq of the same
// fixture whose geometry was moved in its file, to 1e-12; the margin shrinks the enforced
// region as a smaller radius in the file does; a fixture on a closest_point frame cannot move;
// moving a fixture allocates nothing.

#include <gtest/gtest.h>

#include <cmath>

#include <vfkit/controller.h>
#include <vfkit/sim/runner.h>

#include "allocation_counter.h"

namespace vfkit {
namespace {

const double kLinks[] = {0.4, 0.3, 0.2};
const double kQ0[] = {0.3, 0.5, 0.4};

Vector3 tip_at_q0() {
  double angle = 0, x = 0, y = 0;
  for (int i = 0; i < 3; ++i) {
    angle += kQ0[i];
    x += kLinks[i] * std::cos(angle);
    y += kLinks[i] * std::sin(angle);
  }
  return {x, y, 0.0};
}

Json arm(const Json& fixture, const std::string& solver = "qp") {
  return Json{
      {"robot",
       {{"plugin", "planar_nlink"},
        {"params", {{"links", {0.4, 0.3, 0.2}}}},
        {"q0", {0.3, 0.5, 0.4}}}},
      {"frames", {{{"name", "tip"}, {"link", "tip"}}}},
      {"fixtures",
       {fixture,
        // The user's rotation too: the tip's three task coordinates then fix the three joints,
        // and a rounding difference in the moved geometry stays a rounding difference (with
        // only the damping to fix the arm's null space it would be amplified 1e8-fold).
        {{"name", "hand"}, {"primitive", "follow_input"}, {"frame", "tip"}}}},
      {"solver", {{"plugin", solver}}},
      {"input", {{"force_gain", 1.0}, {"max_translation", 0.01}}},
      {"bounds", {{"max_joint_step", {0.05}}}},
  };
}

Json vec(const Vector3& v) { return {v.x(), v.y(), v.z()}; }

// The pose of the tests: 40 degrees about an oblique axis, and an offset.
Isometry3 test_pose() {
  Isometry3 X = Isometry3::Identity();
  X.linear() = Eigen::AngleAxisd(0.7, Vector3(0.2, -0.3, 1.0).normalized()).toRotationMatrix();
  X.translation() = Vector3(0.05, -0.12, 0.03);
  return X;
}

FixturePose pose_of(const Isometry3& X, double margin = 0.0) {
  FixturePose pose;
  EXPECT_TRUE(pose.set(X.translation(), Eigen::Quaterniond(X.linear())));
  EXPECT_TRUE(pose.set_margin(margin));
  return pose;
}

struct Pair {
  PluginRegistry registry;
  Controller moved, in_file;
  Pair(const Json& a, const Json& b)
      : moved(parse_assembly(a, ".", "moved.json"), registry),
        in_file(parse_assembly(b, ".", "in_file.json"), registry) {}
};

// Runs both controllers from q0 for `cycles` with the user pushing along `push` (N, base
// axes), each following its own dq, and returns the largest dq difference.
double largest_difference(Pair& pair, const Vector3& push, int cycles, int* ok_cycles) {
  VectorX qa = pair.moved.initial_configuration(), qb = qa, dqa(3), dqb(3);
  double worst = 0.0;
  *ok_cycles = 0;
  for (int k = 0; k < cycles; ++k) {
    Vector6 w = Vector6::Zero();
    w.head<3>() = push * (1.0 + 0.5 * std::sin(0.05 * k));
    const CycleResult ra = pair.moved.step(qa, w, dqa);
    const CycleResult rb = pair.in_file.step(qb, w, dqb);
    EXPECT_EQ(ra.status, rb.status) << "cycle " << k;
    *ok_cycles += ra.status == CycleStatus::ok;
    worst = std::max(worst, (dqa - dqb).lpNorm<Eigen::Infinity>());
    qa += dqa;
    qb += dqb;
  }
  return worst;
}

TEST(FixturePose, APlaneMovedByAPoseGivesTheDqOfThePlaneMovedInTheFile) {
  const Isometry3 X = test_pose();
  // In the base frame: a plane 0.5 mm below the tip, tilted in the arm's plane.
  const Vector3 n_base = Vector3(0.6, 0.8, 0.0);
  const Vector3 x0_base = tip_at_q0() - 0.0005 * n_base;
  const Json constraint = {{"form", "linear"}, {"preferred", 0.0}, {"tolerance", 1e-4}};
  auto plane = [&](const Vector3& point, const Vector3& normal) {
    return Json{{"name", "floor"},
                {"primitive", "stay_above_plane"},
                {"frame", "tip"},
                {"weight", 0.0},
                {"params", {{"point", vec(point)}, {"normal", vec(normal)}}},
                {"constraint", constraint}};
  };
  Pair pair(arm(plane(X.inverse() * x0_base, X.linear().transpose() * n_base)),
            arm(plane(x0_base, n_base)));
  ASSERT_TRUE(pair.moved.set_fixture_pose(0, pose_of(X)));
  int ok = 0;
  EXPECT_LE(largest_difference(pair, -3.0 * n_base + Vector3(1.0, -0.5, 0.0), 300, &ok), 1e-12);
  EXPECT_EQ(ok, 300);
  EXPECT_GT(pair.in_file.fixture_reports()[0].nominal_error, -1e-4) << "the plane was reached";
}

TEST(FixturePose, APointMovedByAPoseGivesTheDqOfThePointMovedInTheFileInBothForms) {
  const Isometry3 X = test_pose();
  const Vector3 x0_base = tip_at_q0() + Vector3(0.0003, 0.0, 0.0);
  for (const std::string form : {"linear", "nonlinear"}) {
    SCOPED_TRACE(form);
    Json constraint = {{"form", form},
                       {"preferred", 0.001},
                       {"limit", 0.002},
                       {"slack_weight", 1.0},
                       {"tolerance", 1e-4}};
    if (form == "linear") constraint["hyperplanes"] = 16;
    // The linear form's polyhedron is fixed in the fixture's frame: it turns with the pose, so
    // the comparison moves the point only. The ball of the nonlinear form turns onto itself.
    const Isometry3 pose = form == "linear" ? Isometry3(Eigen::Translation3d(X.translation())) : X;
    auto point = [&](const Vector3& p) {
      return Json{{"name", "point"}, {"primitive", "stay_on_point"},  {"frame", "tip"},
                  {"weight", 0.0},   {"params", {{"point", vec(p)}}}, {"constraint", constraint}};
    };
    const std::string solver = form == "linear" ? "qp" : "sqp";
    Pair pair(arm(point(pose.inverse() * x0_base), solver), arm(point(x0_base), solver));
    ASSERT_TRUE(pair.moved.set_fixture_pose(0, pose_of(pose)));
    int ok = 0;
    // The two problems differ by the rounding of the moved geometry (1e-16 m). Pressed into
    // the soft band, both solvers' dq differ by up to 1e-10 (measured): their stopping rules,
    // not the mapping, which the half-space of the test above holds to 1e-12 through qp.
    const double tolerance = 1e-9;
    EXPECT_LE(largest_difference(pair, Vector3(0.8, 0.4, 0.0), 200, &ok), tolerance);
    EXPECT_EQ(ok, 200);
    EXPECT_GT(pair.in_file.fixture_reports()[0].slack, 0.0) << "the band was used";
  }
}

TEST(FixturePose, AMarginShrinksTheRegionAsASmallerRadiusInTheFileDoes) {
  const Vector3 n_base = Vector3(0.6, 0.8, 0.0);
  const Vector3 x0_base = tip_at_q0() - 0.002 * n_base;
  auto plane = [&](double preferred) {
    return Json{
        {"name", "floor"},
        {"primitive", "stay_above_plane"},
        {"frame", "tip"},
        {"weight", 0.0},
        {"params", {{"point", vec(x0_base)}, {"normal", vec(n_base)}}},
        {"constraint", {{"form", "linear"}, {"preferred", preferred}, {"tolerance", 1e-4}}}};
  };
  Pair pair(arm(plane(0.0)), arm(plane(-0.001)));  // stay 1 mm above the plane
  ASSERT_TRUE(pair.moved.set_fixture_pose(0, pose_of(Isometry3::Identity(), 0.001)));
  int ok = 0;
  EXPECT_LE(largest_difference(pair, -3.0 * n_base, 300, &ok), 1e-12);
  EXPECT_EQ(ok, 300);
  EXPECT_NEAR(pair.moved.fixture_reports()[0].nominal_error, -0.001, 1e-6)
      << "held 1 mm above the plane";
}

// On the true kinematics too: a ball of 2 cm with a 1 cm margin is the ball of 1 cm. Pushed
// out with steps of 1 cm, whose linearisation overshoots the boundary (the correction loop
// re-solves), the true distance stays within 1 cm plus the tolerance.
TEST(FixturePose, AMarginHoldsOnTheTrueKinematicsAsASmallerRadiusInTheFileDoes) {
  const Vector3 x0_base = tip_at_q0();
  auto ball = [&](double preferred) {
    return Json{{"name", "point"},
                {"primitive", "stay_on_point"},
                {"frame", "tip"},
                {"weight", 0.0},
                {"params", {{"point", vec(x0_base)}}},
                {"constraint", {{"form", "nonlinear"}, {"preferred", preferred}}}};
  };
  Pair pair(arm(ball(0.02), "sqp"), arm(ball(0.01), "sqp"));
  ASSERT_TRUE(pair.moved.set_fixture_pose(0, pose_of(Isometry3::Identity(), 0.01)));
  VectorX q = pair.moved.initial_configuration(), dq(3), dq_file(3);
  VectorX q_file = q;
  int corrections = 0;
  for (int k = 0; k < 100; ++k) {
    // 50 N, turning: the desired 1 cm per cycle slides along the boundary.
    const double a = 0.1 * k;
    const Vector6 w = (Vector6() << 50.0 * std::cos(a), 50.0 * std::sin(a), 0, 0, 0, 0).finished();
    const CycleResult r = pair.moved.step(q, w, dq);
    const CycleResult r_file = pair.in_file.step(q_file, w, dq_file);
    ASSERT_EQ(r.status, CycleStatus::ok) << "cycle " << k << ": " << r.reason;
    ASSERT_EQ(r_file.status, CycleStatus::ok) << "cycle " << k;
    corrections += r.corrections;
    EXPECT_LE(pair.moved.fixture_reports()[0].true_error, 0.01 + kDefaultLengthTolerance)
        << "cycle " << k << ": within the margin's boundary on the true kinematics";
    EXPECT_LE((dq - dq_file).lpNorm<Eigen::Infinity>(), 1e-8) << "cycle " << k;
    q += dq;
    q_file += dq_file;
  }
  EXPECT_GT(corrections, 0) << "the linearisation overshot and was corrected";
}

TEST(FixturePose, BadPosesAreRefusedAndTheIdentityIsNotAMove) {
  FixturePose pose;
  EXPECT_FALSE(pose.moved());
  EXPECT_FALSE(pose.set(Vector3::Zero(), Eigen::Quaterniond(0.9, 0.0, 0.0, 0.0)));
  EXPECT_FALSE(pose.set(Vector3(std::nan(""), 0, 0), Eigen::Quaterniond::Identity()));
  EXPECT_FALSE(pose.set_margin(-1e-3));
  EXPECT_FALSE(pose.set_margin(std::nan("")));
  EXPECT_FALSE(pose.moved());
  EXPECT_EQ(pose.margin(), 0.0);
  EXPECT_TRUE(pose.set(Vector3::Zero(), Eigen::Quaterniond::Identity()));
  EXPECT_FALSE(pose.moved());
  EXPECT_TRUE(pose.set(Vector3(0, 0, 1e-3), Eigen::Quaterniond::Identity()));
  EXPECT_TRUE(pose.moved());
}

// A port re-registered, written as a point the shaft's closest point must stay near: the pose
// moves the primitive's point and the closest_point frame's target together, and the loop is
// the one of the port moved in the file. (The port primitive's error, the distance from the
// port to the shaft line, does not depend on where along the line the frame point is; this
// one does.)
TEST(FixturePose, APortMovedByAPoseMovesItsClosestPointFrameAsTheFileWould) {
  const Isometry3 X = test_pose();
  // The shaft is the last link (the tip frame's x axis); the port sits on it, 0.1 m before the
  // tip, at q0.
  double angle = 0.0;
  for (double q : kQ0) angle += q;
  const Vector3 along(std::cos(angle), std::sin(angle), 0.0);
  const Vector3 port_base = tip_at_q0() - 0.1 * along;
  for (const std::string form : {"linear", "nonlinear"}) {
    SCOPED_TRACE(form);
    // As for the point: the linear form's polyhedron turns with the pose, so it is shifted only.
    const Isometry3 pose = form == "linear" ? Isometry3(Eigen::Translation3d(X.translation())) : X;
    auto port_arm = [&](const Vector3& port) {
      Json doc = arm({{"name", "port"},
                      {"primitive", "stay_on_point"},
                      {"frame", "shaft"},
                      {"weight", 0.0},
                      {"params", {{"point", vec(port)}}},
                      {"constraint", {{"form", form}, {"preferred", 0.001}}}},
                     form == "linear" ? "qp" : "sqp");
      doc["frames"].push_back({{"name", "shaft"},
                               {"type", "closest_point"},
                               {"link", "tip"},
                               {"line_direction", {1.0, 0.0, 0.0}},
                               {"target", vec(port)}});
      return doc;
    };
    Pair pair(port_arm(pose.inverse() * port_base), port_arm(port_base));
    ASSERT_TRUE(pair.moved.set_fixture_pose(0, pose_of(pose)));
    int ok = 0;
    // Pushed sideways against the port and along the shaft.
    const Vector3 push = 4.0 * Vector3(-along.y(), along.x(), 0.0) + 2.0 * along;
    // The two problems differ by the rounding of the moved geometry; sqp's stopping rule
    // carries it to 3e-9 rad of dq (measured), qp's to 1e-14.
    EXPECT_LE(largest_difference(pair, push, 300, &ok), form == "linear" ? 1e-9 : 1e-8);
    EXPECT_EQ(ok, 300);
    // The shaft reached the port's boundary in both. Had the frame's target stayed where the
    // file put it (0.13 m away), the frame point would be the shaft point closest to that
    // place, centimetres from the moved port.
    EXPECT_GT(pair.in_file.fixture_reports()[0].nominal_error, 0.0009);
    EXPECT_NEAR(pair.moved.fixture_reports()[0].nominal_error,
                pair.in_file.fixture_reports()[0].nominal_error, 1e-9);
  }
}

TEST(FixturePose, MovingAFixtureEveryCycleAllocatesNothing) {
  const Vector3 x0 = tip_at_q0();
  const Json doc =
      arm({{"name", "point"},
           {"primitive", "stay_on_point"},
           {"frame", "tip"},
           {"weight", 0.0},
           {"params", {{"point", vec(x0)}}},
           {"constraint", {{"form", "linear"}, {"hyperplanes", 8}, {"preferred", 0.002}}}});
  Pair pair(doc, doc);
  Controller& c = pair.moved;
  VectorX q = c.initial_configuration(), dq(3);
  Vector6 w = Vector6::Zero();
  w[0] = 2.0;
  ASSERT_EQ(c.step(q, w, dq).status, CycleStatus::ok);
  vfkit::testing::AllocationScope scope;
  int ok = 0;
  for (int k = 0; k < 200; ++k) {
    FixturePose pose;
    pose.set(Vector3(1e-5 * k, 0.0, 0.0), Eigen::Quaterniond::Identity());
    pose.set_margin(1e-4);
    c.set_fixture_pose(0, pose);
    ok += c.step(q, w, dq).status == CycleStatus::ok;
    q += dq;
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(ok, 200);
}

}  // namespace
}  // namespace vfkit
