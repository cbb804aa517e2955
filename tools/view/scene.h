#pragma once
/// @file scene.h
/// The scene `vfkit view` draws, as one JSON document: the robot, its task frames and every
/// fixture of an assembly, at q0 or along a recorded run (`vfkit run --out DIR`).
///
/// What is drawn is what the solver sees. Each constrained fixture's regions are given in its
/// error space (the preferred and limit regions, and the set the solver enforces: the actual
/// polygon or polyhedron of the linear form), and each sample of the run carries the affine map
/// that places that error space in the base frame at that cycle: the fixture's linearisation
/// e(dx) = e0 + E dx, inverted on the frame's motion (dp for a length, dw for an angle). A
/// point e of error space is drawn at origin + map e, extruded along `null` (the directions
/// the error does not see: the shaft through a port, the tangent of a curve, a plane's
/// surface). Primitives need nothing beyond their error() for this, so a user's plugin is
/// drawn like the shipped ones.
///
/// Format (all lengths in m, base frame, `format` = "vfkit-view-1"):
///  - robot: {plugin, dof, links: [names], parents: [parent link id, -1 for the base],
///    joints: [names], visuals: [{link, type: box | cylinder | sphere | mesh, size, origin
///    [x, y, z, qx, qy, qz, qw] in the link, color?, file (mesh)}]}: the URDF's visual
///    geometry for the urdf plugin, else empty
///  - frames: [{name, link}]
///  - fixtures: [{name, primitive, frame, constrained, form, soft, unit, shape, dim,
///    hyperplanes, fit, preferred, limit, enforced: {inner, outer}, tolerance,
///    regions: {preferred, limit, enforced_preferred, enforced_limit}}] where each region is
///    a list of error-space vertices (dim numbers each): a polygon in order (dim 2), the
///    vertices of a polyhedron (dim 3, the page takes their hull), one level (dim 1). Exact
///    regions (a circle, a ball) are sampled; `exact` says which.
///  - geometry: [null | [[x, y, z]]] per fixture: where its error vanishes near q0 (the
///    curve, the line, the shaft line through a port), traced on the primitive's error
///  - samples: [{cycle, t, status, q, links: [[x, y, z]] (link origins; null where the
///    kinematics fail), rotations: [[qx, qy, qz, qw]] (with visuals), frames: [[p (3), R
///    (9, column-major)]], fixtures: [null | {error, slack, kind: "length" | "angle", origin,
///    map: [column per error dimension], null: [vectors], axis (angle only)}]}]
///  - trajectory: {t, status, frames: [[[x, y, z]] per frame]} (every cycle, decimated to at
///    most max_trajectory points), present with a run
///  - run: the run's summary.json, present with a run.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vfkit/assembly.h"
#include "vfkit/plugin_registry.h"
#include "vfkit/sdk/params.h"

namespace vfkit::view {

struct SceneOptions {
  int max_samples = 400;      ///< cycles with a robot pose and fixture maps
  int max_trajectory = 5000;  ///< points of each frame's trajectory
  int circle_points = 64;     ///< points of a sampled circle
};

/// The parts of a scene, for a scene built at once (build_scene) or sample by sample (the live
/// feed of `vfkit serve --view`). Owns its own robot, frames and primitives (FixtureErrors):
/// it never touches a controller.
class SceneSampler {
 public:
  /// Throws InputError or PluginError as FixtureErrors does.
  SceneSampler(const Assembly& assembly, const PluginRegistry& registry);
  ~SceneSampler();
  SceneSampler(const SceneSampler&) = delete;
  SceneSampler& operator=(const SceneSampler&) = delete;

  /// Everything but the samples: format, name, robot, frames, fixtures with their regions.
  Json header(int circle_points = SceneOptions{}.circle_points) const;
  /// One sample at joint configuration q: {q, links, frames, fixtures} (without cycle, t and
  /// status); `slacks` (per fixture, NaN or missing: unknown) is reported beside the errors.
  /// links is null if the kinematics fail at q.
  Json sample(const VectorX& q, const std::vector<double>& slacks);
  /// Where each fixture's error vanishes near the robot at q, as a polyline (base frame, m):
  /// the curve, the line, the shaft line through a port, traced on the primitive's own error
  /// (scene.cpp, trace_zero_set); null for a fixture without a two-dimensional length error.
  Json geometry(const VectorX& q);
  /// The scene of the robot at q0: the header, the geometry and one sample (cycle 0, status
  /// "q0"), what build_scene gives without a run and the first picture of a live view.
  Json scene_at_q0(int circle_points = SceneOptions{}.circle_points);
  /// The robot's joints, in the order of q.
  const std::vector<std::string>& joint_names() const noexcept;
  /// q0 as the controller starts from it.
  VectorX initial_configuration() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Builds the scene of `assembly` (q0 only) or of the run in `run_dir` (its trace.csv and
/// summary.json, written by `vfkit run --out`). Throws InputError naming the file for a
/// missing or malformed trace, PluginError for a plugin that does not load.
Json build_scene(const Assembly& assembly, const PluginRegistry& registry,
                 const std::optional<std::filesystem::path>& run_dir,
                 const SceneOptions& options = {});

/// The error-space vertices of the set {e : n_k' e <= level} of a polytope whose rows are the
/// first `dim` columns of `normals` (dim 2: the polygon in counter-clockwise order; dim 3: the
/// vertices of the polyhedron, unordered; dim 1: the level). Empty if unbounded.
std::vector<Vector3> polytope_vertices(const Eigen::Matrix<double, Eigen::Dynamic, 3>& normals,
                                       int dim, double level);

}  // namespace vfkit::view
