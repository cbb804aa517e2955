#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "allocation_counter.h"
#include "curves.h"
#include "primitive_checks.h"
#include "vfkit/plugin_registry.h"

namespace {

using vfkit::ErrorShape;
using vfkit::ErrorValue;
using vfkit::Json;
using vfkit::Vector3;
using vfkit::Vector6;
using vfkit::follow_curve::CurvePoint;
using vfkit::follow_curve::Polyline;
using vfkit::follow_curve::Sinusoid;
namespace vt = vfkit::testing;

// The paper's curve: 20 mm amplitude, 15 mm wavelength, y = A sin(2 pi x / lambda) in the
// base xy plane, two wavelengths long.
constexpr double kA = 0.020, kLambda = 0.015, kStart = -0.015, kEnd = 0.015;
Sinusoid paper_sinusoid() {
  return Sinusoid(Vector3::Zero(), Vector3::UnitX(), Vector3::UnitY(), kA, kLambda, 0.0, kStart,
                  kEnd);
}
Json paper_sinusoid_json() {
  return {{"amplitude", kA}, {"wavelength", kLambda}, {"start", kStart}, {"end", kEnd}};
}

// Independent truth: dense sampling of the parameter, then golden-section refinement in the
// bracket of the best sample. Returns the parameter.
double brute_force_sinusoid(const Sinusoid& c, const Vector3& p) {
  const int n = 200000;
  auto f = [&](double s) { return (c.position(s) - p).squaredNorm(); };
  const double h = (c.end() - c.start()) / n;
  int best = 0;
  for (int k = 1; k <= n; ++k) {
    if (f(c.start() + k * h) < f(c.start() + best * h)) best = k;
  }
  double lo = std::max(c.start(), c.start() + (best - 1) * h);
  double hi = std::min(c.end(), c.start() + (best + 1) * h);
  const double ratio = (std::sqrt(5.0) - 1.0) / 2.0;
  for (int it = 0; it < 200; ++it) {
    const double a = hi - ratio * (hi - lo), b = lo + ratio * (hi - lo);
    if (f(a) < f(b)) {
      hi = b;
    } else {
      lo = a;
    }
  }
  return 0.5 * (lo + hi);
}

void expect_same_point(const CurvePoint& found, const Sinusoid& c, double s_true,
                       const Vector3& p) {
  EXPECT_NEAR(found.distance, (c.position(s_true) - p).norm(), 1e-12);
  EXPECT_LT((found.point - c.position(s_true)).norm(), 1e-9) << "query " << p.transpose();
  EXPECT_LT((found.tangent - c.derivative(s_true).normalized()).norm(), 1e-6);
}

TEST(Sinusoid, GlobalSearchMatchesBruteForce) {
  const Sinusoid c = paper_sinusoid();
  std::mt19937 rng(71);
  std::uniform_real_distribution<double> x(-0.02, 0.02), y(-0.03, 0.03), z(-0.005, 0.005);
  for (int trial = 0; trial < 100; ++trial) {
    const Vector3 p(x(rng), y(rng), z(rng));
    expect_same_point(c.closest_global(p), c, brute_force_sinusoid(c, p), p);
  }
}

// Beyond an end, along the end tangent: the closest point is the end itself.
TEST(Sinusoid, ClampsAtTheEnds) {
  const Sinusoid c = paper_sinusoid();
  std::mt19937 rng(72);
  std::uniform_real_distribution<double> beyond(0.0005, 0.005), side(-2e-4, 2e-4);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector3 t_end = c.derivative(kEnd).normalized(),
                  t_start = c.derivative(kStart).normalized();
    const Vector3 after = c.position(kEnd) + beyond(rng) * t_end + Vector3(0, 0, side(rng));
    const Vector3 before = c.position(kStart) - beyond(rng) * t_start + Vector3(0, 0, side(rng));
    const CurvePoint last = c.closest_global(after), first = c.closest_global(before);
    expect_same_point(last, c, brute_force_sinusoid(c, after), after);
    expect_same_point(first, c, brute_force_sinusoid(c, before), before);
    EXPECT_TRUE(last.at_end);
    EXPECT_TRUE(first.at_start);
    EXPECT_EQ(last.parameter, kEnd);
    EXPECT_EQ(first.parameter, kStart);
    // A local search started a little inside clamps too.
    EXPECT_EQ(c.closest_local(after, kEnd - 0.0005).parameter, kEnd);
    EXPECT_EQ(c.closest_local(before, kStart + 0.0005).parameter, kStart);
  }
}

TEST(Sinusoid, WarmStartTracksAPointMovingAlongTheCurve) {
  const Sinusoid c = paper_sinusoid();
  std::mt19937 rng(73);
  std::uniform_real_distribution<double> jitter(-1e-4, 1e-4);  // below the 0.28 mm radius
  CurvePoint last = c.closest_global(c.position(kStart));
  for (double s = kStart; s <= kEnd; s += 2e-4) {
    const Vector3 p = c.position(s) + Vector3(jitter(rng), jitter(rng), jitter(rng));
    last = c.closest_local(p, last.parameter);
    expect_same_point(last, c, brute_force_sinusoid(c, p), p);
  }
}

// p0 is closer to the rising branch through x = 0, p1 to the falling branch through
// x = 7.5 mm; the crest at x = 3.75 mm (20 mm up) lies between them. From p0's answer the
// local search must stay on the rising branch at p1: a local minimum, not the global one.
TEST(Sinusoid, WarmStartDoesNotJumpToAnotherBranch) {
  const Sinusoid c = paper_sinusoid();
  const Vector3 p0(0.0036, 0.0, 0.0), p1(0.0039, 0.0, 0.0);
  const CurvePoint first = c.closest_global(p0);
  ASSERT_LT(first.parameter, kLambda / 4);
  const double s_global = brute_force_sinusoid(c, p1);
  ASSERT_GT(s_global, kLambda / 4);  // the global answer is on the other branch
  const CurvePoint next = c.closest_local(p1, first.parameter);
  EXPECT_LT(next.parameter, kLambda / 4);
  // It is a local minimum of the distance: f' = 0 and f'' > 0.
  const Vector3 r = next.point - p1;
  const Vector3 c1 = c.derivative(next.parameter);
  EXPECT_LT(std::abs(c1.dot(r)), 1e-12);
  EXPECT_GT(c.second_derivative(next.parameter).dot(r) + c1.squaredNorm(), 0.0);
  EXPECT_GT(next.tangent.y(), 0.0);  // rising
}

// Independent truth for polylines: dense sampling of every segment.
Vector3 brute_force_polyline(const std::vector<Vector3>& pts, const Vector3& p) {
  Vector3 best = pts[0];
  for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
    for (int i = 0; i <= 20000; ++i) {
      const Vector3 q = pts[k] + (pts[k + 1] - pts[k]) * (i / 20000.0);
      if ((q - p).squaredNorm() < (best - p).squaredNorm()) best = q;
    }
  }
  return best;
}

std::vector<Vector3> zigzag() {
  return {{0, 0, 0}, {0.01, 0.005, 0}, {0.02, -0.002, 0.001}, {0.03, 0.006, 0}, {0.04, 0, 0}};
}

TEST(Polyline, GlobalSearchMatchesBruteForceIncludingTheEnds) {
  const std::vector<Vector3> pts = zigzag();
  const Polyline c(pts);
  std::mt19937 rng(74);
  std::uniform_real_distribution<double> x(-0.01, 0.05), y(-0.01, 0.01), z(-0.003, 0.003);
  int ends = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Vector3 p(x(rng), y(rng), z(rng));
    const CurvePoint found = c.closest_global(p);
    const Vector3 truth = brute_force_polyline(pts, p);
    EXPECT_LT((found.point - truth).norm(), 1.5e-6) << p.transpose();  // sample spacing
    EXPECT_LE(found.distance, (truth - p).norm() + 1e-15);
    const Vector3 d = pts[found.segment + 1] - pts[found.segment];
    EXPECT_LT((found.tangent - d.normalized()).norm(), 1e-15);
    EXPECT_EQ(found.at_start, found.point == pts.front());
    EXPECT_EQ(found.at_end, found.point == pts.back());
    ends += found.at_start + found.at_end;
  }
  EXPECT_GT(ends, 20);  // the ends were exercised
}

TEST(Polyline, WarmStartTracksAndDoesNotJumpAcrossAHairpin) {
  // A hairpin: out along y = 0, back along y = 1 mm.
  const Polyline c({{0, 0, 0}, {0.01, 0, 0}, {0.01, 0.001, 0}, {0, 0.001, 0}});
  const CurvePoint bottom = c.closest_global({0.005, 0.0002, 0});
  ASSERT_EQ(bottom.segment, 0);
  const Vector3 above_middle(0.005, 0.0006,
                             0);  // 0.6 mm from the leg it follows, 0.4 from the other
  EXPECT_EQ(c.closest_global(above_middle).segment, 2);
  const CurvePoint next = c.closest_local(above_middle, bottom.segment);
  EXPECT_EQ(next.segment, 0);
  EXPECT_NEAR(next.distance, 0.0006, 1e-15);
  // Walking round the bend: the warm start follows segment by segment.
  EXPECT_EQ(c.closest_local({0.0105, 0.0005, 0}, 0).segment, 1);
  EXPECT_EQ(c.closest_local({0.009, 0.0011, 0}, 1).segment, 2);
}

class FollowCurveTest : public ::testing::Test {
 protected:
  vfkit::PluginPtr<vfkit::Primitive> make(const Json& params) {
    return registry_.create_primitive("follow_curve", params, {});
  }
  static vfkit::FrameState at(const Vector3& p) {
    vfkit::FrameState f;
    f.p_base = p;
    return f;
  }
  // The cycle's line tangent, recovered from de/ddx = [a b]' (tangent = a x b).
  static Vector3 tangent_of(const vfkit::Primitive& p) {
    ErrorValue v;
    p.error(Vector6::Zero(), v);
    const Vector3 a = v.de_ddx.block<1, 3>(0, 0).transpose();
    const Vector3 b = v.de_ddx.block<1, 3>(1, 0).transpose();
    return a.cross(b);
  }
  vfkit::PluginRegistry registry_;
};

TEST_F(FollowCurveTest, ErrorIsTheOffsetFromTheClosestPointOnTheCurve) {
  auto p = make({{"sinusoid", paper_sinusoid_json()}});
  EXPECT_EQ(p->shape(), ErrorShape::polygon);
  EXPECT_EQ(p->objective_rows(), 3);
  const Sinusoid c = paper_sinusoid();
  std::mt19937 rng(75);
  std::uniform_real_distribution<double> jitter(-1e-4, 1e-4);
  // Interior points: there the offset from P_c is normal to the tangent, so ||e|| is the
  // distance to the curve (at a clamped end e is the part normal to the end tangent).
  double s_now = kStart + 0.002;
  for (int cycle = 0; cycle < 100; ++cycle) {
    s_now += 1e-4;
    const Vector3 q = c.position(s_now) + Vector3(jitter(rng), jitter(rng), jitter(rng));
    ASSERT_TRUE(p->update(at(q), {}));
    const double s_true = brute_force_sinusoid(c, q);
    EXPECT_NEAR(p->nominal_error(), (c.position(s_true) - q).norm(), 1e-12);
    EXPECT_LT((tangent_of(*p) - c.derivative(s_true).normalized()).norm(), 1e-6);
  }
}

TEST_F(FollowCurveTest, WarmStartHoldsTheBranchUntilAFailureResetsIt) {
  auto p = make({{"sinusoid", paper_sinusoid_json()}});
  ASSERT_TRUE(p->update(at({0.0036, 0, 0}), {}));
  ASSERT_TRUE(p->update(at({0.0039, 0, 0}), {}));
  EXPECT_GT(tangent_of(*p).y(), 0.0);  // still on the rising branch
  vfkit::FrameState bad = at({0.0039, 0, 0});
  bad.p_base.z() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(p->update(bad, {}));
  ASSERT_TRUE(p->update(at({0.0039, 0, 0}), {}));  // global search again
  EXPECT_LT(tangent_of(*p).y(), 0.0);              // the nearer, falling branch
}

TEST_F(FollowCurveTest, DerivativeAndGradientMatchFiniteDifferences) {
  auto p = make({{"polyline", {{"points", {{0, 0, 0}, {0.01, 0.005, 0}, {0.02, 0, 0.003}}}}}});
  std::mt19937 rng(76);
  for (int trial = 0; trial < 50; ++trial) {
    ASSERT_TRUE(p->update(at(Vector3(0.01, 0, 0) + vt::random_vector(rng, 0.005)), {}));
    const Vector6 dx = vt::random_dx(rng, 0.002, 0.3);
    EXPECT_LT(vt::derivative_error(*p, dx), 1e-6);
    EXPECT_LT(vt::gradient_error(*p, dx), 1e-6);
  }
}

TEST_F(FollowCurveTest, ObjectiveMovesAlongTheTangentButNotPastAnEnd) {
  auto p = make({{"polyline", {{"points", {{0, 0, 0}, {0.01, 0, 0}}}}}, {"gain", 0.5}});
  Vector6 desired;
  desired << 2e-4, 1e-4, 0, 0, 0, 0;
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  ASSERT_TRUE(p->update(at({0.005, 0.001, 0}), vt::command_with(desired)));
  p->objective(block);
  EXPECT_NEAR(block.target(0), 1e-4, 1e-18);
  EXPECT_LT((block.rows.row(0).head<3>().transpose() - Vector3::UnitX()).norm(), 1e-15);
  ASSERT_TRUE(p->update(at({0.0102, 0.0, 0}), vt::command_with(desired)));  // past the end
  p->objective(block);
  EXPECT_EQ(block.target(0), 0.0);
  ASSERT_TRUE(p->update(at({0.0102, 0.0, 0}), vt::command_with(-desired)));  // back is fine
  p->objective(block);
  EXPECT_NEAR(block.target(0), -1e-4, 1e-18);
}

TEST_F(FollowCurveTest, RealTimeCallsDoNotAllocate) {
  auto sine = make({{"sinusoid", paper_sinusoid_json()}});
  auto poly = make({{"polyline", {{"points", {{0, 0, 0}, {0.01, 0, 0}, {0.02, 0.01, 0}}}}}});
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  ErrorValue value;
  vt::AllocationScope scope;
  for (auto* p : {sine.get(), poly.get()}) {
    ASSERT_TRUE(p->update(at({0.001, 0.002, 0}), {}));   // global
    ASSERT_TRUE(p->update(at({0.0012, 0.002, 0}), {}));  // local
    p->objective(block);
    p->error(Vector6::Constant(1e-3), value);
    (void)p->nominal_error();
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST_F(FollowCurveTest, BadParametersAreNamed) {
  const char* name = "follow_curve";
  EXPECT_EQ(vt::creation_error(registry_, name, Json::object()),
            "expected exactly one curve, sinusoid or polyline, got neither");
  EXPECT_EQ(vt::creation_error(registry_, name,
                               {{"sinusoid", paper_sinusoid_json()},
                                {"polyline", {{"points", {{0, 0, 0}, {1, 0, 0}}}}}}),
            "expected exactly one curve, sinusoid or polyline, got both");
  Json s = paper_sinusoid_json();
  s["end"] = -0.02;
  EXPECT_EQ(vt::creation_error(registry_, name, {{"sinusoid", s}}),
            "sinusoid.end: expected a number > start (-0.015), got -0.02");
  s = paper_sinusoid_json();
  s["amplitude_axis"] = {2, 0, 0};
  EXPECT_EQ(
      vt::creation_error(registry_, name, {{"sinusoid", s}}),
      "sinusoid.amplitude_axis: expected a direction not parallel to axis, got [2.0,0.0,0.0]");
  s = paper_sinusoid_json();
  s["wavelength"] = 0;
  EXPECT_EQ(vt::creation_error(registry_, name, {{"sinusoid", s}}),
            "sinusoid.wavelength: expected a positive number, got 0");
  s = paper_sinusoid_json();
  s.erase("start");
  EXPECT_EQ(vt::creation_error(registry_, name, {{"sinusoid", s}}),
            "sinusoid.start: required key is missing");
  EXPECT_EQ(vt::creation_error(registry_, name, {{"polyline", {{"points", {{0, 0, 0}}}}}}),
            "polyline.points: expected at least 2 element(s), got 1");
  EXPECT_EQ(vt::creation_error(registry_, name,
                               {{"polyline", {{"points", {{0, 0, 0}, {1, 0, 0}, {1, 0, 0}}}}}}),
            "polyline.points[2]: expected a point distinct from points[1], got [1.0,0.0,0.0]");
  EXPECT_EQ(vt::creation_error(
                registry_, name,
                {{"polyline", {{"points", {{0, 0, 0}, {1, 0, 0}}}}}, {"perpendicular_weight", -2}}),
            "perpendicular_weight: expected a non-negative number, got -2");
}

}  // namespace
