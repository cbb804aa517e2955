#include "scene.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <urdf_parser/urdf_parser.h>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "vfkit/controller.h"
#include "vfkit/fixture_errors.h"
#include "vfkit/fixture_layout.h"
#include "vfkit/sdk/errors.h"

namespace vfkit::view {
namespace {

namespace fs = std::filesystem;

// Seven significant digits: 0.1 um on a 1 m scene, and a document a third the size of one
// written with round-trip precision.
double compact(double v) {
  if (!std::isfinite(v)) return v;
  char text[32];
  std::snprintf(text, sizeof text, "%.7g", v);
  return std::strtod(text, nullptr);
}

Json number(double v) { return std::isfinite(v) ? Json(compact(v)) : Json(nullptr); }

Json point(const Vector3& p) {
  return Json::array({compact(p.x()), compact(p.y()), compact(p.z())});
}

Json vertices(const std::vector<Vector3>& vs, int dim) {
  Json out = Json::array();
  for (const Vector3& v : vs) {
    Json row = Json::array();
    for (int k = 0; k < dim; ++k) row.push_back(compact(v[k]));
    out.push_back(std::move(row));
  }
  return out;
}

// Points of the exact region of radius r in error space: a circle (dim 2, in order), a sphere
// (dim 3, spread by the golden-angle spiral: the page takes their hull), the level (dim 1).
std::vector<Vector3> exact_region(int dim, double r, int points) {
  std::vector<Vector3> out;
  if (dim == 1) {
    out.emplace_back(r, 0.0, 0.0);
  } else if (dim == 2) {
    for (int k = 0; k < points; ++k) {
      const double a = 2.0 * std::numbers::pi * k / points;
      out.emplace_back(r * std::cos(a), r * std::sin(a), 0.0);
    }
  } else if (dim == 3) {
    const int n = 4 * points;
    const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
    for (int k = 0; k < n; ++k) {
      const double z = 1.0 - 2.0 * (k + 0.5) / n;
      const double rho = std::sqrt(1.0 - z * z);
      out.emplace_back(r * rho * std::cos(golden * k), r * rho * std::sin(golden * k), r * z);
    }
  }
  return out;
}

// The set the layout enforces for a region of radius r (`enforced`, its radii): the linear
// form's faces where it is a polytope (inner < outer), else the exact region (the nonlinear
// form, a half-space, a radial band's preferred ball).
std::vector<Vector3> enforced_region(const FixtureLayout& layout, const EnforcedRegion& enforced,
                                     double r, int points) {
  const int dim = layout.dim;
  if (layout.linear() && dim >= 2 && enforced.inner < enforced.outer) {
    return polytope_vertices(layout.normals, dim, layout.level(r));
  }
  return exact_region(dim, r, points);
}

Json fixture_description(const FixtureSpec& spec, const FixtureLayout& layout, int points) {
  Json f = {{"name", spec.name},
            {"primitive", spec.primitive},
            {"frame", spec.frame},
            {"constrained", layout.constrained()},
            {"form", to_string(layout.form)}};
  if (!layout.constrained()) return f;
  const bool exact = !(layout.linear() && layout.dim >= 2);
  f["soft"] = layout.soft;
  f["unit"] = to_string(layout.unit);
  f["shape"] = to_string(layout.shape);
  f["dim"] = layout.dim;
  f["hyperplanes"] = layout.linear() ? layout.faces : 0;
  f["fit"] = to_string(layout.fit);
  if (layout.soft && layout.linear()) f["band"] = to_string(layout.band);
  f["exact"] = exact;
  f["preferred"] = number(layout.preferred);
  f["limit"] = number(layout.limit);
  f["enforced"] = {{"inner", number(layout.enforced_limit.inner)},
                   {"outer", number(layout.enforced_limit.outer)}};
  f["tolerance"] = number(layout.tolerance);
  const int dim = layout.dim;
  f["regions"] = {
      {"preferred", vertices(exact_region(dim, layout.preferred, points), dim)},
      {"limit", vertices(exact_region(dim, layout.limit, points), dim)},
      {"enforced_preferred",
       vertices(enforced_region(layout, layout.enforced_preferred, layout.preferred, points), dim)},
      {"enforced_limit",
       vertices(enforced_region(layout, layout.enforced_limit, layout.limit, points), dim)}};
  return f;
}

// The inverse of one block of a linearisation, E = de/d(dp) or de/d(dw) (dim x 3): E^+ =
// V_r S^-1 U' (the least motion giving each error, one column per error component) and the
// unit vectors spanning null(E) (the motions the error does not see). False unless E has
// full row rank (a smallest singular value above 1e-9 of the largest, or of 1).
struct BlockInverse {
  Eigen::Matrix<double, 3, Eigen::Dynamic> pinv;
  Eigen::Matrix<double, 3, Eigen::Dynamic> null;
};

bool invert_block(const ErrorValue& value, int dim, bool rotation, BlockInverse& out) {
  const Eigen::MatrixXd E = value.de_ddx.block(0, rotation ? 3 : 0, dim, 3);
  if (!E.allFinite()) return false;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::VectorXd& sigma = svd.singularValues();
  if (sigma.size() < dim || !(sigma[dim - 1] > 1e-9 * std::max(1.0, sigma[0]))) return false;
  out.pinv = svd.matrixV().leftCols(dim) * sigma.head(dim).cwiseInverse().asDiagonal() *
             svd.matrixU().transpose();
  out.null = svd.matrixV().rightCols(3 - dim);
  return true;
}

// The map that places fixture error space in the base frame at this sample (scene.h), from
// the linearisation e(dx) = e0 + E dx on the block of dx the error's unit moves (dp or dw).
// Null where that block does not have full row rank (the error does not see the motion).
Json fixture_map(const FixtureLayout& layout, const ErrorValue& value, const FrameState& frame) {
  const int dim = layout.dim;
  const bool angle = layout.unit == RegionUnit::angle;
  const Eigen::VectorXd e0 = value.e.head(dim);
  BlockInverse inverse;
  if (!e0.allFinite() || !invert_block(value, dim, angle, inverse)) return nullptr;
  const Vector3 to_zero = -inverse.pinv * e0;
  Json map = Json::array();
  for (int k = 0; k < dim; ++k) map.push_back(point(inverse.pinv.col(k)));
  Json null = Json::array();
  for (int k = 0; k < 3 - dim; ++k) null.push_back(point(inverse.null.col(k)));
  Json m = {{"kind", angle ? "angle" : "length"}, {"map", map}, {"null", null}};
  if (!angle) {
    m["origin"] = point(frame.p_base + to_zero);
  } else {
    // The axis the error is blind to turning about (the constrained direction itself, for a
    // direction error), signed along the frame's z, and the rotation that zeroes the error.
    m["origin"] = point(frame.p_base);
    Vector3 axis = dim < 3 ? Vector3(inverse.null.col(2 - dim)) : frame.axis();
    if (axis.dot(frame.axis()) < 0.0) axis = -axis;
    m["axis"] = point(axis);
    m["rotation"] = point(to_zero);
  }
  return m;
}

// The least motion of the frame's origin that zeroes a two-dimensional length error,
// E^+ (-e) on the dp block, and the unit null direction of that block.
bool zeroing_step(const ErrorValue& value, Vector3& step, Vector3& null) {
  BlockInverse inverse;
  if (!value.e.head(2).allFinite() || !invert_block(value, 2, false, inverse)) return false;
  step = -inverse.pinv * value.e.head(2);
  null = inverse.null.col(0);
  return true;
}

// Where a fixture's error vanishes, traced from the frame's state at a cycle: the curve, the
// line, the shaft line through a port. For a two-dimensional length error the zero set is a
// curve through the frame's target, tangent to the null direction of the error's dp block;
// it is followed both ways in steps of `step` (m), each projected back onto the set by two
// Newton steps on the primitive's own error at the moved origin (orientation as at the
// cycle), until it has run straight for `straight` (a line, or a curve past its end, goes on
// so), for `reach` in all, or no longer advances. Empty for other errors.
std::vector<Vector3> trace_zero_set(FixtureErrors& errors, int index, FrameState state, double step,
                                    double straight, double reach) {
  const FixtureLayout& layout = errors.layout(index);
  std::vector<Vector3> out;
  if (layout.unit != RegionUnit::length || layout.dim != 2) return out;
  ErrorValue value;
  Vector3 move, null;
  // The start: the target, projected.
  for (int k = 0; k < 3; ++k) {
    if (!errors.linearise_at(index, state, value) || !zeroing_step(value, move, null)) {
      return out;
    }
    state.p_base += move;
  }
  const Vector3 start = state.p_base;
  const Vector3 start_null = null;
  std::vector<Vector3> side[2];
  for (int way = 0; way < 2; ++way) {
    Vector3 x = start;
    Vector3 d = way == 0 ? start_null : Vector3(-start_null);
    double run_straight = 0.0, length = 0.0;
    while (length < reach && run_straight < straight) {
      state.p_base = x + step * d;
      bool ok = true;
      for (int k = 0; k < 2 && ok; ++k) {
        ok = errors.linearise_at(index, state, value) && zeroing_step(value, move, null);
        if (ok) state.p_base += move;
      }
      const double advanced = (state.p_base - x).norm();
      if (!ok || !(advanced > 0.2 * step)) break;
      if (null.dot(d) < 0.0) null = -null;
      run_straight = null.dot(d) > 1.0 - 1e-12 ? run_straight + advanced : 0.0;
      length += advanced;
      x = state.p_base;
      d = null;
      side[way].push_back(x);
    }
  }
  out.assign(side[1].rbegin(), side[1].rend());
  out.push_back(start);
  out.insert(out.end(), side[0].begin(), side[0].end());
  return out;
}

// The visual geometry of the robot's links, when the robot is the urdf plugin's (read from
// the same file): boxes, cylinders (along z) and spheres with their origin in the link frame
// ([x, y, z, qx, qy, qz, qw]) and colour; meshes are listed (file, scale) but not drawn.
Json urdf_visuals(const Assembly& a, const Robot& robot) {
  Json out = Json::array();
  if (a.robot.plugin != "urdf" || !a.robot.params.contains("file") ||
      !a.robot.params["file"].is_string()) {
    return out;
  }
  fs::path file = a.robot.params["file"].get<std::string>();
  if (file.is_relative()) file = a.base_dir / file;
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(file.string());
  if (!model) return out;
  for (std::size_t l = 0; l < robot.link_names().size(); ++l) {
    const urdf::LinkConstSharedPtr link = model->getLink(robot.link_names()[l]);
    if (!link) continue;
    for (const urdf::VisualSharedPtr& visual : link->visual_array) {
      if (!visual || !visual->geometry) continue;
      const urdf::Pose& o = visual->origin;
      Json v = {{"link", l},
                {"origin",
                 {compact(o.position.x), compact(o.position.y), compact(o.position.z),
                  compact(o.rotation.x), compact(o.rotation.y), compact(o.rotation.z),
                  compact(o.rotation.w)}}};
      const urdf::Geometry& g = *visual->geometry;
      switch (g.type) {
        case urdf::Geometry::BOX: {
          const auto& box = static_cast<const urdf::Box&>(g);
          v["type"] = "box";
          v["size"] = {box.dim.x, box.dim.y, box.dim.z};
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& c = static_cast<const urdf::Cylinder&>(g);
          v["type"] = "cylinder";
          v["size"] = {c.radius, c.length};
          break;
        }
        case urdf::Geometry::SPHERE:
          v["type"] = "sphere";
          v["size"] = {static_cast<const urdf::Sphere&>(g).radius};
          break;
        case urdf::Geometry::MESH: {
          const auto& m = static_cast<const urdf::Mesh&>(g);
          v["type"] = "mesh";
          v["file"] = m.filename;
          v["size"] = {m.scale.x, m.scale.y, m.scale.z};
          break;
        }
      }
      if (visual->material) {
        const urdf::Color& c = visual->material->color;
        v["color"] = {c.r, c.g, c.b, c.a};
      }
      out.push_back(std::move(v));
    }
  }
  return out;
}

// A recorded run's trace: the column names and every row's numbers (status kept as text).
struct Trace {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::vector<std::string> status;
  int status_column = -1;

  int column(const std::string& name) const {
    const auto it = std::find(columns.begin(), columns.end(), name);
    return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
  }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream in(line);
  std::string cell;
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

Trace read_trace(const fs::path& file) {
  std::ifstream in(file);
  if (!in)
    throw InputError("", "cannot read the run's trace (vfkit run --out DIR)")
        .in_file(file.string());
  Trace t;
  std::string line;
  if (!std::getline(in, line)) throw InputError("", "empty trace").in_file(file.string());
  t.columns = split(line);
  t.status_column = t.column("status");
  if (t.column("time") != 0 || t.status_column < 0) {
    throw InputError("", "not a vfkit run trace (no time and status columns)")
        .in_file(file.string());
  }
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    const std::vector<std::string> cells = split(line);
    if (cells.size() != t.columns.size()) {
      throw InputError("line " + std::to_string(number),
                       "expected " + std::to_string(t.columns.size()) + " values, got " +
                           std::to_string(cells.size()))
          .in_file(file.string());
    }
    std::vector<double> row(cells.size(), 0.0);
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (static_cast<int>(c) == t.status_column) continue;
      char* end = nullptr;
      row[c] = std::strtod(cells[c].c_str(), &end);
      if (end == cells[c].c_str()) {
        throw InputError("line " + std::to_string(number),
                         "column " + t.columns[c] + ": not a number: \"" + cells[c] + "\"")
            .in_file(file.string());
      }
    }
    t.status.push_back(cells[static_cast<std::size_t>(t.status_column)]);
    t.rows.push_back(std::move(row));
  }
  if (t.rows.empty()) throw InputError("", "the trace has no cycles").in_file(file.string());
  return t;
}

// `count` indices spread evenly over [0, n), first and last included.
std::vector<std::size_t> spread(std::size_t n, int count) {
  std::vector<std::size_t> out;
  const std::size_t k = std::min<std::size_t>(n, static_cast<std::size_t>(std::max(count, 1)));
  for (std::size_t i = 0; i < k; ++i) {
    out.push_back(k == 1 ? 0 : (i * (n - 1) + (k - 1) / 2) / (k - 1));
  }
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace

std::vector<Vector3> polytope_vertices(const Eigen::Matrix<double, Eigen::Dynamic, 3>& normals,
                                       int dim, double level) {
  std::vector<Vector3> out;
  const int n = static_cast<int>(normals.rows());
  if (dim == 1) {
    out.emplace_back(level, 0.0, 0.0);
    return out;
  }
  const double slack = 1e-9 * std::max(std::abs(level), 1e-300);
  auto inside = [&](const Vector3& v) {
    return ((normals.leftCols(dim) * v.head(dim)).array() <= level + slack).all();
  };
  if (dim == 2) {
    // Vertices between faces adjacent in angle, in counter-clockwise order.
    std::vector<std::pair<double, int>> order;
    for (int k = 0; k < n; ++k) order.emplace_back(std::atan2(normals(k, 1), normals(k, 0)), k);
    std::sort(order.begin(), order.end());
    for (std::size_t k = 0; k < order.size(); ++k) {
      const int a = order[k].second, b = order[(k + 1) % order.size()].second;
      Eigen::Matrix2d M;
      M << normals(a, 0), normals(a, 1), normals(b, 0), normals(b, 1);
      if (std::abs(M.determinant()) < 1e-12) continue;
      const Eigen::Vector2d v = M.inverse() * Eigen::Vector2d(level, level);
      const Vector3 v3(v.x(), v.y(), 0.0);
      if (!inside(v3)) return {};  // adjacent faces that do not meet: unbounded
      out.push_back(v3);
    }
    return out;
  }
  // dim 3: every feasible intersection of three faces.
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      for (int c = b + 1; c < n; ++c) {
        Matrix3 M;
        M << normals.row(a), normals.row(b), normals.row(c);
        if (std::abs(M.determinant()) < 1e-10) continue;
        const Vector3 v = M.partialPivLu().solve(Vector3::Constant(level));
        if (!inside(v)) continue;
        const bool seen = std::any_of(out.begin(), out.end(), [&](const Vector3& w) {
          return (w - v).norm() <= 1e-9 * std::max(std::abs(level), 1e-300);
        });
        if (!seen) out.push_back(v);
      }
    }
  }
  return out;
}

struct SceneSampler::Impl {
  const Assembly& assembly;
  const PluginRegistry& registry;
  FixtureErrors errors;
  std::vector<int> frame_of;  // each fixture's task frame (assembly order)
  std::vector<double> e;
  Json visuals;  // urdf_visuals(): with any, samples carry each link's rotation

  Impl(const Assembly& a, const PluginRegistry& r) : assembly(a), registry(r), errors(a, r) {
    for (const FixtureSpec& spec : a.fixtures) {
      int frame = 0;
      for (std::size_t k = 0; k < a.frames.size(); ++k) {
        if (a.frames[k].name == spec.frame) frame = static_cast<int>(k);
      }
      frame_of.push_back(frame);
    }
    e.resize(a.fixtures.size());
    visuals = urdf_visuals(a, errors.robot());
  }
};

SceneSampler::SceneSampler(const Assembly& assembly, const PluginRegistry& registry)
    : impl_(std::make_unique<Impl>(assembly, registry)) {}

SceneSampler::~SceneSampler() = default;

Json SceneSampler::header(int circle_points) const {
  const Assembly& assembly = impl_->assembly;
  const Robot& robot = impl_->errors.robot();
  Json scene = {{"format", "vfkit-view-1"},
                {"name", assembly.name},
                {"description", assembly.description},
                {"file", assembly.file.string()}};
  Json parents = Json::array();
  for (std::size_t l = 0; l < robot.link_names().size(); ++l) {
    parents.push_back(robot.link_parent(static_cast<int>(l)));
  }
  scene["robot"] = {{"plugin", assembly.robot.plugin}, {"dof", robot.dof()},
                    {"links", robot.link_names()},     {"parents", parents},
                    {"joints", robot.joint_names()},   {"visuals", impl_->visuals}};
  Json frames = Json::array();
  for (const FrameSpec& f : assembly.frames) frames.push_back({{"name", f.name}, {"link", f.link}});
  scene["frames"] = frames;
  Json fixtures = Json::array();
  for (std::size_t i = 0; i < assembly.fixtures.size(); ++i) {
    fixtures.push_back(fixture_description(
        assembly.fixtures[i], impl_->errors.layout(static_cast<int>(i)), circle_points));
  }
  scene["fixtures"] = fixtures;
  return scene;
}

const std::vector<std::string>& SceneSampler::joint_names() const noexcept {
  return impl_->errors.robot().joint_names();
}

VectorX SceneSampler::initial_configuration() const {
  return vfkit::initial_configuration(impl_->errors.robot(), impl_->assembly.robot.q0);
}

Json SceneSampler::sample(const VectorX& q, const std::vector<double>& slacks) {
  Impl& s = *impl_;
  const Assembly& assembly = s.assembly;
  const Robot& robot = s.errors.robot();
  Json sample = Json::object();
  Json qs = Json::array();
  for (int j = 0; j < q.size(); ++j) qs.push_back(compact(q[j]));
  sample["q"] = qs;
  if (q.size() != robot.dof() || !s.errors.evaluate(q, s.e)) {
    sample["links"] = nullptr;
    return sample;
  }
  Json links = Json::array();
  for (std::size_t l = 0; l < robot.link_names().size(); ++l) {
    links.push_back(point(robot.link_pose(static_cast<int>(l)).translation()));
  }
  sample["links"] = links;
  if (!s.visuals.empty()) {
    Json rotations = Json::array();
    for (std::size_t l = 0; l < robot.link_names().size(); ++l) {
      const Eigen::Quaterniond r(robot.link_pose(static_cast<int>(l)).linear());
      rotations.push_back({compact(r.x()), compact(r.y()), compact(r.z()), compact(r.w())});
    }
    sample["rotations"] = rotations;
  }
  Json frame_states = Json::array();
  for (std::size_t k = 0; k < assembly.frames.size(); ++k) {
    const FrameState& state = s.errors.frame_state(static_cast<int>(k));
    Json pose = point(state.p_base);
    for (int c = 0; c < 9; ++c) pose.push_back(compact(state.R_base.data()[c]));
    frame_states.push_back(std::move(pose));
  }
  sample["frames"] = frame_states;
  Json maps = Json::array();
  for (std::size_t i = 0; i < assembly.fixtures.size(); ++i) {
    const int index = static_cast<int>(i);
    if (!s.errors.constrained(index) || !std::isfinite(s.e[i])) {
      maps.push_back(nullptr);
      continue;
    }
    Json m = fixture_map(s.errors.layout(index), s.errors.linearisation(index),
                         s.errors.frame_state(s.frame_of[i]));
    if (m.is_object()) {
      m["error"] = number(s.e[i]);
      if (i < slacks.size() && std::isfinite(slacks[i])) m["slack"] = number(slacks[i]);
    }
    maps.push_back(std::move(m));
  }
  sample["fixtures"] = maps;
  return sample;
}

Json SceneSampler::geometry(const VectorX& q) {
  Impl& s = *impl_;
  // Primitives of its own: tracing moves a primitive's warm-started state (follow_curve's
  // closest point) far from where the samples' cycles leave it.
  FixtureErrors errors(s.assembly, s.registry);
  const Robot& robot = errors.robot();
  Json out = Json::array();
  if (!errors.evaluate(q, s.e)) {
    for (std::size_t i = 0; i < s.assembly.fixtures.size(); ++i) out.push_back(nullptr);
    return out;
  }
  // The robot's extent at q sets the scale of the trace.
  Eigen::AlignedBox3d box;
  for (std::size_t l = 0; l < robot.link_names().size(); ++l) {
    box.extend(robot.link_pose(static_cast<int>(l)).translation());
  }
  const double extent = std::max(box.diagonal().norm(), 1e-3);
  std::vector<FrameState> frames;
  for (std::size_t k = 0; k < s.assembly.frames.size(); ++k) {
    frames.push_back(errors.frame_state(static_cast<int>(k)));
  }
  for (std::size_t i = 0; i < s.assembly.fixtures.size(); ++i) {
    const int index = static_cast<int>(i);
    if (!errors.constrained(index)) {
      out.push_back(nullptr);
      continue;
    }
    // Straight for ten limits (or a twentieth of the robot), in steps of a fortieth of that.
    const double straight = std::max(10.0 * errors.layout(index).limit, 0.05 * extent);
    const std::vector<Vector3> points =
        trace_zero_set(errors, index, frames[static_cast<std::size_t>(s.frame_of[i])],
                       straight / 40.0, straight, 2.0 * extent);
    Json line = Json::array();
    for (const Vector3& p : points) line.push_back(point(p));
    out.push_back(points.size() >= 2 ? line : Json(nullptr));
  }
  return out;
}

Json SceneSampler::scene_at_q0(int circle_points) {
  const VectorX q0 = initial_configuration();
  Json scene = header(circle_points);
  scene["geometry"] = geometry(q0);
  Json sample = this->sample(q0, {});
  sample["cycle"] = 0;
  sample["t"] = 0.0;
  sample["status"] = "q0";
  scene["samples"] = Json::array({std::move(sample)});
  return scene;
}

Json build_scene(const Assembly& assembly, const PluginRegistry& registry,
                 const std::optional<fs::path>& run_dir, const SceneOptions& options) {
  SceneSampler sampler(assembly, registry);
  Json scene = sampler.scene_at_q0(options.circle_points);
  if (!run_dir) return scene;
  const std::vector<std::string>& joints = sampler.joint_names();

  const fs::path trace_file = *run_dir / "trace.csv";
  const Trace trace = read_trace(trace_file);
  std::vector<int> q_columns;
  for (const std::string& joint : joints) {
    const int c = trace.column("q_" + joint);
    if (c < 0) {
      throw InputError("", "no column q_" + joint + ": the run is of another robot than " +
                               assembly.file.string())
          .in_file(trace_file.string());
    }
    q_columns.push_back(c);
  }
  std::vector<int> slack_columns;
  for (const FixtureSpec& f : assembly.fixtures)
    slack_columns.push_back(trace.column(f.name + "_slack"));
  const fs::path summary = *run_dir / "summary.json";
  if (fs::exists(summary)) scene["run"] = read_json_file(summary);

  VectorX q(static_cast<int>(joints.size()));
  std::vector<double> slacks(assembly.fixtures.size());
  Json samples = Json::array();
  for (const std::size_t cycle : spread(trace.rows.size(), options.max_samples)) {
    const std::vector<double>& row = trace.rows[cycle];
    for (std::size_t j = 0; j < q_columns.size(); ++j) {
      q[static_cast<int>(j)] = row[static_cast<std::size_t>(q_columns[j])];
    }
    for (std::size_t i = 0; i < slacks.size(); ++i) {
      slacks[i] = slack_columns[i] >= 0 ? row[static_cast<std::size_t>(slack_columns[i])]
                                        : std::numeric_limits<double>::quiet_NaN();
    }
    Json sample = sampler.sample(q, slacks);
    sample["cycle"] = cycle;
    sample["t"] = number(row[0]);
    sample["status"] = trace.status[cycle];
    samples.push_back(std::move(sample));
  }
  scene["samples"] = samples;

  Json t = Json::array(), status = Json::array(), paths = Json::array();
  const std::vector<std::size_t> points = spread(trace.rows.size(), options.max_trajectory);
  for (const std::size_t r : points) {
    t.push_back(number(trace.rows[r][0]));
    status.push_back(trace.status[r]);
  }
  for (const FrameSpec& f : assembly.frames) {
    const int x = trace.column(f.name + "_x");
    Json path = Json::array();
    if (x >= 0) {
      for (const std::size_t r : points) {
        const std::vector<double>& row = trace.rows[r];
        const std::size_t c = static_cast<std::size_t>(x);
        path.push_back(point(Vector3(row[c], row[c + 1], row[c + 2])));
      }
    }
    paths.push_back(std::move(path));
  }
  scene["trajectory"] = {{"t", t}, {"status", status}, {"frames", paths}};
  return scene;
}

}  // namespace vfkit::view
