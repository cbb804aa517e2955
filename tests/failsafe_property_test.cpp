// Property test of fail-safe control (docs/safety.md): >= 100000 random cycles (random
// configurations within the joint limits, forces up to 10x nominal, random hard and soft fixtures
// from the primitive library, both constraint forms, every solver plugin: qp and lsi linear, sqp
// nonlinear, ipopt both; planar_nlink and steady_hand). After every cycle q += dq and the robot's
// TRUE forward kinematics is checked against every forbidden boundary, and dq against the joint
// limits.
//
// The bound. The controller guarantees the hard constraints on the linearised state
// p(q) + J(q) dq to kFeasibilityTolerance (1e-9). The true tip is p(q + dq) = p(q) + J dq + r
// with |r| <= 1/2 sum_ij sup|d2p/dq_i dq_j| |dq_i| |dq_j| <= 1/2 M |dq|_1^2, where for a
// revolute pair |d2p/dq_i dq_j| = |a_i x (a_j x (p - o_j))| <= the lever arm |p - o_j|, for a
// revolute-prismatic pair <= 1 (the rotated unit axis), and 0 for two prismatic joints. Both
// robots here have lever arms under 1 m, so M = 1 m. Every constraint value used (a face
// n_k'e, the norm |e|, the plane depth -d'e) is 1-Lipschitz in the tip position, hence
//   true excess <= 1e-9 + 1/2 (1 m) |dq|_1^2.
// The test asserts that bound on every successful cycle and reports the largest measured
// ratio excess / bound. Failed cycles must command exactly dq = 0; no cycle may return NaN.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <string>

#include <vfkit/controller.h>
#include <vfkit/polytope.h>

namespace vfkit {
namespace {

constexpr double kTolerance = 1e-9;  // the controller's kFeasibilityTolerance
constexpr double kLever = 1.0;       // M above, metres
constexpr int kHyperplanes = 16;

struct RobotCase {
  const char* plugin;
  Json params;
  const char* tip;
  double step;  // max_joint_step (rad or m)
};

RobotCase planar() {
  return {"planar_nlink", Json{{"links", {0.4, 0.3, 0.2}}, {"joint_limits", {2.8}}}, "tip", 0.02};
}
RobotCase steady_hand() { return {"steady_hand", Json::object(), "tool_tip", 0.002}; }

// What the test knows about a fixture, to check it on the true kinematics.
struct Bound {
  bool plane = false;
  bool linear = false;
  Vector3 point, normal;
  double limit = 0.0;
};

struct Stats {
  long cycles = 0;
  std::map<std::string, long> statuses;
  double worst_ratio = 0.0;  // true excess / bound, over successful cycles with an excess > 0
  double worst_excess = 0.0;
};

class Episode {
 public:
  Episode(const RobotCase& robot, const std::string& solver, const std::string& form,
          std::mt19937& rng, const PluginRegistry& registry) {
    // The start: a random configuration within the limits (probe the robot for them).
    Json probe = base(robot, solver);
    probe["fixtures"] = Json::array({follow()});
    Controller probe_controller(parse_assembly(probe, ".", "probe.json"), registry);
    const JointLimits& limits = probe_controller.robot().joint_limits();
    const int n = probe_controller.dof();
    q_ = VectorX(n);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int j = 0; j < n; ++j) {
      const double lo = std::max(limits.lower[j], -3.0), hi = std::min(limits.upper[j], 3.0);
      q_[j] = lo + (hi - lo) * (0.05 + 0.9 * u(rng));
    }
    VectorX dq0(n);
    probe_controller.step(q_, Vector6::Zero(), dq0);
    const Vector3 tip = probe_controller.frame_state(0).p_base;

    Json doc = base(robot, solver);
    doc["robot"]["q0"] = std::vector<double>(q_.data(), q_.data() + n);
    Json fixtures = Json::array({follow()});
    const int count = 1 + static_cast<int>(u(rng) * 2.0);
    for (int i = 0; i < count; ++i) {
      Bound b;
      b.linear = form == "linear";
      b.plane = u(rng) < 0.4;
      const bool soft = u(rng) < 0.3;
      Json constraint = {{"form", form}, {"hyperplanes", kHyperplanes}};
      std::string name = "f";
      name += std::to_string(i);
      Json f = {{"name", name}, {"frame", "tip"}, {"weight", 0.0}};
      if (b.plane) {
        Vector3 d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
        if (std::string(robot.plugin) == "planar_nlink") d.z() = 0.0;
        d.normalize();
        b.normal = d;
        b.limit = -0.002 * u(rng);
        const double height = -b.limit + 0.01 * u(rng);  // on the free side, 0..10 mm inside
        b.point = tip - height * d;
        f["primitive"] = "stay_above_plane";
        f["params"] = {{"point", {b.point.x(), b.point.y(), b.point.z()}},
                       {"normal", {d.x(), d.y(), d.z()}}};
        constraint["preferred"] = soft ? b.limit - 0.002 : b.limit;
      } else {
        b.limit = 0.0005 + 0.0095 * u(rng);
        Vector3 offset(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
        if (std::string(robot.plugin) == "planar_nlink") offset.z() = 0.0;
        offset *= 0.9 * b.limit * u(rng) / std::max(offset.norm(), 1e-12);
        b.point = tip + offset;
        f["primitive"] = "stay_on_point";
        f["params"] = {{"point", {b.point.x(), b.point.y(), b.point.z()}}};
        constraint["preferred"] = soft ? 0.5 * b.limit : b.limit;
      }
      if (soft) {
        constraint["limit"] = b.limit;
        constraint["slack_weight"] = std::pow(10.0, -3.0 + 6.0 * u(rng));
      }
      f["constraint"] = constraint;
      fixtures.push_back(f);
      bounds_.push_back(b);
    }
    doc["fixtures"] = fixtures;
    controller_ = std::make_unique<Controller>(parse_assembly(doc, ".", "episode.json"), registry);
    truth_ = registry.create_robot(robot.plugin, robot.params, {});
  }

  void run(int cycles, std::mt19937& rng, Stats& stats) {
    Controller& c = *controller_;
    const JointLimits& limits = c.robot().joint_limits();
    std::uniform_real_distribution<double> force(-10.0, 10.0);  // nominal 1 N: 1 mm per cycle
    VectorX dq(c.dof());
    const std::vector<Vector3> normals = sphere_normals(kHyperplanes);
    for (int k = 0; k < cycles; ++k) {
      Vector6 w = Vector6::Zero();
      for (int i = 0; i < 3; ++i) w[i] = force(rng);
      dq.setConstant(7.0);
      const CycleResult r = c.step(q_, w, dq);
      ++stats.cycles;
      ++stats.statuses[to_string(r.status)];
      ASSERT_TRUE(dq.allFinite()) << "NaN left the controller, status " << to_string(r.status);
      if (r.status != CycleStatus::ok) {
        ASSERT_TRUE(dq.isZero(0.0)) << to_string(r.status);
        continue;
      }
      q_ += dq;
      for (int j = 0; j < c.dof(); ++j) {
        ASSERT_GE(q_[j], limits.lower[j] - kTolerance) << "joint " << j;
        ASSERT_LE(q_[j], limits.upper[j] + kTolerance) << "joint " << j;
      }
      // The true tip at q + dq, from the robot's own forward kinematics.
      ASSERT_TRUE(robot_at(q_));
      const Vector3 tip = truth_->link_pose(tip_link_).translation();
      const double bound = kTolerance + 0.5 * kLever * dq.lpNorm<1>() * dq.lpNorm<1>();
      for (const Bound& b : bounds_) {
        double value;
        if (b.plane) {
          value = -b.normal.dot(tip - b.point);
        } else if (b.linear) {
          value = -kInfinity;
          for (const Vector3& n : normals) value = std::max(value, n.dot(tip - b.point));
        } else {
          value = (tip - b.point).norm();
        }
        const double excess = value - b.limit;
        ASSERT_LE(excess, bound) << "cycle " << k << " |dq|_1 " << dq.lpNorm<1>();
        if (excess > 0.0) {
          stats.worst_excess = std::max(stats.worst_excess, excess);
          stats.worst_ratio = std::max(stats.worst_ratio, excess / bound);
        }
      }
    }
  }

 private:
  static Json follow() {
    return {{"name", "hand"},
            {"primitive", "follow_input"},
            {"frame", "tip"},
            {"params", {{"rotation", false}}}};
  }
  static Json base(const RobotCase& robot, const std::string& solver) {
    return Json{{"robot", {{"plugin", robot.plugin}, {"params", robot.params}}},
                {"frames", {{{"name", "tip"}, {"link", robot.tip}}}},
                // Ipopt's wall-time cap generous (not a 1 kHz solver; sanitizer builds).
                {"solver",
                 {{"plugin", solver},
                  {"params", solver == "ipopt" ? Json{{"max_time", 60.0}} : Json::object()}}},
                {"period", 0.001},
                {"input", {{"force_gain", 1.0}, {"max_translation", 0.01}}},
                {"bounds", {{"max_joint_step", {robot.step}}, {"joint_limits", true}}}};
  }
  bool robot_at(const VectorX& q) {
    if (tip_link_ < 0) tip_link_ = truth_->link_index(controller_->assembly().frames[0].link);
    return truth_->set_configuration(q);
  }

  std::unique_ptr<Controller> controller_;
  PluginPtr<Robot> truth_;  // a separate instance of the robot: the true kinematics
  std::vector<Bound> bounds_;
  VectorX q_;
  int tip_link_ = -1;
};

// VFKIT_PROPERTY_CYCLES (default 100000) scales every run's episodes: the sanitized suite
// (tools/test_asan.sh) checks the same properties on a fifth of the cycles.
int scaled_episodes(int episodes) {
  const char* env = std::getenv("VFKIT_PROPERTY_CYCLES");
  const double total = env ? std::atof(env) : 100000.0;
  return std::max(1, static_cast<int>(episodes * std::min(1.0, total / 100000.0)));
}

Stats run(const std::string& solver, const std::string& form, int episodes, int cycles,
          unsigned seed) {
  episodes = scaled_episodes(episodes);
  PluginRegistry registry;
  std::mt19937 rng(seed);
  Stats stats;
  for (int e = 0; e < episodes; ++e) {
    const RobotCase robot = e % 2 == 0 ? planar() : steady_hand();
    Episode episode(robot, solver, form, rng, registry);
    episode.run(cycles, rng, stats);
    if (::testing::Test::HasFatalFailure()) {
      ADD_FAILURE() << "episode " << e << " robot " << robot.plugin;
      return stats;
    }
  }
  std::string summary;
  for (const auto& [status, count] : stats.statuses)
    summary.append(" ").append(status).append("=").append(std::to_string(count));
  std::printf("[property] %s/%s: %ld cycles,%s; worst true excess %.3g m (%.3g of the bound)\n",
              solver.c_str(), form.c_str(), stats.cycles, summary.c_str(), stats.worst_excess,
              stats.worst_ratio);
  EXPECT_EQ(stats.cycles, static_cast<long>(episodes) * cycles);
  // Not trivially passing: most cycles are successful motions.
  EXPECT_GE(stats.statuses["ok"], stats.cycles * 8 / 10);
  return stats;
}

TEST(FailSafeProperty, LinearFormWithQpNeverCrossesAHardBoundOnTheTrueKinematics) {
  Stats stats = run("qp", "linear", 800, 50, 11);
  // qp itself must not fail on these problems (random forces, an idle roll joint on the
  // Steady-Hand with H's regularisation alone): a failure holds the robot still for nothing.
  EXPECT_EQ(stats.statuses["solver_failure"], 0);
  EXPECT_EQ(stats.statuses["unsafe_solution"], 0);
}
TEST(FailSafeProperty, LinearFormWithLsiNeverCrossesAHardBoundOnTheTrueKinematics) {
  (void)run("lsi", "linear", 800, 50, 12);
}
TEST(FailSafeProperty, NonlinearFormWithSqpNeverCrossesAHardBoundOnTheTrueKinematics) {
  Stats stats = run("sqp", "nonlinear", 400, 50, 13);
  // A warm solve the KKT check refuses is retried cold (solvers/sqp/README.md, cold retry):
  // without it 0.41 % of these cycles held the robot (82 of 20000), with it 0.07 %.
  EXPECT_LE(stats.statuses["solver_failure"], stats.cycles / 500);
}
// Ipopt takes tens of milliseconds per cycle here (it is not a 1 kHz solver): 500 cycles of
// each form, on the same robots and fixtures.
TEST(FailSafeProperty, NonlinearFormWithIpoptNeverCrossesAHardBoundOnTheTrueKinematics) {
  (void)run("ipopt", "nonlinear", 10, 50, 14);
}
TEST(FailSafeProperty, LinearFormWithIpoptNeverCrossesAHardBoundOnTheTrueKinematics) {
  (void)run("ipopt", "linear", 10, 50, 15);
}

}  // namespace
}  // namespace vfkit
