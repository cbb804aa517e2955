#include "vfkit/assembly.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>

#include "assembly_check.h"

namespace vfkit {

namespace fs = std::filesystem;

void PluginSpec::describe(ParamSchema<PluginSpec>& s) {
  s.add("plugin", &PluginSpec::plugin,
        {.description = "plugin name, as `vfkit plugins` lists it", .required = true});
  s.add("params", &PluginSpec::params,
        {.description = "the plugin's parameters (an object; `vfkit plugins` lists them)"});
}

void RobotSpec::describe(ParamSchema<RobotSpec>& s) {
  s.add("plugin", &RobotSpec::plugin, {.description = "robot plugin name", .required = true});
  s.add("params", &RobotSpec::params, {.description = "the robot plugin's parameters"});
  s.add("q0", &RobotSpec::q0,
        {.unit = "rad or m",
         .description = "initial joint configuration (default: zeros clamped into the limits)",
         .max_items = 1000});
}

void FrameSpec::describe(ParamSchema<FrameSpec>& s) {
  s.add("name", &FrameSpec::name, {.description = "frame name, unique", .required = true});
  s.choice("type", &FrameSpec::type,
           {{"link", FrameType::link}, {"closest_point", FrameType::closest_point}},
           {.description = "link: fixed on a link; closest_point: the point of a line fixed on "
                           "a link (the tool shaft) closest to a target point (the port)"});
  s.add("link", &FrameSpec::link,
        {.description = "robot link the frame is attached to", .required = true});
  s.add("position", &FrameSpec::position,
        {.unit = "m", .description = "frame origin in the link frame (type link)"});
  s.add("rpy", &FrameSpec::rpy,
        {.unit = "rad",
         .description = "frame orientation in the link frame, roll-pitch-yaw "
                        "(fixed axes x, then y, then z)"});
  s.add("line_origin", &FrameSpec::line_origin,
        {.unit = "m", .description = "closest_point: a point of the line, link frame"});
  s.add("line_direction", &FrameSpec::line_direction,
        {.unit = "1",
         .description = "closest_point: direction of the line (the frame's z axis), "
                        "link frame",
         .nonzero = true});
  s.add("target", &FrameSpec::target,
        {.unit = "m", .description = "closest_point: the point to be closest to, base frame"});
  s.add("segment", &FrameSpec::segment,
        {.unit = "m",
         .description = "closest_point: [min, max] distance along the line from line_origin "
                        "(empty: the whole line)",
         .max_items = 2});
}

const char* to_string(FrameType type) noexcept {
  return type == FrameType::link ? "link" : "closest_point";
}

const char* to_string(ConstraintForm form) noexcept {
  switch (form) {
    case ConstraintForm::none:
      return "none";
    case ConstraintForm::linear:
      return "linear";
    case ConstraintForm::nonlinear:
      return "nonlinear";
  }
  return "unknown";
}

const char* to_string(PolytopeFit fit) noexcept {
  return fit == PolytopeFit::inscribed ? "inscribed" : "circumscribed";
}

const char* to_string(BandSlack band) noexcept {
  return band == BandSlack::radial ? "radial" : "per_face";
}

void ConstraintSpec::describe(ParamSchema<ConstraintSpec>& s) {
  s.choice("form", &ConstraintSpec::form,
           {{"linear", ConstraintForm::linear}, {"nonlinear", ConstraintForm::nonlinear}},
           {.description = "linear: N hyperplanes (a QP); nonlinear: the exact constraint "
                           "(needs a nonlinear solver)",
            .required = true});
  s.add("hyperplanes", &ConstraintSpec::hyperplanes,
        {.description = "linear form: number of faces N of the polygon or polyhedron "
                        "(ignored for a half-space)",
         .min = 3,
         .max = 256});
  s.add("preferred", &ConstraintSpec::preferred,
        {.unit = "m or rad",
         .description = "radius of the preferred region: no resistance inside (a half-space "
                        "allows negative values: a margin on the free side)"});
  s.add("limit", &ConstraintSpec::limit,
        {.unit = "m or rad",
         .description = "radius of the forbidden boundary, >= preferred; between the two lies "
                        "the safety region (default: preferred, a strictly hard constraint)"});
  s.add("slack_weight", &ConstraintSpec::slack_weight,
        {.unit = "1/(region unit)",
         .description = "w_s, the paper's raw weight of the safety region: cost w_s^2 s^2 "
                        "(paper: 1e-3 soft, 1e+3 hard); its stiffness is w_s^2 / (a k T), "
                        "so it depends on the period. A band needs it or stiffness",
         .min = 0.0,
         .max = kMaxSlackWeight});
  s.add("stiffness", &ConstraintSpec::stiffness,
        {.unit = "N/m or N m/rad",
         .description = "stiffness K of the safety region: the fixture opposes K x penetration "
                        "to the user at any period and in either form (instead of slack_weight)",
         .min = 0.0,
         .max = kMaxStiffness});
  s.choice("polytope", &ConstraintSpec::polytope,
           {{"inscribed", PolytopeFit::inscribed}, {"circumscribed", PolytopeFit::circumscribed}},
           {.description = "linear form: inscribed, the N hyperplanes lie inside the region "
                           "(never past limit); circumscribed, they touch it from outside (the "
                           "paper's Figure 3: corners past limit by 1/cos(pi/N) for a polygon)"});
  s.choice("band", &ConstraintSpec::band,
           {{"radial", BandSlack::radial}, {"per_face", BandSlack::per_face}},
           {.description = "linear form, a ball's band: radial, one slack on the face normal to "
                           "the error (penetration = push / stiffness); per_face, the paper's "
                           "slack per hyperplane (stiffer where several faces are crossed)"});
  s.add("tolerance", &ConstraintSpec::tolerance,
        {.unit = "m or rad",
         .description = "how far the true error at q + dq may pass limit before the controller "
                        "corrects or holds (default: 1e-6 m, 1e-4 rad)",
         .min = 0.0,
         .max = 1.0});
}

void FixtureSpec::describe(ParamSchema<FixtureSpec>& s) {
  s.add("name", &FixtureSpec::name, {.description = "fixture name, unique (default: fixture<i>)"});
  s.add("primitive", &FixtureSpec::primitive,
        {.description = "primitive plugin name", .required = true});
  s.add("frame", &FixtureSpec::frame, {.description = "task frame name", .required = true});
  s.add("weight", &FixtureSpec::weight,
        {.unit = "1",
         .description = "w_i: weight of the objective rows (0: constraint only)",
         .min = 0.0,
         .max = kMaxFixtureWeight});
  s.add("params", &FixtureSpec::params, {.description = "the primitive's parameters"});
  s.object("constraint", &FixtureSpec::constraint,
           {.description = "how the constraint is enforced (absent: objective only)"});
}

void InputSpec::describe(ParamSchema<InputSpec>& s) {
  s.add("frame", &InputSpec::frame,
        {.description = "task frame the user's wrench is measured in (the handle); empty: base"});
  s.add("force_gain", &InputSpec::force_gain,
        {.unit = "(m/s)/N", .description = "k for forces: desired speed per newton", .min = 0.0});
  s.add("torque_gain", &InputSpec::torque_gain,
        {.unit = "(rad/s)/(N m)", .description = "k for torques", .min = 0.0});
  s.add("max_translation", &InputSpec::max_translation,
        {.unit = "m",
         .description = "bound on the desired translation per cycle",
         .min = 0.0,
         .min_exclusive = true});
  s.add("max_rotation", &InputSpec::max_rotation,
        {.unit = "rad",
         .description = "bound on the desired rotation per cycle",
         .min = 0.0,
         .min_exclusive = true});
}

void BoundsSpec::describe(ParamSchema<BoundsSpec>& s) {
  s.add("joint_limits", &BoundsSpec::joint_limits,
        {.description = "keep q + dq within the robot's joint limits"});
  s.add("max_joint_step", &BoundsSpec::max_joint_step,
        {.unit = "rad or m",
         .description = "bound on |dq| per cycle: one value for every joint, or one per joint "
                        "(default: sqrt(2 r), r the smallest limit of a constrained region, "
                        "within [0.01, 0.2])",
         .min = 0.0,
         .min_exclusive = true,
         .max_items = 1000});
}

void Assembly::describe(ParamSchema<Assembly>& s) {
  s.add("name", &Assembly::name, {.description = "a short name for reports"});
  s.add("description", &Assembly::description, {.description = "free text"});
  s.object("robot", &Assembly::robot, {.description = "robot plugin", .required = true});
  s.list("frames", &Assembly::frames,
         {.description = "task frames", .required = true, .min_items = 1, .max_items = 64});
  s.list("fixtures", &Assembly::fixtures,
         {.description = "fixtures: primitives on frames",
          .required = true,
          .min_items = 1,
          .max_items = 256});
  s.object("solver", &Assembly::solver, {.description = "solver plugin", .required = true});
  s.object("input", &Assembly::input, {.description = "user input mapping (Step 1)"});
  s.object("bounds", &Assembly::bounds, {.description = "bounds on dq"});
  s.add("period", &Assembly::period,
        {.unit = "s",
         .description = "control period",
         .min = 0.0,
         .max = 10.0,
         .min_exclusive = true});
  s.add("regularization", &Assembly::regularization,
        {.unit = "1",
         .description = "damping lambda: adds lambda c ||dq||^2 so the problem is strictly "
                        "convex for redundant robots; c is the objective's largest diagonal "
                        "entry (at least 1), so lambda is relative to the fixture weights",
         .min = 0.0});
}

namespace {

constexpr std::size_t kMaxFileBytes = 64u << 20;
constexpr int kMaxDepth = 64;

struct TooDeep {};
struct DuplicateKey {
  std::string path;
};

// Follows the parser's events to know the JSON path of each key, and refuses a key that
// appears twice in one object: nlohmann keeps the last silently, so `"limit": 0.002, ...,
// "limit": 2` would pass validation with a boundary a thousand times wider than the first.
class DocumentShape {
 public:
  void on(Json::parse_event_t event, const Json& parsed) {
    using E = Json::parse_event_t;
    switch (event) {
      case E::object_start:
      case E::array_start:
        element_begins();
        levels_.push_back(Level{event == E::array_start, -1, {}, {}});
        break;
      case E::object_end:
      case E::array_end:
        levels_.pop_back();
        break;
      case E::key: {
        Level& top = levels_.back();
        top.key = parsed.get<std::string>();
        if (!top.keys.insert(top.key).second) throw DuplicateKey{path()};
        break;
      }
      case E::value:
        element_begins();
        break;
    }
  }

 private:
  struct Level {
    bool array = false;
    long index = -1;  // arrays: the element being read
    std::string key;  // objects: the key being read
    std::set<std::string> keys;
  };
  void element_begins() {
    if (!levels_.empty() && levels_.back().array) ++levels_.back().index;
  }
  std::string path() const {
    std::string out;
    for (const Level& l : levels_) {
      if (l.array) {
        out += "[" + std::to_string(l.index) + "]";
      } else {
        out += (out.empty() ? "" : ".") + l.key;
      }
    }
    return out;
  }
  std::vector<Level> levels_;
};

std::string line_and_column(const std::string& text, std::size_t byte) {
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

std::string indexed(const char* array, std::size_t i) {
  return std::string(array) + "[" + std::to_string(i) + "]";
}

// The schema of Assembly::describe, built once.
const ParamSchema<Assembly>& assembly_schema() {
  static const ParamSchema<Assembly> schema;
  return schema;
}

// The keys of register_assembly_section(). Guarded: libraries may load on any thread.
struct SectionRegistry {
  std::mutex mutex;
  std::set<std::string> keys;
};
SectionRegistry& section_registry() {
  static SectionRegistry registry;
  return registry;
}

// Moves the registered sections of `document` into `sections` and returns the rest, the
// core's. A key that is neither is refused here, with the sections in the list of known keys:
// a program that does not load the library of a section sees that it lacks one.
Json split_sections(const Json& document, const std::vector<ParamInfo>& core_keys,
                    std::map<std::string, Json>& sections) {
  SectionRegistry& registry = section_registry();
  const std::lock_guard<std::mutex> lock(registry.mutex);
  Json core = Json::object();
  for (auto it = document.begin(); it != document.end(); ++it) {
    if (registry.keys.count(it.key())) {
      sections[it.key()] = it.value();
      continue;
    }
    bool known = false;
    for (const ParamInfo& info : core_keys) known = known || info.name == it.key();
    if (!known) {
      std::string list;
      for (const ParamInfo& info : core_keys) list += (list.empty() ? "" : ", ") + info.name;
      std::string loaded;
      for (const std::string& key : registry.keys) loaded += (loaded.empty() ? "" : ", ") + key;
      throw InputError(it.key().empty() ? std::string("\"\"") : it.key(),
                       "unknown key (known: " + list + "; sections of the libraries loaded: " +
                           (loaded.empty() ? "none" : loaded) + ")");
    }
    core[it.key()] = it.value();
  }
  return core;
}

// What a file leaves out and the parser fills in: fixture names.
void complete_assembly(Assembly& a) {
  for (std::size_t i = 0; i < a.fixtures.size(); ++i) {
    if (a.fixtures[i].name.empty()) a.fixtures[i].name = "fixture" + std::to_string(i);
  }
}

}  // namespace

void check_assembly(const Assembly& a) {
  // The ranges and choices of every entry, as describe() declares them, for an Assembly
  // built in code (a parsed one has passed them already).
  const ParamSchema<Assembly>& schema = assembly_schema();
  schema.check(a);

  std::set<std::string> frame_names;
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    const FrameSpec& f = a.frames[i];
    if (!frame_names.insert(f.name).second) {
      throw InputError(indexed("frames", i) + ".name", "duplicate frame name '" + f.name + "'");
    }
    if (!f.segment.empty() && (f.segment.size() != 2 || !(f.segment[0] < f.segment[1]))) {
      throw InputError(indexed("frames", i) + ".segment", "expected [min, max] with min < max");
    }
  }
  auto frame_list = [&] {
    std::string list;
    for (const FrameSpec& f : a.frames) list += (list.empty() ? "" : ", ") + f.name;
    return list;
  };
  std::set<std::string> fixture_names;
  for (std::size_t i = 0; i < a.fixtures.size(); ++i) {
    const FixtureSpec& x = a.fixtures[i];
    const std::string path = indexed("fixtures", i);
    if (!fixture_names.insert(x.name).second) {
      throw InputError(path + ".name", "duplicate fixture name '" + x.name + "'");
    }
    if (!frame_names.count(x.frame)) {
      throw InputError(path + ".frame",
                       "unknown frame '" + x.frame + "' (frames: " + frame_list() + ")");
    }
    if (!x.constraint) continue;
    const ConstraintSpec& c = *x.constraint;
    if (c.limit && !(*c.limit >= c.preferred)) {
      std::ostringstream msg;
      msg << "expected a number >= preferred (" << c.preferred << "), got " << *c.limit;
      throw InputError(path + ".constraint.limit", msg.str());
    }
    if (c.stiffness > 0.0 && c.slack_weight > 0.0) {
      throw InputError(path + ".constraint.stiffness",
                       "give stiffness or slack_weight, not both (slack_weight is the raw weight "
                       "that stiffness is converted to)");
    }
    if (c.soft() && !(c.slack_weight > 0.0) && !(c.stiffness > 0.0)) {
      throw InputError(path + ".constraint.stiffness",
                       "a soft constraint (limit > preferred) needs a positive stiffness "
                       "(N/m or N m/rad) or slack_weight");
    }
  }
  if (!a.input.frame.empty() && !frame_names.count(a.input.frame)) {
    throw InputError("input.frame",
                     "unknown frame '" + a.input.frame + "' (frames: " + frame_list() + ")");
  }
}

void register_assembly_section(const std::string& key) {
  const ParamSchema<Assembly>& schema = assembly_schema();
  for (const ParamInfo& info : schema.infos()) {
    if (info.name == key) return;  // the core's own key stays the core's
  }
  SectionRegistry& registry = section_registry();
  const std::lock_guard<std::mutex> lock(registry.mutex);
  registry.keys.insert(key);
}

Json read_json_file(const fs::path& file) {
  const std::string name = file.string();
  std::error_code ec;
  if (!fs::exists(file, ec)) throw InputError("", "no such file").in_file(name);
  if (fs::is_directory(file, ec)) {
    throw InputError("", "is a directory, expected a JSON file").in_file(name);
  }
  if (!fs::is_regular_file(file, ec)) {  // a FIFO or a device would block or never end
    throw InputError("", "is not a regular file, expected a JSON file").in_file(name);
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError("", "cannot be read").in_file(name);
  std::string text;
  char buffer[65536];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxFileBytes) {
      throw InputError("", "larger than 64 MiB, refusing to read it").in_file(name);
    }
  }
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw InputError("", "empty file, expected a JSON document").in_file(name);
  }
  try {
    DocumentShape shape;
    Json::parser_callback_t check = [&shape](int depth, Json::parse_event_t event, Json& parsed) {
      if (depth > kMaxDepth) throw TooDeep{};
      shape.on(event, parsed);
      return true;
    };
    return Json::parse(text, check);
  } catch (const DuplicateKey& e) {
    throw InputError(e.path,
                     "this key appears twice in its object; a JSON reader keeps one of "
                     "them silently, so remove the other")
        .in_file(name);
  } catch (const TooDeep&) {
    throw InputError("", "nested deeper than " + std::to_string(kMaxDepth) + " levels")
        .in_file(name);
  } catch (const Json::parse_error& e) {
    std::string what = e.what();
    // nlohmann's text is "[json.exception.parse_error.101] parse error at line 1, column 2:
    // syntax error ..."; keep the part after the location and give our own location.
    const std::size_t colon = what.find(": ", what.find("parse error"));
    std::string detail = colon == std::string::npos ? what : what.substr(colon + 2);
    throw InputError(
        "", "invalid JSON at " + line_and_column(text, e.byte ? e.byte - 1 : 0) + ": " + detail)
        .in_file(name);
  } catch (const Json::exception& e) {
    // Not a syntax error but a value nlohmann cannot hold: a number beyond the range of a
    // double (out_of_range.406, "number overflow parsing '1e400'"). It is bad input like a
    // syntax error, so it leaves as an InputError, never as nlohmann's own exception.
    std::string what = e.what();
    const std::size_t bracket = what.find("] ");
    if (bracket != std::string::npos) what = what.substr(bracket + 2);
    throw InputError("", "invalid JSON: " + what).in_file(name);
  }
}

Assembly parse_assembly(const Json& document, const fs::path& base_dir, const std::string& label) {
  const ParamSchema<Assembly>& schema = assembly_schema();
  Assembly assembly;
  try {
    if (!document.is_object()) {
      throw InputError("", std::string("expected a JSON object (a fixture assembly), got ") +
                               document.type_name());
    }
    schema.parse(split_sections(document, schema.infos(), assembly.sections), assembly,
                 ParamContext{base_dir});
    complete_assembly(assembly);
    check_assembly(assembly);
  } catch (const InputError& e) {
    throw e.in_file(label);
  }
  assembly.base_dir = base_dir;
  assembly.file = label;
  return assembly;
}

Assembly load_assembly(const fs::path& file) {
  const Json document = read_json_file(file);
  fs::path base = file.parent_path();
  if (base.empty()) base = ".";
  Assembly assembly = parse_assembly(document, base, file.string());
  assembly.file = file;
  return assembly;
}

}  // namespace vfkit
