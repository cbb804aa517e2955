#include "vfkit/sim/runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <limits>
#include <ostream>
#include <sstream>

#include "vfkit/fixture_errors.h"
#include "vfkit/sim/statistics.h"

namespace vfkit {

// Every program that loads this library reads assembly files with a simulated user.
[[maybe_unused]] const bool kScenarioRegistered = (register_assembly_section(kScenarioKey), true);

// ---------------------------------------------------------------------------------------------
// Force profiles

ForceProfile::ForceProfile(std::vector<ForceKnot> knots) : knots_(std::move(knots)) {}

Vector6 ForceProfile::at(double t) const noexcept {
  if (knots_.empty()) return Vector6::Zero();
  if (!(t > knots_.front().time)) return knots_.front().wrench;
  if (t >= knots_.back().time) return knots_.back().wrench;
  // First knot strictly after t; the one before it is at or before t.
  const auto next = std::upper_bound(knots_.begin(), knots_.end(), t,
                                     [](double v, const ForceKnot& k) { return v < k.time; });
  const ForceKnot& b = *next;
  const ForceKnot& a = *(next - 1);
  const double u = (t - a.time) / (b.time - a.time);
  return a.wrench + u * (b.wrench - a.wrench);
}

// ---------------------------------------------------------------------------------------------
// Scenario parsing

namespace {

struct KnotSpec {
  double time = 0.0;
  std::vector<double> wrench;
  static void describe(ParamSchema<KnotSpec>& s) {
    s.add("time", &KnotSpec::time,
          {.unit = "s",
           .description = "time of the knot from the start of the run",
           .min = 0.0,
           .required = true});
    s.add("wrench", &KnotSpec::wrench,
          {.unit = "N, N m",
           .description = "user's wrench [Fx, Fy, Fz, Tx, Ty, Tz] in the input frame",
           .required = true,
           .min_items = 6,
           .max_items = 6});
  }
};

struct ForceSpec {
  std::string profile;
  std::vector<double> wrench, from, to;
  double start = 0.0;
  double end = 0.0;
  std::vector<KnotSpec> points;
  std::string file;
  static void describe(ParamSchema<ForceSpec>& s) {
    const ParamSpec six{.unit = "N, N m",
                        .description = "wrench [Fx, Fy, Fz, Tx, Ty, Tz] in the input frame",
                        .min_items = 6,
                        .max_items = 6};
    s.choice("profile", &ForceSpec::profile, {"constant", "ramp", "piecewise", "samples"},
             {.description = "shape of the user's wrench over time", .required = true});
    s.add("wrench", &ForceSpec::wrench, six);
    s.add("from", &ForceSpec::from, six);
    s.add("to", &ForceSpec::to, six);
    s.add("start", &ForceSpec::start,
          {.unit = "s",
           .description = "ramp: time the ramp starts (from is held before)",
           .min = 0.0});
    s.add("end", &ForceSpec::end,
          {.unit = "s", .description = "ramp: time the ramp ends (to is held after)", .min = 0.0});
    s.list("points", &ForceSpec::points,
           {.description = "piecewise: knots {time, wrench}, times strictly increasing",
            .min_items = 1});
    s.file("file", &ForceSpec::file,
           {.description = "samples: CSV file of rows time,Fx,Fy,Fz[,Tx,Ty,Tz]"});
  }
};

struct ScenarioSpec {
  std::string description;
  double duration = 0.0;
  double tolerance = 1e-6;
  ForceSpec force;
  static void describe(ParamSchema<ScenarioSpec>& s) {
    s.add("description", &ScenarioSpec::description, {.description = "what the user does"});
    s.add("duration", &ScenarioSpec::duration,
          {.unit = "s",
           .description = "simulated time of the run",
           .min = 0.0,
           .min_exclusive = true});
    s.add("tolerance", &ScenarioSpec::tolerance,
          {.unit = "m or rad",
           .description = "excess over a hard boundary (true kinematics) still counted as "
                          "respected",
           .min = 0.0});
    s.object("force", &ScenarioSpec::force,
             {.description = "the user's wrench over time", .required = true});
  }
};

Vector6 six(const std::vector<double>& v) { return Eigen::Map<const Vector6>(v.data()); }

// The keys each profile uses; any other profile key is a mistake worth reporting.
void check_profile_keys(const Json& force, const std::string& profile) {
  static const std::vector<std::pair<std::string, std::vector<std::string>>> uses = {
      {"constant", {"wrench"}},
      {"ramp", {"from", "to", "start", "end"}},
      {"piecewise", {"points"}},
      {"samples", {"file"}},
  };
  static const std::vector<std::string> required_ramp = {"to", "end"};
  std::vector<std::string> mine;
  for (const auto& [name, keys] : uses) {
    if (name == profile) mine = keys;
  }
  for (const auto& [key, value] : force.items()) {
    if (key == "profile") continue;
    if (std::find(mine.begin(), mine.end(), key) == mine.end()) {
      throw InputError("force." + key, "not used by profile '" + profile + "'");
    }
  }
  const std::vector<std::string> required =
      profile == "ramp" ? required_ramp : std::vector<std::string>{mine.front()};
  for (const std::string& key : required) {
    if (!force.contains(key)) {
      throw InputError("force." + key, "required key is missing (profile '" + profile + "')");
    }
  }
}

bool parse_number(const std::string& text, double& value) {
  std::size_t b = text.find_first_not_of(" \t");
  std::size_t e = text.find_last_not_of(" \t");
  if (b == std::string::npos) return false;
  const std::string field = text.substr(b, e - b + 1);
  char* end = nullptr;
  value = std::strtod(field.c_str(), &end);
  return end == field.c_str() + field.size() && std::isfinite(value);
}

constexpr std::uintmax_t kMaxSampleBytes = std::uintmax_t{64} << 20;

std::vector<ForceKnot> read_samples(const std::filesystem::path& file) {
  const std::string where = "force.file";
  const std::string name = file.filename().string();
  // A device or FIFO (/dev/zero) would be read forever into one line: only regular files, and
  // at most the size the JSON reader accepts.
  std::error_code ec;
  if (std::filesystem::exists(file, ec) && !std::filesystem::is_regular_file(file, ec)) {
    throw InputError(where, "'" + file.string() + "' is not a regular file");
  }
  if (const auto size = std::filesystem::file_size(file, ec); !ec && size > kMaxSampleBytes) {
    throw InputError(where, "'" + file.string() + "' is larger than 64 MiB, refusing to read it");
  }
  std::ifstream in(file);
  if (!in) throw InputError(where, "cannot read '" + file.string() + "'");
  std::vector<ForceKnot> knots;
  std::string line;
  int number = 0;
  bool first_row = true;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t content = line.find_first_not_of(" \t");
    if (content == std::string::npos || line[content] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream row(line);
    std::string field;
    while (std::getline(row, field, ',')) fields.push_back(field);
    std::vector<double> values;
    bool numeric = true;
    for (const std::string& f : fields) {
      double v = 0.0;
      if (!parse_number(f, v)) {
        numeric = false;
        break;
      }
      values.push_back(v);
    }
    if (!numeric && first_row) {  // a header row
      first_row = false;
      continue;
    }
    first_row = false;
    if (!numeric || (values.size() != 4 && values.size() != 7)) {
      throw InputError(where, name + " line " + std::to_string(number) +
                                  ": expected 4 numbers (time, Fx, Fy, Fz) or 7 (time, Fx, Fy, "
                                  "Fz, Tx, Ty, Tz), got '" +
                                  line + "'");
    }
    ForceKnot k;
    k.time = values[0];
    for (std::size_t i = 1; i < values.size(); ++i) k.wrench[static_cast<int>(i - 1)] = values[i];
    if (k.time < 0.0) {
      throw InputError(where, name + " line " + std::to_string(number) +
                                  ": expected a non-negative time, got " + fields[0]);
    }
    if (!knots.empty() && !(k.time > knots.back().time)) {
      throw InputError(where, name + " line " + std::to_string(number) +
                                  ": times must increase strictly, got " + fields[0] + " after " +
                                  std::to_string(knots.back().time));
    }
    knots.push_back(k);
  }
  if (knots.empty()) throw InputError(where, name + ": no samples");
  return knots;
}

Scenario parse_scenario_object(const Json& j, const std::filesystem::path& base_dir,
                               double duration_override) {
  if (j.is_null()) {
    throw InputError("",
                     "no scenario: a closed-loop run needs the simulated user (duration and "
                     "force profile); see docs/experiments.md");
  }
  static const ParamSchema<ScenarioSpec> schema;
  ScenarioSpec spec = schema.read(j, ParamContext{base_dir});
  Scenario s;
  s.description = spec.description;
  s.tolerance = spec.tolerance;
  if (duration_override > 0.0) {
    s.duration = duration_override;
  } else if (!j.contains("duration")) {
    throw InputError("duration", "required key is missing (or give --duration)");
  } else {
    s.duration = spec.duration;
  }
  const ForceSpec& f = spec.force;
  s.profile = f.profile;
  check_profile_keys(j.at("force"), f.profile);
  std::vector<ForceKnot> knots;
  if (f.profile == "constant") {
    knots.push_back({0.0, six(f.wrench)});
  } else if (f.profile == "ramp") {
    const Vector6 from = f.from.empty() ? Vector6::Zero() : six(f.from);
    if (!(f.end > f.start)) {
      throw InputError("force.end", "expected a time after start (" + std::to_string(f.start) +
                                        " s), got " + std::to_string(f.end));
    }
    knots.push_back({f.start, from});
    knots.push_back({f.end, six(f.to)});
  } else if (f.profile == "piecewise") {
    for (std::size_t k = 0; k < f.points.size(); ++k) {
      if (k > 0 && !(f.points[k].time > f.points[k - 1].time)) {
        throw InputError("force.points[" + std::to_string(k) + "].time",
                         "times must increase strictly, got " + std::to_string(f.points[k].time) +
                             " after " + std::to_string(f.points[k - 1].time));
      }
      knots.push_back({f.points[k].time, six(f.points[k].wrench)});
    }
  } else {
    s.samples_file = f.file;
    knots = read_samples(s.samples_file);
  }
  s.force = ForceProfile(std::move(knots));
  return s;
}

std::string label_of(const Assembly& a) {
  return a.file.empty() ? std::string("<assembly>") : a.file.filename().string();
}

}  // namespace

const Json& scenario_section(const Assembly& assembly) noexcept {
  static const Json none;
  const auto entry = assembly.sections.find(kScenarioKey);
  return entry == assembly.sections.end() ? none : entry->second;
}

Scenario parse_scenario(const Assembly& assembly, double duration_override) {
  try {
    return parse_scenario_object(scenario_section(assembly), assembly.base_dir, duration_override);
  } catch (const InputError& e) {
    throw e.within("scenario").in_file(label_of(assembly));
  }
}

// ---------------------------------------------------------------------------------------------
// Trace

int Trace::column(std::string_view name) const {
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (columns_[i] == name) return static_cast<int>(i);
  }
  std::string known;
  for (const std::string& c : columns_) known += (known.empty() ? "" : ", ") + c;
  throw InputError("trace", "no column '" + std::string(name) + "' (columns: " + known + ")");
}

bool Trace::has_column(std::string_view name) const noexcept {
  return std::find(columns_.begin(), columns_.end(), name) != columns_.end();
}

std::vector<double> Trace::values(std::string_view name) const {
  const int c = column(name);
  std::vector<double> v(static_cast<std::size_t>(rows_));
  for (int r = 0; r < rows_; ++r) v[static_cast<std::size_t>(r)] = at(r, c);
  return v;
}

void Trace::write_csv(std::ostream& out) const {
  for (std::size_t c = 0; c < columns_.size(); ++c) out << (c ? "," : "") << columns_[c];
  out << '\n';
  const int status_col = has_column("status") ? column("status") : -1;
  char buffer[64];
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols(); ++c) {
      if (c) out << ',';
      if (c == status_col) {
        out << to_string(status(r));
        continue;
      }
      const double v = at(r, c);
      if (std::isnan(v)) {
        out << "nan";
      } else {
        std::snprintf(buffer, sizeof buffer, "%.17g", v);
        out << buffer;
      }
    }
    out << '\n';
  }
}

// ---------------------------------------------------------------------------------------------
// Runner

namespace {

constexpr int kStatusCount = 7;  // CycleStatus enumerators
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Cap on the trace (doubles): 50 million, 400 MB.
constexpr double kMaxTraceValues = 5e7;

}  // namespace

struct Runner::Impl {
  Assembly assembly;
  Scenario scenario;
  std::unique_ptr<Controller> controller;
  std::unique_ptr<FixtureErrors> evaluator;  // the true errors, on its own robot
  Trace trace;
  int cycles = 0;
  int input_frame = -1;
  VectorX q, q_next, dq;
  std::vector<double> errors;  // true errors at q (current row)
  std::vector<FixtureSummary> fixtures;
  std::vector<int> constrained;  // fixture indices with a constraint
  int joint_limit_violations = 0;
  int hard_violations = 0;
  double worst_violation = 0.0;
  int first_failure_cycle = -1;
  CycleResult first_failure;

  // Column indices.
  int c_time = 0, c_q = 0, c_wrench = 0, c_frames = 0, c_desired = 0, c_actual = 0;
  int c_objective = 0, c_fixtures = 0, c_status = 0, c_iterations = 0, c_solve = 0;
  int c_feedback = 0;
  int c_violation = 0;
  std::vector<int> fixture_col;  // first column of each fixture's block

  void layout();
  double record_errors(const VectorX& at) noexcept;
};

void Runner::Impl::layout() {
  std::vector<std::string>& cols = trace.columns_;
  const Robot& robot = controller->robot();
  c_time = 0;
  cols.push_back("time");
  c_q = static_cast<int>(cols.size());
  for (const std::string& j : robot.joint_names()) cols.push_back("q_" + j);
  c_wrench = static_cast<int>(cols.size());
  for (const char* n : {"force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z"})
    cols.push_back(n);
  c_frames = static_cast<int>(cols.size());
  for (const FrameSpec& f : assembly.frames) {
    for (const char* axis : {"_x", "_y", "_z"}) cols.push_back(f.name + axis);
  }
  c_desired = static_cast<int>(cols.size());
  for (const char* n : {"dx_desired_x", "dx_desired_y", "dx_desired_z"}) cols.push_back(n);
  c_actual = static_cast<int>(cols.size());
  for (const char* n : {"dx_actual_x", "dx_actual_y", "dx_actual_z"}) cols.push_back(n);
  c_feedback = static_cast<int>(cols.size());
  for (const char* n :
       {"feedback_fx", "feedback_fy", "feedback_fz", "feedback_tx", "feedback_ty", "feedback_tz"})
    cols.push_back(n);
  c_objective = static_cast<int>(cols.size());
  cols.push_back("objective");
  c_fixtures = static_cast<int>(cols.size());
  for (const FixtureSpec& f : assembly.fixtures) {
    fixture_col.push_back(static_cast<int>(cols.size()));
    cols.push_back(f.name + "_objective");
    cols.push_back(f.name + "_slack_cost");
    if (f.constraint) {
      cols.push_back(f.name + "_error");
      cols.push_back(f.name + "_error_linearised");
      cols.push_back(f.name + "_slack");
    }
  }
  c_status = static_cast<int>(cols.size());
  cols.push_back("status");
  c_iterations = c_status + 1;
  cols.push_back("iterations");
  c_solve = c_status + 2;
  cols.push_back("solve_time_us");
  c_violation = c_status + 3;
  cols.push_back("violation");

  std::vector<std::string> sorted = cols;
  std::sort(sorted.begin(), sorted.end());
  const auto dup = std::adjacent_find(sorted.begin(), sorted.end());
  if (dup != sorted.end()) {
    throw InputError("",
                     "two trace columns would be called '" + *dup + "': rename a frame or fixture");
  }
}

// Updates the per-fixture statistics with the true errors at `at` and returns the worst
// excess over a hard boundary there (0 if none beyond the tolerance).
double Runner::Impl::record_errors(const VectorX& at) noexcept {
  const bool ok = evaluator->evaluate(at, errors);
  const double tol = scenario.tolerance;
  double worst = ok ? 0.0 : std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < constrained.size(); ++k) {
    const std::size_t i = static_cast<std::size_t>(constrained[k]);
    FixtureSummary& s = fixtures[k];
    const double e = errors[i];
    if (std::isnan(e)) {
      worst = std::numeric_limits<double>::infinity();
      continue;
    }
    s.max_error = std::max(s.max_error, e);
    s.max_excess = std::max(s.max_excess, e - s.enforced);
    if (e > s.preferred + tol) ++s.cycles_beyond_preferred;
    if (e > s.limit + s.tolerance) ++s.cycles_beyond_limit;
    if (e > s.enforced + s.tolerance) {
      ++s.cycles_beyond_enforced;
      worst = std::max(worst, e - s.enforced);
    }
  }
  if (assembly.bounds.joint_limits) {
    const JointLimits& limits = controller->robot().joint_limits();
    double excess = 0.0;
    for (int j = 0; j < at.size(); ++j) {
      excess = std::max({excess, limits.lower[j] - at[j], at[j] - limits.upper[j]});
    }
    if (excess > tol) {
      ++joint_limit_violations;
      worst = std::max(worst, excess);
    }
  }
  if (worst > 0.0) {
    ++hard_violations;
    worst_violation = std::max(worst_violation, worst);
  }
  return worst;
}

Runner::Runner(const Assembly& assembly, const PluginRegistry& registry, double duration_override)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.assembly = assembly;
  s.scenario = parse_scenario(assembly, duration_override);
  s.controller = std::make_unique<Controller>(assembly, registry);
  try {
    s.evaluator = std::make_unique<FixtureErrors>(assembly, registry);
  } catch (const InputError& e) {
    throw e.in_file(label_of(assembly));
  }
  const double n = std::ceil(s.scenario.duration / assembly.period - 1e-9);
  s.layout();
  if (n * static_cast<double>(s.trace.columns_.size()) > kMaxTraceValues) {
    std::ostringstream msg;
    msg << "expected at most " << static_cast<long long>(kMaxTraceValues / s.trace.cols())
        << " cycles (the trace's capacity), got " << s.scenario.duration << " s at a period of "
        << assembly.period << " s = " << static_cast<long long>(n) << " cycles";
    throw InputError("scenario.duration", msg.str()).in_file(label_of(assembly));
  }
  s.cycles = std::max(1, static_cast<int>(n));
  // The trace itself is allocated by run(): a Runner built only to check an assembly
  // (`vfkit validate`) costs no trace memory.

  for (std::size_t i = 0; i < assembly.frames.size(); ++i) {
    if (assembly.frames[i].name == assembly.input.frame) s.input_frame = static_cast<int>(i);
  }
  s.errors.assign(assembly.fixtures.size(), kNaN);
  for (std::size_t i = 0; i < assembly.fixtures.size(); ++i) {
    const FixtureSpec& f = assembly.fixtures[i];
    const FixtureLayout& layout = s.evaluator->layout(static_cast<int>(i));
    if (!layout.constrained()) continue;
    s.constrained.push_back(static_cast<int>(i));
    FixtureSummary summary;
    summary.name = f.name;
    summary.primitive = f.primitive;
    summary.form = to_string(layout.form);
    summary.soft = layout.soft;
    summary.preferred = layout.preferred;
    summary.limit = layout.limit;
    summary.enforced = layout.enforced_limit.outer;
    summary.enforced_inner = layout.enforced_limit.inner;
    summary.tolerance = std::max(s.scenario.tolerance, layout.tolerance);
    if (layout.linear()) {
      summary.hyperplanes = layout.faces;
      if (layout.shape != ErrorShape::halfspace) summary.polytope = to_string(layout.fit);
    }
    s.fixtures.push_back(summary);
  }
  const int dof = s.controller->dof();
  s.q.setZero(dof);
  s.q_next.setZero(dof);
  s.dq.setZero(dof);
}

Runner::~Runner() = default;

const Scenario& Runner::scenario() const noexcept { return impl_->scenario; }
Controller& Runner::controller() noexcept { return *impl_->controller; }
int Runner::cycles() const noexcept { return impl_->cycles; }
const Trace& Runner::trace() const noexcept { return impl_->trace; }
const VectorX& Runner::configuration() const noexcept { return impl_->q; }

const Trace& Runner::run(const std::function<void(const RunProgress&)>& progress,
                         double progress_interval_s) {
  Impl& s = *impl_;
  Controller& controller = *s.controller;
  const Assembly& a = s.assembly;
  const int dof = controller.dof();
  const int cols = s.trace.cols();
  s.trace.rows_ = 0;
  // Allocates on the first run only: assign() keeps the capacity of a vector of that size.
  s.trace.data_.assign(static_cast<std::size_t>(s.cycles) * s.trace.columns_.size(), kNaN);
  s.trace.status_.assign(static_cast<std::size_t>(s.cycles), CycleStatus::invalid_input);
  for (FixtureSummary& f : s.fixtures) {
    f.max_error = -std::numeric_limits<double>::infinity();
    f.max_excess = -std::numeric_limits<double>::infinity();
    f.cycles_beyond_preferred = f.cycles_beyond_limit = f.cycles_beyond_enforced = 0;
  }
  s.hard_violations = s.joint_limit_violations = 0;
  s.worst_violation = 0.0;
  s.first_failure_cycle = -1;
  controller.reset();
  s.q = controller.initial_configuration();

  RunProgress report;
  report.cycles = s.cycles;
  using Clock = std::chrono::steady_clock;
  auto last_report = Clock::now();

  double violation = s.record_errors(s.q);
  Vector3 p_input =
      s.input_frame >= 0 ? s.evaluator->frame_state(s.input_frame).p_base : Vector3::Zero();
  const auto& reports = controller.fixture_reports();
  for (int k = 0; k < s.cycles; ++k) {
    double* row =
        s.trace.data_.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(cols);
    const double t = k * a.period;
    const Vector6 wrench = s.scenario.force.at(t);
    const CycleResult result = controller.step(s.q, wrench, s.dq);

    row[s.c_time] = t;
    for (int j = 0; j < dof; ++j) row[s.c_q + j] = s.q[j];
    for (int j = 0; j < 6; ++j) row[s.c_wrench + j] = wrench[j];
    for (std::size_t f = 0; f < a.frames.size(); ++f) {
      const Vector3& p =
          s.evaluator->frame_state(static_cast<int>(f)).p_base;  // true state at q (this row)
      for (int j = 0; j < 3; ++j) row[s.c_frames + 3 * static_cast<int>(f) + j] = p[j];
    }
    // Step 1 of the controller, for the record: the desired translation of the input frame.
    const Vector6& dx_desired = controller.user_command().dx_desired;
    for (int j = 0; j < 3; ++j) row[s.c_desired + j] = dx_desired[j];
    const bool ok = result.status == CycleStatus::ok;
    for (int j = 0; j < 6; ++j) row[s.c_feedback + j] = result.feedback_wrench[j];
    row[s.c_objective] = ok ? result.objective : kNaN;
    for (std::size_t i = 0; i < a.fixtures.size(); ++i) {
      int c = s.fixture_col[i];
      const FixtureReport& r = reports[i];
      row[c++] = ok ? r.objective : kNaN;
      row[c++] = ok ? r.slack_cost : kNaN;
      if (a.fixtures[i].constraint) {
        row[c++] = s.errors[i];
        row[c++] = ok ? r.error_after : kNaN;
        row[c++] = ok ? r.slack : kNaN;
      }
    }
    s.trace.status_[static_cast<std::size_t>(k)] = result.status;
    row[s.c_status] = static_cast<double>(static_cast<int>(result.status));
    row[s.c_iterations] = result.solve.iterations;
    row[s.c_solve] = result.solve.solve_time_us;
    row[s.c_violation] = violation;

    // Integrate exactly, then measure the truth at the new configuration.
    s.q_next = s.q + s.dq;
    s.q = s.q_next;
    violation = s.record_errors(s.q);
    if (s.input_frame >= 0) {
      const Vector3& p = s.evaluator->frame_state(s.input_frame).p_base;
      for (int j = 0; j < 3; ++j) row[s.c_actual + j] = p[j] - p_input[j];
      p_input = p;
    }
    s.trace.rows_ = k + 1;

    report.worst_solve_us = std::max(report.worst_solve_us, result.solve.solve_time_us);
    if (!ok) ++report.failures;
    if (!ok && s.first_failure_cycle < 0) {
      s.first_failure_cycle = k;
      s.first_failure = result;
    }
    if (progress && (k & 63) == 63) {
      const auto now = Clock::now();
      if (std::chrono::duration<double>(now - last_report).count() >= progress_interval_s) {
        last_report = now;
        report.cycle = k + 1;
        report.time = (k + 1) * a.period;
        progress(report);
      }
    }
  }
  if (progress) {
    report.cycle = s.cycles;
    report.time = s.cycles * a.period;
    progress(report);
  }
  return s.trace;
}

RunSummary Runner::summary() const {
  const Impl& s = *impl_;
  RunSummary r;
  r.cycles = s.trace.rows_;
  r.simulated_time = r.cycles * s.assembly.period;
  r.status_counts.assign(kStatusCount, 0);
  std::vector<double> times;
  times.reserve(static_cast<std::size_t>(r.cycles));
  double sum = 0.0;
  for (int k = 0; k < r.cycles; ++k) {
    const CycleStatus st = s.trace.status(k);
    ++r.status_counts[static_cast<std::size_t>(st)];
    if (st != CycleStatus::ok) ++r.failures;
    const double t = s.trace.at(k, s.c_solve);
    times.push_back(t);
    sum += t;
    r.max_iterations = std::max(r.max_iterations, static_cast<int>(s.trace.at(k, s.c_iterations)));
  }
  if (!times.empty()) {
    std::sort(times.begin(), times.end());
    auto quantile = [&](double p) { return quantile_of_sorted(times, p); };
    r.solve_time_median_us = quantile(0.5);
    r.solve_time_p99_us = quantile(0.99);
    r.solve_time_max_us = times.back();
    r.solve_time_mean_us = sum / static_cast<double>(times.size());
  }
  r.hard_violations = s.hard_violations;
  r.worst_violation = s.worst_violation;
  r.joint_limit_violations = s.joint_limit_violations;
  r.fixtures = s.fixtures;
  r.first_failure_cycle = s.first_failure_cycle;
  if (s.first_failure_cycle >= 0) {
    r.first_failure_status = s.first_failure.status;
    r.first_failure_reason = s.first_failure.reason;
    r.first_failure_violation = s.first_failure.violation;
    const int c = s.first_failure.culprit;
    if (c >= 0 && c < static_cast<int>(s.assembly.fixtures.size())) {
      r.first_failure_culprit = s.assembly.fixtures[static_cast<std::size_t>(c)].name;
    }
  }
  return r;
}

Json RunSummary::to_json() const {
  Json status = Json::object();
  for (int k = 0; k < kStatusCount; ++k) {
    const int n = status_counts.empty() ? 0 : status_counts[static_cast<std::size_t>(k)];
    if (n > 0) status[to_string(static_cast<CycleStatus>(k))] = n;
  }
  Json fx = Json::array();
  for (const FixtureSummary& f : fixtures) {
    Json regions = {{"preferred", f.preferred},
                    {"limit", f.limit},
                    {"enforced", f.enforced},
                    {"enforced_inner", f.enforced_inner}};
    fx.push_back({{"name", f.name},
                  {"primitive", f.primitive},
                  {"form", f.form},
                  {"hyperplanes", f.hyperplanes},
                  {"polytope", f.polytope},
                  {"tolerance", f.tolerance},
                  {"soft", f.soft},
                  {"regions", regions},
                  {"max_error", f.max_error},
                  {"max_excess", f.max_excess},
                  {"cycles_beyond_preferred", f.cycles_beyond_preferred},
                  {"cycles_beyond_limit", f.cycles_beyond_limit},
                  {"cycles_beyond_enforced", f.cycles_beyond_enforced}});
  }
  Json first_failure = nullptr;
  if (first_failure_cycle >= 0) {
    first_failure = {
        {"cycle", first_failure_cycle},
        {"status", to_string(first_failure_status)},
        {"reason", first_failure_reason},
        {"culprit", first_failure_culprit.empty() ? Json(nullptr) : Json(first_failure_culprit)},
        {"violation", first_failure_violation}};
  }
  return {{"cycles", cycles},
          {"simulated_time_s", simulated_time},
          {"failures", failures},
          {"status", status},
          {"first_failure", first_failure},
          {"hard_violations", hard_violations},
          {"worst_violation", worst_violation},
          {"joint_limit_violations", joint_limit_violations},
          {"solve_time_us",
           {{"median", solve_time_median_us},
            {"p99", solve_time_p99_us},
            {"max", solve_time_max_us},
            {"mean", solve_time_mean_us}}},
          {"max_iterations", max_iterations},
          {"fixtures", fx}};
}

}  // namespace vfkit
