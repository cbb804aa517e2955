#pragma once
/// @file assembly.h
/// The fixture assembly: the JSON file that picks the robot, task frames, fixtures (primitive
/// plugins with weights and constraint forms), solver, user-input mapping and loop period.
/// docs/fixture-format.md documents every key. Parsing checks the structure and every value
/// the core owns; plugin parameters are checked when the plugins are created (Controller).

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "vfkit/sdk/params.h"
#include "vfkit/sdk/types.h"

namespace vfkit {

/// A plugin and its parameters, as written in the file.
struct PluginSpec {
  std::string plugin;
  Json params;
  /// The keys of this entry with units, ranges and defaults (docs/fixture-format.md).
  static void describe(ParamSchema<PluginSpec>& s);
};

/// The robot entry: a plugin, its parameters and the initial configuration.
struct RobotSpec {
  std::string plugin;
  Json params;
  std::vector<double> q0;  ///< empty: zeros, clamped into the joint limits
  /// The keys of this entry with units, ranges and defaults (docs/fixture-format.md).
  static void describe(ParamSchema<RobotSpec>& s);
};

/// The kinds of task frame (FrameSpec).
enum class FrameType { link, closest_point };
/// "link" or "closest_point": the word of the file.
const char* to_string(FrameType type) noexcept;

/// A task frame. `link`: fixed on a link at an offset. `closest_point`: on the line (the tool
/// shaft) fixed on a link, the point closest to `target`, recomputed every cycle.
struct FrameSpec {
  std::string name;
  FrameType type = FrameType::link;
  std::string link;
  Vector3 position = Vector3::Zero();  ///< offset of the frame origin in the link frame (m)
  Vector3 rpy = Vector3::Zero();       ///< offset rotation, roll-pitch-yaw about x, y, z (rad)
  Vector3 line_origin =
      Vector3::Zero();  ///< closest_point: a point of the shaft line, link frame (m)
  Vector3 line_direction = Vector3::UnitZ();  ///< closest_point: shaft direction, link frame
  Vector3 target = Vector3::Zero();  ///< closest_point: the point (port) in the base frame (m)
  std::vector<double>
      segment;  ///< closest_point: [min, max] along the line from line_origin (m); empty = infinite
  /// The keys of this entry with units, ranges and defaults (docs/fixture-format.md).
  static void describe(ParamSchema<FrameSpec>& s);
};

/// How a fixture's constraint is posed to the solver.
enum class ConstraintForm {
  none,       ///< objective only (a FixtureLayout of a fixture without a constraint)
  linear,     ///< N hyperplanes (rows of A): a QP
  nonlinear,  ///< one exact constraint c(x) <= 0 (needs a nonlinear solver)
};
/// "none", "linear" or "nonlinear": the word of the file.
const char* to_string(ConstraintForm form) noexcept;

/// Which polytope of the linear form stands for a region (fixture_layout.h).
enum class PolytopeFit { inscribed, circumscribed };
/// "inscribed" or "circumscribed".
const char* to_string(PolytopeFit fit) noexcept;

/// How the linear form pays for a ball's safety band (fixture_layout.h).
enum class BandSlack {
  radial,    ///< one slack on the face normal to this cycle's error: a spring of stiffness K
  per_face,  ///< the paper's: a slack per hyperplane (stiffer where the error crosses several)
};
/// "radial" or "per_face".
const char* to_string(BandSlack band) noexcept;

/// How a fixture's constraint is enforced.
struct ConstraintSpec {
  ConstraintForm form = ConstraintForm::linear;
  int hyperplanes = 16;    ///< linear form: N faces of the polygon / polyhedron
  double preferred = 0.0;  ///< radius of the preferred region (no resistance), region units
  /// Radius of the forbidden boundary, >= preferred; absent: preferred (a hard constraint).
  std::optional<double> limit;
  /// w_s, the paper's raw parameter: slack cost w_s^2 s^2. Its stiffness depends on the
  /// period and the user's admittance (stiffness = w_s^2 / (a k T), docs/fixture-format.md).
  /// A band (limit > preferred) needs it or `stiffness`, not both.
  double slack_weight = 0.0;
  /// The band's stiffness K (N/m for a length, N m/rad for an angle): the fixture opposes
  /// K x penetration to the user, whatever the period; the controller derives w_s from it.
  double stiffness = 0.0;
  /// Linear form: the polytope inside the region or around it (the paper's Figure 3).
  /// fixture_layout.h says what each enforces.
  PolytopeFit polytope = PolytopeFit::inscribed;
  /// Linear form, a ball's band: one radial slack (the stiffness law) or the paper's slack per
  /// face.
  BandSlack band = BandSlack::radial;
  /// How far the true error at q + dq may pass the limit (region units); 0: the default of the
  /// primitive's unit (1e-6 m, 1e-4 rad).
  double tolerance = 0.0;
  /// The forbidden boundary: `limit`, or `preferred` when the file gives none.
  double outer() const noexcept { return limit.value_or(preferred); }
  /// True if the fixture has a band (limit > preferred) paid for with slack.
  bool soft() const noexcept { return outer() > preferred; }
  /// The keys of this entry with units, ranges and defaults (docs/fixture-format.md).
  static void describe(ParamSchema<ConstraintSpec>& s);
};

/// One fixture: a primitive on a task frame.
struct FixtureSpec {
  std::string name;
  std::string primitive;
  std::string frame;
  double weight = 1.0;  ///< w_i, scales the objective rows
  Json params;
  std::optional<ConstraintSpec> constraint;  ///< absent: objective only
  /// The keys of this entry with units, ranges and defaults (docs/fixture-format.md).
  static void describe(ParamSchema<FixtureSpec>& s);
};

/// Step 1 of the paper: the desired increment of the input frame is
/// dx_d = [force_gain F; torque_gain T] * period, with F, T the user's wrench in that frame.
struct InputSpec {
  std::string frame;              ///< the task frame the user holds (handle); "" = base frame
  double force_gain = 0.01;       ///< (m/s)/N
  double torque_gain = 0.1;       ///< (rad/s)/(N m)
  double max_translation = 1e-3;  ///< bound on |dp_d| per cycle (m)
  double max_rotation = 1e-2;     ///< bound on |dw_d| per cycle (rad)
  /// The keys of this entry with units, ranges and defaults (docs/fixture-format.md).
  static void describe(ParamSchema<InputSpec>& s);
};

/// Bounds on dq.
struct BoundsSpec {
  bool joint_limits = true;            ///< keep q + dq within the robot's limits
  std::vector<double> max_joint_step;  ///< per joint, or one value for all (rad or m per cycle)
  /// The keys of this entry with units, ranges and defaults (docs/fixture-format.md).
  static void describe(ParamSchema<BoundsSpec>& s);
};

/// A parsed fixture assembly.
struct Assembly {
  std::string name;
  std::string description;
  RobotSpec robot;
  std::vector<FrameSpec> frames;
  std::vector<FixtureSpec> fixtures;
  PluginSpec solver;
  InputSpec input;
  BoundsSpec bounds;
  double period = 1e-3;          ///< control period (s)
  double regularization = 1e-8;  ///< damping lambda c ||dq||^2, c = max(1, largest H_jj)
  /// Top-level entries of the file owned by libraries built on the core, by key
  /// (register_assembly_section), kept unread: their library checks them.
  std::map<std::string, Json> sections;

  std::filesystem::path file;      ///< where it was read from (empty for an in-memory document)
  std::filesystem::path base_dir;  ///< relative paths resolve against this folder
  /// The keys of this entry with units, ranges and defaults (docs/fixture-format.md).
  static void describe(ParamSchema<Assembly>& s);
};

/// Lets assembly files carry the top-level entry `key`, owned by a library built on the core:
/// the parser keeps its value in Assembly::sections instead of refusing an unknown key. A
/// library registers its keys when it is loaded (a static initialiser), so that every program
/// linking it reads its files. Keys of the core itself are not affected. Thread-safe.
void register_assembly_section(const std::string& key);

/// Reads and checks an assembly file. Throws InputError whose what() names the file and the
/// JSON path (`port.json: fixtures[1].constraint.limit: ...`).
Assembly load_assembly(const std::filesystem::path& file);

/// Checks an assembly document already in memory. `label` names it in messages (a file name);
/// relative paths resolve against `base_dir`.
Assembly parse_assembly(const Json& document, const std::filesystem::path& base_dir,
                        const std::string& label);

/// Reads a JSON file. Throws InputError naming the file for a missing file, a directory, an
/// empty file, invalid UTF-8 or a syntax error (with line and column).
Json read_json_file(const std::filesystem::path& file);

}  // namespace vfkit
