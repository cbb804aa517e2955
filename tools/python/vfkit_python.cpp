// The `vfkit` Python module: load fixture assemblies, inspect plugins, run cycles and closed
// loops with numpy arrays, benchmark solvers. docs/python.md documents the API.

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <vfkit/assembly.h>
#include <vfkit/controller.h>
#include <vfkit/plugin_registry.h>
#include <vfkit/sdk/errors.h>
#include <vfkit/sdk/plugin.h>
#include <vfkit/sim/runner.h>
#include <vfkit/sim/statistics.h>

namespace py = pybind11;

namespace vfkit::python {
namespace {

// JSON crosses the boundary through Python's json module: exact for every JSON value and
// independent of nlohmann's and pybind11's type details.
Json to_json(const py::handle& object) {
  const std::string text = py::module_::import("json").attr("dumps")(object).cast<std::string>();
  return Json::parse(text);
}

py::object from_json(const Json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

/// A registry shared by the objects built from it (plugin objects keep their library alive by
/// themselves; the registry is kept for find()).
using RegistryPtr = std::shared_ptr<PluginRegistry>;

RegistryPtr make_registry(const std::optional<std::vector<std::filesystem::path>>& path) {
  return path ? std::make_shared<PluginRegistry>(*path) : std::make_shared<PluginRegistry>();
}

Assembly load(const py::object& source, const std::filesystem::path& base_dir,
              const std::string& label) {
  if (py::isinstance<py::dict>(source)) {
    return parse_assembly(to_json(source), base_dir, label);
  }
  return load_assembly(source.cast<std::filesystem::path>());
}

/// A controller with the registry it was built from.
struct PyController {
  RegistryPtr registry;
  std::unique_ptr<Controller> controller;
  bool stepped = false;

  PyController(const Assembly& assembly, RegistryPtr r)
      : registry(std::move(r)), controller(std::make_unique<Controller>(assembly, *registry)) {}

  void require_step() const {
    if (!stepped) throw InputError("", "no cycle has run yet: call step() first");
  }
};

VectorX checked_q(const PyController& c, const std::optional<VectorX>& q) {
  if (!q) return c.controller->initial_configuration();
  if (q->size() != c.controller->dof()) {
    throw InputError("q", "expected " + std::to_string(c.controller->dof()) + " values, got " +
                              std::to_string(q->size()));
  }
  return *q;
}

Vector6 checked_wrench(const std::optional<VectorX>& wrench) {
  if (!wrench) return Vector6::Zero();
  if (wrench->size() != 6) {
    throw InputError("wrench", "expected 6 values [fx, fy, fz, tx, ty, tz], got " +
                                   std::to_string(wrench->size()));
  }
  return *wrench;
}

py::list fixture_reports(const Controller& c) {
  py::list out;
  const auto& reports = c.fixture_reports();
  for (std::size_t i = 0; i < reports.size(); ++i) {
    const FixtureReport& r = reports[i];
    py::dict d;
    d["name"] = c.assembly().fixtures[i].name;
    d["nominal_error"] = r.nominal_error;
    d["error_after"] = r.error_after;
    d["constraint"] = r.constraint;
    d["slack"] = r.slack;
    d["objective"] = r.objective;
    d["slack_cost"] = r.slack_cost;
    d["stiffness"] = r.stiffness;
    d["spring_force"] = r.spring_force;
    d["feedback_wrench"] = VectorX(r.feedback_wrench);
    out.append(d);
  }
  return out;
}

// The dict of one cycle: the same keys and values as `vfkit step`'s JSON.
py::dict step(PyController& self, const std::optional<VectorX>& q_in,
              const std::optional<VectorX>& wrench_in) {
  Controller& c = *self.controller;
  const VectorX q = checked_q(self, q_in);
  const Vector6 wrench = checked_wrench(wrench_in);
  VectorX dq(c.dof());
  const CycleResult result = c.step(q, wrench, dq);
  self.stepped = true;
  const Problem& problem = c.problem();
  py::dict out;
  out["status"] = to_string(result.status);
  out["reason"] = std::string(result.reason);
  out["culprit"] = result.culprit >= 0
                       ? py::object(py::str(
                             c.assembly().fixtures[static_cast<std::size_t>(result.culprit)].name))
                       : py::object(py::none());
  out["q"] = q;
  out["dq"] = dq;
  out["slack"] = VectorX(c.solution().tail(problem.shape.n_slack));
  out["objective"] = result.objective;
  out["violation"] = result.violation;
  out["feedback_wrench"] = VectorX(result.feedback_wrench);
  out["solve_time_us"] = result.solve.solve_time_us;
  py::dict solver;
  solver["status"] = to_string(result.solve.status);
  solver["reason"] =
      result.solve.reason ? py::object(py::str(result.solve.reason)) : py::object(py::none());
  solver["iterations"] = result.solve.iterations;
  solver["kkt_residual"] = result.solve.kkt_residual;
  out["solver"] = solver;
  py::dict shape;
  shape["variables"] = problem.shape.n();
  shape["slacks"] = problem.shape.n_slack;
  shape["linear_rows"] = problem.shape.m_linear;
  shape["nonlinear_constraints"] = problem.shape.m_nonlinear;
  out["problem"] = shape;
  out["fixtures"] = fixture_reports(c);
  return out;
}

// Closed loop: q_{k+1} = q_k + dq_k under a constant wrench, for `cycles` cycles.
py::dict run(PyController& self, int cycles, const std::optional<VectorX>& wrench_in,
             const std::optional<VectorX>& q_in, bool stop_on_failure) {
  if (cycles < 1) throw InputError("cycles", "expected >= 1, got " + std::to_string(cycles));
  Controller& c = *self.controller;
  const int dof = c.dof();
  const int n_fix = static_cast<int>(c.assembly().fixtures.size());
  const int n_frames = static_cast<int>(c.assembly().frames.size());
  VectorX q = checked_q(self, q_in);
  const Vector6 wrench = checked_wrench(wrench_in);
  const auto n = static_cast<py::ssize_t>(cycles);
  py::array_t<double> t({n}), qs({n + 1, py::ssize_t{dof}}), dqs({n, py::ssize_t{dof}});
  py::array_t<double> objective({n}), solve_us({n});
  py::array_t<double> nominal({n, py::ssize_t{n_fix}}), after({n, py::ssize_t{n_fix}});
  py::array_t<double> constraint({n, py::ssize_t{n_fix}}), slack({n, py::ssize_t{n_fix}});
  py::array_t<double> frames({n, py::ssize_t{n_frames}, py::ssize_t{3}});
  py::array_t<bool> ok({n});
  py::list status;
  auto T = t.mutable_unchecked<1>();
  auto Q = qs.mutable_unchecked<2>();
  auto DQ = dqs.mutable_unchecked<2>();
  auto OBJ = objective.mutable_unchecked<1>();
  auto US = solve_us.mutable_unchecked<1>();
  auto NOM = nominal.mutable_unchecked<2>();
  auto AFT = after.mutable_unchecked<2>();
  auto CON = constraint.mutable_unchecked<2>();
  auto SL = slack.mutable_unchecked<2>();
  auto FR = frames.mutable_unchecked<3>();
  auto OK = ok.mutable_unchecked<1>();
  VectorX dq(dof);
  py::ssize_t done = 0;
  for (py::ssize_t k = 0; k < n; ++k) {
    for (int j = 0; j < dof; ++j) Q(k, j) = q[j];
    const CycleResult r = c.step(q, wrench, dq);
    self.stepped = true;
    T(k) = static_cast<double>(k) * c.assembly().period;
    for (int j = 0; j < dof; ++j) DQ(k, j) = dq[j];
    OBJ(k) = r.objective;
    US(k) = r.solve.solve_time_us;
    OK(k) = r.status == CycleStatus::ok;
    status.append(to_string(r.status));
    for (int i = 0; i < n_fix; ++i) {
      const FixtureReport& f = c.fixture_reports()[static_cast<std::size_t>(i)];
      NOM(k, i) = f.nominal_error;
      AFT(k, i) = f.error_after;
      CON(k, i) = f.constraint;
      SL(k, i) = f.slack;
    }
    for (int i = 0; i < n_frames; ++i) {
      const Vector3& p = c.frame_state(i).p_base;
      for (int d = 0; d < 3; ++d) FR(k, i, d) = p[d];
    }
    q += dq;
    done = k + 1;
    if (stop_on_failure && r.status != CycleStatus::ok) break;
  }
  for (int j = 0; j < dof; ++j) Q(done, j) = q[j];
  py::dict out;
  auto head = [&](py::array a) { return done == n ? a : py::array(a[py::slice(0, done, 1)]); };
  out["t"] = head(t);
  out["q"] = py::array(qs[py::slice(0, done + 1, 1)]);
  out["dq"] = head(dqs);
  out["objective"] = head(objective);
  out["solve_time_us"] = head(solve_us);
  out["ok"] = head(ok);
  out["status"] = status;
  out["nominal_error"] = head(nominal);
  out["error_after"] = head(after);
  out["constraint"] = head(constraint);
  out["slack"] = head(slack);
  out["frame_position"] = head(frames);
  py::list fixture_names, frame_names;
  for (const auto& f : c.assembly().fixtures) fixture_names.append(f.name);
  for (const auto& f : c.assembly().frames) frame_names.append(f.name);
  out["fixtures"] = fixture_names;
  out["frames"] = frame_names;
  out["period"] = c.assembly().period;
  return out;
}

// Times `solves` solves of the controller's problem at (q, wrench) with each solver.
py::dict benchmark(PyController& self, const std::optional<std::vector<std::string>>& names_in,
                   int solves, const std::optional<VectorX>& q_in,
                   const std::optional<VectorX>& wrench_in, bool warm_start) {
  if (solves < 1) throw InputError("solves", "expected >= 1, got " + std::to_string(solves));
  step(self, q_in, wrench_in);
  const Controller& c = *self.controller;
  const Problem& problem = c.problem();
  const VectorX reference = c.solution();
  std::vector<std::string> names;
  if (names_in) {
    names = *names_in;
  } else {
    for (const PluginInfo& info : self.registry->plugins()) {
      if (info.kind == PluginKind::solver) names.push_back(info.name);
    }
  }
  py::dict out;
  for (const std::string& name : names) {
    py::dict entry;
    auto solver = self.registry->create_solver(name, Json::object(), {});
    try {
      solver->configure(problem.shape);
    } catch (const InputError& e) {
      entry["error"] = std::string(e.what());
      out[py::str(name)] = entry;
      continue;
    }
    std::vector<double> times(static_cast<std::size_t>(solves));
    VectorX x = VectorX::Zero(problem.shape.n());
    SolveInfo info;
    for (int k = 0; k < solves; ++k) {
      if (!warm_start) {
        x.setZero();
        solver->reset();
      }
      const auto start = std::chrono::steady_clock::now();
      info = solver->solve(problem, x);
      const auto stop = std::chrono::steady_clock::now();
      times[static_cast<std::size_t>(k)] =
          std::chrono::duration<double, std::micro>(stop - start).count();
    }
    std::vector<double> sorted = times;
    std::sort(sorted.begin(), sorted.end());
    auto quantile = [&](double p) { return quantile_of_sorted(sorted, p); };
    double sum = 0.0;
    for (double v : times) sum += v;
    entry["status"] = to_string(info.status);
    entry["reason"] = info.reason ? py::object(py::str(info.reason)) : py::object(py::none());
    entry["iterations"] = info.iterations;
    entry["objective"] = info.objective;
    entry["kkt_residual"] = info.kkt_residual;
    entry["mean_us"] = sum / static_cast<double>(solves);
    entry["median_us"] = quantile(0.5);
    entry["p99_us"] = quantile(0.99);
    entry["min_us"] = sorted.front();
    entry["max_us"] = sorted.back();
    entry["times_us"] = py::array_t<double>(static_cast<py::ssize_t>(times.size()), times.data());
    entry["x"] = x;
    entry["max_diff_from_controller"] = (x - reference).lpNorm<Eigen::Infinity>();
    out[py::str(name)] = entry;
  }
  return out;
}

// `vfkit run`: the assembly's scenario through vfkit::Runner; every trace column as a numpy
// array, the statuses, and the summary (the same object as `vfkit run --json`'s summary).
py::dict run_scenario(const Assembly& assembly, const RegistryPtr& registry, double duration) {
  Runner runner(assembly, *registry, duration);
  const Trace& trace = runner.run();
  py::dict columns;
  for (const std::string& name : trace.columns()) {
    const std::vector<double> v = trace.values(name);
    columns[py::str(name)] = py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
  }
  py::list status;
  for (int k = 0; k < trace.rows(); ++k) status.append(to_string(trace.status(k)));
  py::dict out;
  out["trace"] = columns;
  out["status"] = status;
  out["summary"] = from_json(runner.summary().to_json());
  out["q"] = VectorX(runner.configuration());
  return out;
}

py::list plugin_list(const PluginRegistry& registry) {
  py::list out;
  for (const PluginInfo& info : registry.plugins()) out.append(from_json(info.to_json()));
  return out;
}

// The descriptors of the plugins an assembly uses, with the parameters it gives each.
py::list assembly_plugins(const Assembly& a, const PluginRegistry& registry) {
  py::list out;
  auto add = [&](PluginKind kind, const std::string& name, const std::string& role,
                 const Json& params) {
    py::dict d = from_json(registry.find(kind, name).to_json());
    d["role"] = role;
    d["given"] = from_json(params);
    out.append(d);
  };
  add(PluginKind::robot, a.robot.plugin, "robot", a.robot.params);
  for (const FixtureSpec& f : a.fixtures) {
    add(PluginKind::primitive, f.primitive, "fixture " + f.name, f.params);
  }
  add(PluginKind::solver, a.solver.plugin, "solver", a.solver.params);
  return out;
}

}  // namespace
}  // namespace vfkit::python

PYBIND11_MODULE(vfkit, m) {
  using namespace vfkit;
  using namespace vfkit::python;
  namespace fs = std::filesystem;
  // Every array the module returns is a numpy array: without numpy the import fails here,
  // naming the interpreter, rather than at the first call that returns one.
  try {
    py::module_::import("numpy");
  } catch (py::error_already_set& e) {
    const std::string executable = py::str(py::module_::import("sys").attr("executable"));
    throw py::import_error("vfkit needs numpy, which " + executable + " cannot import (" +
                           std::string(e.what()) +
                           "); on Debian: apt install python3-numpy, and use /usr/bin/python3 "
                           "or build the module for this interpreter with "
                           "-DPython3_EXECUTABLE=" +
                           executable);
  }
  m.doc() = "vfkit: virtual fixtures for surgical assistant robots (docs/python.md)";
  m.attr("__version__") = VFKIT_VERSION;
  m.attr("ABI_VERSION") = kAbiVersion;

  // InputError is a ValueError (bad values in a file or an argument); PluginError a
  // RuntimeError. The messages are the C++ ones, path-qualified.
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<PluginError>(m, "PluginError", PyExc_RuntimeError);

  py::class_<PluginRegistry, RegistryPtr>(m, "PluginRegistry",
                                          "The plugins found on a search path.")
      .def(py::init(&make_registry), py::arg("search_path") = py::none(),
           "Indexes `search_path` (a list of absolute folders), or by default the installed "
           "plugins then VFKIT_PLUGIN_PATH, by file name: a library is opened only when its "
           "plugin is used or everything is listed.")
      .def("plugins", &plugin_list, "Every plugin found: a list of descriptor dicts.")
      .def_property_readonly(
          "problems", &PluginRegistry::problems,
          "Folders and libraries refused, each with the reason (opens every library).")
      .def_property_readonly("search_path", &PluginRegistry::search_path)
      .def(
          "find",
          [](const PluginRegistry& r, const std::string& kind, const std::string& name) {
            PluginKind k = PluginKind::primitive;
            if (kind == "robot") {
              k = PluginKind::robot;
            } else if (kind == "solver") {
              k = PluginKind::solver;
            } else if (kind != "primitive") {
              throw InputError("kind", "expected robot, primitive or solver, got '" + kind + "'");
            }
            return from_json(r.find(k, name).to_json());
          },
          py::arg("kind"), py::arg("name"), "The descriptor dict of one plugin.");

  py::class_<Assembly>(m, "Assembly", "A parsed, checked fixture assembly.")
      .def_readonly("name", &Assembly::name)
      .def_readonly("description", &Assembly::description)
      .def_readonly("period", &Assembly::period)
      .def_property_readonly("file", [](const Assembly& a) { return a.file.string(); })
      .def_property_readonly("robot", [](const Assembly& a) { return a.robot.plugin; })
      .def_property_readonly("solver", [](const Assembly& a) { return a.solver.plugin; })
      .def_property_readonly("fixtures",
                             [](const Assembly& a) {
                               py::list out;
                               for (const FixtureSpec& f : a.fixtures) {
                                 py::dict d;
                                 d["name"] = f.name;
                                 d["primitive"] = f.primitive;
                                 d["frame"] = f.frame;
                                 d["weight"] = f.weight;
                                 d["params"] = from_json(f.params);
                                 d["constraint"] =
                                     f.constraint ? to_string(f.constraint->form) : "";
                                 out.append(d);
                               }
                               return out;
                             })
      .def_property_readonly("frames",
                             [](const Assembly& a) {
                               py::list out;
                               for (const FrameSpec& f : a.frames) out.append(f.name);
                               return out;
                             })
      .def_property_readonly("scenario",
                             [](const Assembly& a) { return from_json(scenario_section(a)); })
      .def(
          "plugins",
          [](const Assembly& a, const RegistryPtr& r) -> py::list {
            if (r) return assembly_plugins(a, *r);
            const PluginRegistry registry;
            return assembly_plugins(a, registry);
          },
          py::arg("registry") = nullptr,
          "The descriptors of the robot, primitives and solver this assembly uses, each with "
          "its role and the parameters the file gives it.");

  m.def(
      "load_assembly",
      [](const py::object& source, const fs::path& base_dir, const std::string& label) {
        return load(source, base_dir, label);
      },
      py::arg("source"), py::arg("base_dir") = fs::path("."), py::arg("label") = "<dict>",
      "Reads a fixture assembly from a file path, or checks one given as a dict (relative "
      "paths resolve against base_dir; messages name it `label`). Raises InputError.");

  m.def(
      "run_scenario",
      [](const py::object& source, const RegistryPtr& registry, double duration) {
        const Assembly a = py::isinstance<Assembly>(source) ? source.cast<Assembly>()
                                                            : load(source, fs::path("."), "<dict>");
        return run_scenario(a, registry ? registry : make_registry({}), duration);
      },
      py::arg("assembly"), py::arg("registry") = nullptr, py::arg("duration") = 0.0,
      "Runs the assembly's `scenario` (the simulated user of `vfkit run`; duration > 0 "
      "overrides its duration). Returns {trace: {column: numpy array}, status: [...], "
      "summary: {...}, q: final configuration}. Raises InputError.");

  py::class_<PyController>(m, "Controller",
                           "The controller of one fixture assembly (Steps 1-4 of the paper).")
      .def(py::init([](const py::object& source, const RegistryPtr& registry) {
             const Assembly a = py::isinstance<Assembly>(source)
                                    ? source.cast<Assembly>()
                                    : load(source, fs::path("."), "<dict>");
             return std::make_unique<PyController>(a, registry ? registry : make_registry({}));
           }),
           py::arg("assembly"), py::arg("registry") = nullptr,
           "Builds the controller of an Assembly, a file path or a dict. Raises InputError.")
      .def_property_readonly("dof", [](const PyController& c) { return c.controller->dof(); })
      .def_property_readonly(
          "initial_configuration",
          [](const PyController& c) { return VectorX(c.controller->initial_configuration()); })
      .def_property_readonly("assembly",
                             [](const PyController& c) { return c.controller->assembly(); })
      .def_property_readonly("registry", [](const PyController& c) { return c.registry; })
      .def_property_readonly(
          "joint_names", [](const PyController& c) { return c.controller->robot().joint_names(); })
      .def(
          "plugins",
          [](const PyController& c) {
            return assembly_plugins(c.controller->assembly(), *c.registry);
          },
          "The descriptors of the plugins this controller uses.")
      .def("step", &step, py::arg("q") = py::none(), py::arg("wrench") = py::none(),
           "One cycle at q (default: the initial configuration) with the user's wrench "
           "[F; T] in the input frame (default zero). Returns a dict with the keys of "
           "`vfkit step`: status, reason, culprit, q, dq, slack, objective, solver, problem, "
           "fixtures.")
      .def("run", &run, py::arg("cycles"), py::arg("wrench") = py::none(),
           py::arg("q") = py::none(), py::arg("stop_on_failure") = false,
           "Closed loop q += dq for `cycles` cycles under a constant wrench. Returns a dict "
           "of numpy arrays: t, q (cycles+1 x dof), dq, objective, solve_time_us, ok, "
           "nominal_error / error_after / constraint / slack (cycles x fixtures), "
           "frame_position (cycles x frames x 3), plus status, fixtures, frames, period.")
      .def("benchmark", &benchmark, py::arg("solvers") = py::none(), py::arg("solves") = 1000,
           py::arg("q") = py::none(), py::arg("wrench") = py::none(), py::arg("warm_start") = false,
           "Times `solves` solves of this controller's problem at (q, wrench) with each solver "
           "(default: every solver plugin). Returns {name: {status, mean_us, median_us, p99_us, "
           "min_us, max_us, times_us, iterations, objective, x, max_diff_from_controller}} or "
           "{name: {error}} for a solver that cannot take the problem.")
      .def(
          "reset", [](PyController& c) { c.controller->reset(); }, "Forgets the warm start.")
      .def(
          "problem",
          [](const PyController& c) {
            c.require_step();
            const Problem& p = c.controller->problem();
            py::dict d;
            d["H"] = p.H;
            d["g"] = p.g;
            d["A"] = p.A;
            d["lbA"] = p.lbA;
            d["ubA"] = p.ubA;
            d["lb"] = p.lb;
            d["ub"] = p.ub;
            d["n_dq"] = p.shape.n_dq;
            d["n_slack"] = p.shape.n_slack;
            d["m_nonlinear"] = p.shape.m_nonlinear;
            return d;
          },
          "The last cycle's problem (4) as numpy arrays.");
}
