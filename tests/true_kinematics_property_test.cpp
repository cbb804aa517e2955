// Property test of the hard guarantee (docs/safety.md): on the robot's TRUE forward kinematics,
// no forbidden boundary is crossed by more than the fixture's tolerance after an ok cycle, and
// every other cycle commands dq = 0 and says why.
//
// Random closed loops on the shipped URDF robots (Panda, iiwa14, UR5e, UR5, dVRK PSM, a planar
// 2-link arm), every constrained primitive (point, plane, line, direction, port, rotation about
// a line, in closed form; curve, the distance to a sinusoid extended past its ends along the end
// tangents, as plugins/follow_curve/README.md defines its error, by dense sampling and
// golden-section refinement), hard and soft, linear (qp) and nonlinear (sqp) form,
// user pushes up to 100 N and 10 N m, starts drawn at random and near singularities, no joint-step
// bound in the file. After each ok cycle q += dq and the error is measured on orocos KDL's forward
// kinematics of the URDF (tests/support/kdl_chain.h), with the error's closed form written
// here: nothing of vfkit's kinematics, task frames or primitives is used to judge.
//
// VFKIT_PROPERTY_CYCLES sets the number of cycles (default 100000).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <string>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include "allocation_counter.h"
#include "kdl_chain.h"
#include "vfkit/controller.h"

namespace vfkit {
namespace {

namespace fs = std::filesystem;

struct RobotCase {
  const char* file;
  const char* base;
  const char* tip;
};

const RobotCase kRobots[] = {
    {"panda.urdf", "panda_link0", "panda_hand_tcp"},
    {"iiwa14.urdf", "iiwa_link_0", "iiwa_link_ee"},
    {"ur5e.urdf", "base_link", "tool0"},
    {"ur5.urdf", "base_link", "tool0"},
    {"dvrk_psm.urdf", "PSM1_base_link", "PSM1_tool_tip_link"},
    {"planar_2link.urdf", "base", "tip"},
};

enum class Kind { point, plane, line, direction, port, rotation, curve };
const char* name_of(Kind k) {
  switch (k) {
    case Kind::point:
      return "stay_on_point";
    case Kind::plane:
      return "stay_above_plane";
    case Kind::line:
      return "move_along_line";
    case Kind::direction:
      return "maintain_direction";
    case Kind::port:
      return "port";
    case Kind::rotation:
      return "rotate_around_line";
    case Kind::curve:
      return "follow_curve";
  }
  return "";
}

// The sinusoid c(s) = origin + s a + A sin(2 pi s / lambda) b, s in [start, end].
struct Sinusoid {
  Vector3 origin = Vector3::Zero(), a = Vector3::UnitX(), b = Vector3::UnitY();
  double amplitude = 0.0, wavelength = 1.0, start = 0.0, end = 1.0;

  Vector3 at(double s) const {
    return origin + s * a + amplitude * std::sin(2.0 * std::numbers::pi * s / wavelength) * b;
  }
  Vector3 tangent(double s) const {
    const double k = 2.0 * std::numbers::pi / wavelength;
    return (a + amplitude * k * std::cos(k * s) * b).normalized();
  }
  // Distance from p to the curve, extended past each end by the ray along its end tangent:
  // every local minimum of |c(s) - p| over 4000 samples refined by golden section between its
  // neighbours, and the two rays.
  double distance(const Vector3& p) const {
    constexpr int kSamples = 4000;
    const double h = (end - start) / kSamples;
    auto d2 = [&](double s) { return (at(s) - p).squaredNorm(); };
    double best = std::numeric_limits<double>::infinity();
    double previous = d2(start), current = d2(start + h);
    best = std::min(best, previous);
    for (int i = 1; i <= kSamples; ++i) {
      const double next = i < kSamples ? d2(start + (i + 1) * h) : kInfinity;
      if (current <= previous && current <= next) {
        double lo = start + (i - 1) * h, hi = std::min(start + (i + 1) * h, end);
        const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
        for (int k = 0; k < 80; ++k) {
          const double m1 = hi - ratio * (hi - lo), m2 = lo + ratio * (hi - lo);
          if (d2(m1) < d2(m2)) {
            hi = m2;
          } else {
            lo = m1;
          }
        }
        best = std::min({best, current, d2(0.5 * (lo + hi))});
      }
      previous = current;
      current = next;
    }
    best = std::min(best, d2(end));
    for (const auto& [s, outward] : {std::pair{end, 1.0}, std::pair{start, -1.0}}) {
      const Vector3 l = outward * tangent(s), r = p - at(s);
      const double t = l.dot(r);
      if (t > 0.0) best = std::min(best, (r - t * l).squaredNorm());
    }
    return std::sqrt(best);
  }
};

// The fixture's geometry as the test knows it, and its error in closed form at a tip pose.
struct Geometry {
  Kind kind = Kind::point;
  Vector3 point = Vector3::Zero();       // point, plane point, line point, port
  Vector3 direction = Vector3::UnitZ();  // plane normal, line direction, reference direction
  double limit = 0.0;
  double tolerance = 0.0;
  Sinusoid curve;

  double error(const Vector3& p, const Vector3& z) const {
    switch (kind) {
      case Kind::curve:
        return curve.distance(p);
      case Kind::point:
        return (p - point).norm();
      case Kind::plane:
        return -direction.dot(p - point);
      case Kind::line: {
        const Vector3 d = p - point;
        return (d - direction * direction.dot(d)).norm();
      }
      case Kind::direction:
        return z.cross(direction).norm();
      case Kind::port: {
        const Vector3 d = point - p;
        return (d - z * z.dot(d)).norm();
      }
      case Kind::rotation:  // the sine of the tool axis' tilt out of the plane normal to l_r
        return std::abs(z.dot(direction));
    }
    return 0.0;
  }
};

Vector3 random_unit(std::mt19937& rng, bool planar) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vector3 v(n(rng), n(rng), planar ? 0.0 : n(rng));
  return v.normalized();
}

struct Stats {
  long cycles = 0, ok = 0, corrected = 0, shortened = 0;
  long corrections_counted = 0;      // cycles with a correction or a shortened step
  std::size_t allocations = 0;       // by the controller's step() in linear-form episodes
  std::map<std::string, long> held;  // status: reason -> cycles
  double worst_excess = -1.0;        // true error minus (limit + tolerance), over ok cycles
  std::string worst_case;
  // Per primitive: ok cycles, and the largest true error as a fraction of the limit (the pushes
  // do reach the boundaries; the plane's limit is a margin, left out).
  std::map<std::string, std::pair<long, double>> reach;
};

class Episode {
 public:
  Episode(const RobotCase& robot, Kind kind, bool soft, bool linear, bool singular,
          std::mt19937& rng, const PluginRegistry& registry)
      : chain_(testing::kdl_chain(fs::path(VFKIT_URDF_MODELS_DIR) / robot.file, robot.base,
                                  robot.tip)),
        fk_(chain_) {
    const bool planar = std::string(robot.file) == "planar_2link.urdf";
    std::uniform_real_distribution<double> u(0.0, 1.0);
    // The start: random within the limits, or the most singular of 100 random draws.
    Json probe = base(robot, linear);
    probe["fixtures"] = Json::array({follow(false)});
    Controller probe_controller(parse_assembly(probe, ".", "probe.json"), registry);
    const JointLimits& limits = probe_controller.robot().joint_limits();
    const int n = probe_controller.dof();
    KDL::ChainJntToJacSolver jacobian(chain_);
    double smallest = kInfinity;
    for (int draw = 0; draw < (singular ? 100 : 1); ++draw) {
      VectorX q(n);
      for (int j = 0; j < n; ++j) {
        const double lo = std::max(limits.lower[j], -3.0), hi = std::min(limits.upper[j], 3.0);
        q[j] = lo + (hi - lo) * (0.05 + 0.9 * u(rng));
      }
      KDL::JntArray q_kdl(n);
      q_kdl.data = q;
      KDL::Jacobian J(n);
      jacobian.JntToJac(q_kdl, J);
      const int rows = planar ? 2 : 6;
      const double sigma =
          Eigen::JacobiSVD<MatrixX>(J.data.topRows(rows)).singularValues().tail(1)[0];
      if (sigma < smallest) {
        smallest = sigma;
        q_ = q;
      }
    }
    Vector3 p, z;
    pose(q_, p, z);

    g_.kind = kind;
    const bool angle = kind == Kind::direction || kind == Kind::rotation;
    g_.limit = angle ? 0.01 + 0.09 * u(rng) : 0.0005 + 0.0095 * u(rng);
    Json params;
    Json frame = {{"name", "tip"}, {"link", robot.tip}};
    switch (kind) {
      case Kind::point:
        g_.point = p + 0.9 * g_.limit * u(rng) * random_unit(rng, planar);
        params = {{"point", {g_.point.x(), g_.point.y(), g_.point.z()}}};
        break;
      case Kind::plane:
        g_.direction = random_unit(rng, planar);
        g_.limit = -0.002 * u(rng);  // a margin on the free side
        g_.point = p - (-g_.limit + 0.01 * u(rng)) * g_.direction;
        params = {{"point", {g_.point.x(), g_.point.y(), g_.point.z()}},
                  {"normal", {g_.direction.x(), g_.direction.y(), g_.direction.z()}}};
        break;
      case Kind::line: {
        g_.direction = random_unit(rng, planar);
        Vector3 lateral = random_unit(rng, planar).cross(g_.direction);
        if (planar || lateral.norm() < 1e-3) lateral = Vector3::UnitZ().cross(g_.direction);
        g_.point = p + 0.9 * g_.limit * u(rng) * lateral.normalized();
        params = {{"point", {g_.point.x(), g_.point.y(), g_.point.z()}},
                  {"direction", {g_.direction.x(), g_.direction.y(), g_.direction.z()}}};
        break;
      }
      case Kind::direction: {
        const Vector3 axis = random_unit(rng, false).cross(z).normalized();
        const double tilt = std::asin(0.9 * g_.limit * u(rng));
        g_.direction = Eigen::AngleAxisd(tilt, axis) * z;
        params = {{"direction", {g_.direction.x(), g_.direction.y(), g_.direction.z()}}};
        break;
      }
      case Kind::rotation: {  // l_r normal to the tool axis, then tilted by less than the limit
        const Vector3 normal = random_unit(rng, false).cross(z).normalized();
        g_.direction = (normal + 0.9 * g_.limit * u(rng) * z).normalized();
        params = {{"direction", {g_.direction.x(), g_.direction.y(), g_.direction.z()}}};
        break;
      }
      case Kind::curve: {
        // A sinusoid through (near) the tip, its radius of curvature >= 5 mm (>= 2.5 limits):
        // the closest point is unique near the curve, as the primitive's local search assumes.
        g_.limit = 0.0005 + 0.0015 * u(rng);
        Sinusoid& c = g_.curve;
        c.a = random_unit(rng, planar);
        c.b = (planar ? Vector3::UnitZ() : random_unit(rng, false)).cross(c.a).normalized();
        c.wavelength = 0.04 + 0.06 * u(rng);
        const double k = 2.0 * std::numbers::pi / c.wavelength;
        c.amplitude = u(rng) / (k * k * 0.005);
        const double here = 0.0;  // the tip's curve parameter
        c.start = here - (0.2 + 0.8 * u(rng)) * c.wavelength;
        c.end = here + (0.2 + 0.8 * u(rng)) * c.wavelength;
        const Vector3 normal = (c.b - c.b.dot(c.tangent(here)) * c.tangent(here)).normalized();
        const Vector3 binormal = c.tangent(here).cross(normal);
        const double angle = planar ? 0.0 : 2.0 * std::numbers::pi * u(rng);
        const Vector3 offset = std::cos(angle) * normal + std::sin(angle) * binormal;
        c.origin = p - 0.9 * g_.limit * u(rng) * offset;  // c(0) = origin
        params = {{"sinusoid",
                   {{"origin", {c.origin.x(), c.origin.y(), c.origin.z()}},
                    {"axis", {c.a.x(), c.a.y(), c.a.z()}},
                    {"amplitude_axis", {c.b.x(), c.b.y(), c.b.z()}},
                    {"amplitude", c.amplitude},
                    {"wavelength", c.wavelength},
                    {"start", c.start},
                    {"end", c.end}}}};
        break;
      }
      case Kind::port: {
        Vector3 lateral = random_unit(rng, false).cross(z);
        g_.point = p + (0.2 * u(rng) - 0.1) * z + 0.9 * g_.limit * u(rng) * lateral.normalized();
        params = {{"port", {g_.point.x(), g_.point.y(), g_.point.z()}}};
        frame = {{"name", "tip"},
                 {"type", "closest_point"},
                 {"link", robot.tip},
                 {"target", {g_.point.x(), g_.point.y(), g_.point.z()}}};
        break;
      }
    }
    const double preferred = !soft                 ? g_.limit
                             : kind == Kind::plane ? g_.limit - 0.002
                                                   : 0.5 * g_.limit;
    Json constraint = {{"form", linear ? "linear" : "nonlinear"},
                       {"hyperplanes", 4 + static_cast<int>(u(rng) * 28)},
                       {"preferred", preferred},
                       {"limit", g_.limit}};
    if (soft) constraint["slack_weight"] = std::pow(10.0, -3.0 + 6.0 * u(rng));
    g_.tolerance = angle ? kDefaultAngleTolerance : kDefaultLengthTolerance;

    Json doc = base(robot, linear);
    doc["robot"]["q0"] = std::vector<double>(q_.data(), q_.data() + n);
    doc["frames"] = Json::array({frame, {{"name", "hand"}, {"link", robot.tip}}});
    doc["fixtures"] = Json::array({{{"name", "fixture"},
                                    {"primitive", name_of(kind)},
                                    {"frame", "tip"},
                                    {"weight", 0.0},
                                    {"params", params},
                                    {"constraint", constraint}},
                                   follow(u(rng) < 0.5)});
    linear_ = linear;
    label_ = std::string(robot.file) + " " + name_of(kind) + (soft ? " soft " : " hard ") +
             (linear ? "linear" : "nonlinear") + (singular ? " singular" : "");
    controller_ = std::make_unique<Controller>(parse_assembly(doc, ".", "episode.json"), registry);
  }

  void run(int cycles, std::mt19937& rng, Stats& stats) {
    Controller& c = *controller_;
    VectorX dq(c.dof());
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Vector6 w = Vector6::Zero();
    Vector3 p, z;
    pose(q_, p, z);
    double before = g_.error(p, z);
    for (int k = 0; k < cycles; ++k) {
      if (k % 25 == 0) {  // a new push: up to 100 N and 10 N m
        const double size = std::abs(u(rng));
        w << 100.0 * size * random_unit(rng, false), 10.0 * size * random_unit(rng, false);
      }
      dq.setConstant(7.0);
      const std::size_t before_step = testing::allocation_count();
      const CycleResult r = c.step(q_, w, dq);
      // The cycle allocates nothing after the first, corrections and shortening included
      // (qp; sqp keeps NLopt's work array per solve, docs/safety.md).
      if (k > 0 && linear_) stats.allocations += testing::allocation_count() - before_step;
      if (r.corrections > 0 || r.step_scale < 1.0) ++stats.corrections_counted;
      ++stats.cycles;
      ASSERT_TRUE(dq.allFinite()) << label_;
      if (r.status != CycleStatus::ok) {
        ASSERT_TRUE(dq.isZero(0.0)) << label_ << ": " << to_string(r.status);
        ASSERT_GT(std::string(r.reason).size(), 0u) << label_;
        ++stats.held[std::string(to_string(r.status)) + ": " + r.reason];
        continue;
      }
      ++stats.ok;
      auto& [ok_cycles, reached] = stats.reach[name_of(g_.kind)];
      ++ok_cycles;
      if (r.corrections > 0) ++stats.corrected;
      if (r.step_scale < 1.0) ++stats.shortened;
      q_ += dq;
      pose(q_, p, z);
      const double error = g_.error(p, z);
      if (g_.limit > 0.0) reached = std::max(reached, error / g_.limit);
      const double edge = g_.limit + g_.tolerance;
      // A start past the boundary may not go further out; otherwise it must stay inside.
      const double excess = before > edge ? error - before : error - edge;
      if (excess > stats.worst_excess) {
        stats.worst_excess = excess;
        stats.worst_case = label_;
      }
      ASSERT_LE(excess, 1e-12) << label_ << ", cycle " << k << ": true error " << error
                               << " against limit " << g_.limit << " + " << g_.tolerance;
      before = error;
    }
  }

 private:
  static Json follow(bool rotation) {
    return {{"name", "hand"},
            {"primitive", "follow_input"},
            {"frame", "hand"},
            {"params", {{"rotation", rotation}}}};
  }
  static Json base(const RobotCase& robot, bool linear) {
    return Json{{"robot",
                 {{"plugin", "urdf"},
                  {"params",
                   {{"file", (fs::path(VFKIT_URDF_MODELS_DIR) / robot.file).string()},
                    {"base_link", robot.base},
                    {"tip_link", robot.tip}}}}},
                {"frames", {{{"name", "hand"}, {"link", robot.tip}}}},
                // sqp's CPU-time cap out of reach: this test is about answers, not deadlines.
                {"solver",
                 {{"plugin", linear ? "qp" : "sqp"},
                  {"params", linear ? Json::object() : Json{{"max_time", 10.0}}}}},
                {"period", 0.001},
                {"input", {{"frame", "hand"}}}};
  }
  void pose(const VectorX& q, Vector3& p, Vector3& z) {
    KDL::JntArray q_kdl(static_cast<unsigned>(q.size()));
    q_kdl.data = q;
    KDL::Frame F;
    fk_.JntToCart(q_kdl, F);
    p = Vector3(F.p.x(), F.p.y(), F.p.z());
    z = Vector3(F.M(0, 2), F.M(1, 2), F.M(2, 2));
  }

  KDL::Chain chain_;
  KDL::ChainFkSolverPos_recursive fk_;
  VectorX q_;
  Geometry g_;
  std::string label_;
  bool linear_ = true;
  std::unique_ptr<Controller> controller_;
};

TEST(TrueKinematics, NoForbiddenBoundaryIsCrossedOnTheRobotBeyondItsTolerance) {
  const char* env = std::getenv("VFKIT_PROPERTY_CYCLES");
  const long total = env ? std::atol(env) : 100000;
  constexpr int kCyclesPerEpisode = 200;
  PluginRegistry registry;
  std::mt19937 rng(20261217);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Stats stats;
  const Kind kinds[] = {Kind::point, Kind::plane,    Kind::line, Kind::direction,
                        Kind::port,  Kind::rotation, Kind::curve};
  constexpr long kKinds = std::size(kinds);
  for (long e = 0; stats.cycles < total; ++e) {
    constexpr long kRobotCount = std::size(kRobots);
    const RobotCase& robot = kRobots[e % kRobotCount];
    const Kind kind = kinds[(e / kRobotCount) % kKinds];
    const bool soft = (e / (kKinds * kRobotCount)) % 2 == 1;
    const bool linear = (e / (2 * kKinds * kRobotCount)) % 2 == 0;
    const bool singular = u(rng) < 0.3;
    Episode episode(robot, kind, soft, linear, singular, rng, registry);
    episode.run(kCyclesPerEpisode, rng, stats);
    if (::testing::Test::HasFatalFailure()) return;
  }
  std::printf(
      "%ld cycles: %ld ok (%ld corrected by a re-solve, %ld shortened), worst true excess "
      "%.3g (%s)\n",
      stats.cycles, stats.ok, stats.corrected, stats.shortened, stats.worst_excess,
      stats.worst_case.c_str());
  for (const auto& [why, n] : stats.held) std::printf("  held %ld: %s\n", n, why.c_str());
  for (const auto& [name, r] : stats.reach) {
    std::printf("  %-20s %6ld ok cycles, largest true error %.4f of the limit\n", name.c_str(),
                r.first, r.second);
    if (name != "stay_above_plane") {
      EXPECT_GT(r.second, 0.99) << name << ": the pushes never reached the boundary";
    }
  }
  EXPECT_GT(stats.ok, stats.cycles / 2) << "the controller holds more than it moves";
  EXPECT_GT(stats.corrections_counted, 0) << "the correction path was not exercised";
  EXPECT_EQ(stats.allocations, 0u) << "qp cycles allocated, corrections included";
}

}  // namespace
}  // namespace vfkit
