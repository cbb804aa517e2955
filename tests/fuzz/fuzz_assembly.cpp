// Fuzz target: the fixture-assembly loader, from the bytes of a file to a running controller.
//
// The bytes are written to a file and read with load_assembly(), exactly as `vfkit` reads a
// fixture file; a parsed assembly is built into a Controller with the real plugins, which then
// runs two cycles (no input, and a push). Every input must end in one of:
//  - a controller whose cycles return dq finite, dq = 0 on any status but ok, and on ok a dq
//    that satisfies the problem's bounds and rows;
//  - an InputError whose message starts with the file name, and names a JSON path whenever
//    the document is a JSON object of at most 64 levels (a syntax error, an empty file or
//    another top-level type are whole-document errors);
//  - a PluginError naming a library.
// Any other exception, a crash, a sanitizer report, a hang or a huge allocation is a finding.
// A scenario, if present, is parsed too (parse_scenario), under the same rule.

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include <vfkit/assembly.h>
#include <vfkit/controller.h>
#include <vfkit/plugin_registry.h>
#include <vfkit/sdk/errors.h>
#include <vfkit/sim/runner.h>

#include "fuzz_check.h"

namespace {

namespace fs = std::filesystem;
using vfkit::Json;

// True if the text is a JSON object nested at most 64 levels: then every error is about a
// value inside it and must say which (its JSON path).
bool is_shallow_object(const std::string& text) {
  int deepest = 0;
  const Json::parser_callback_t depth = [&](int d, Json::parse_event_t, Json&) {
    deepest = std::max(deepest, d);
    return true;
  };
  const Json j = Json::parse(text, depth, /*allow_exceptions=*/false);
  return !j.is_discarded() && j.is_object() && deepest <= 64;
}

void check_input_error(const vfkit::InputError& e, const std::string& text, bool needs_path) {
  const std::string what = e.what();
  VFKIT_FUZZ_CHECK(!e.file().empty(), "InputError without a file: %s", what.c_str());
  VFKIT_FUZZ_CHECK(what.rfind(e.file() + ": ", 0) == 0, "message does not start with the file: %s",
                   what.c_str());
  VFKIT_FUZZ_CHECK(!e.message().empty(), "InputError without a message: %s", what.c_str());
  if (needs_path) {
    VFKIT_FUZZ_CHECK(!e.path().empty() || !is_shallow_object(text),
                     "InputError without a JSON path for a JSON object: %s", what.c_str());
  }
}

void run_cycles(vfkit::Controller& controller) {
  vfkit::VectorX dq(controller.dof());
  const vfkit::VectorX q = controller.initial_configuration();
  vfkit::Vector6 push;
  push << 3.0, -2.0, 1.0, 0.1, -0.2, 0.3;
  for (const vfkit::Vector6& wrench : {vfkit::Vector6::Zero().eval(), push}) {
    dq.setConstant(42.0);
    const vfkit::CycleResult r = controller.step(q, wrench, dq);
    VFKIT_FUZZ_CHECK(dq.allFinite(), "dq is not finite (status %s)", vfkit::to_string(r.status));
    VFKIT_FUZZ_CHECK(r.reason != nullptr, "no reason");
    if (r.status != vfkit::CycleStatus::ok) {
      VFKIT_FUZZ_CHECK(dq.isZero(0.0), "status %s but dq != 0", vfkit::to_string(r.status));
      VFKIT_FUZZ_CHECK(r.reason[0] != '\0', "status %s without a reason",
                       vfkit::to_string(r.status));
      continue;
    }
    // The problem is the one the solved step satisfies; a shortened step is a fraction of it.
    VFKIT_FUZZ_CHECK(r.step_scale > 0.0 && r.step_scale <= 1.0, "step_scale %g", r.step_scale);
    const vfkit::Problem& p = controller.problem();
    const double violation = p.linear_violation(controller.solution() / r.step_scale);
    VFKIT_FUZZ_CHECK(violation <= 1e-8, "status ok but the solution violates the problem by %g",
                     violation);
    VFKIT_FUZZ_CHECK(dq == controller.solution().head(controller.dof()),
                     "dq is not the solution's dq part");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const vfkit::PluginRegistry registry;
  static const fs::path file =
      fs::temp_directory_path() / ("vfkit_fuzz_assembly_" + std::to_string(::getpid()) + ".json");
  const std::string text(reinterpret_cast<const char*>(data), size);
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
  }
  try {
    const vfkit::Assembly assembly = vfkit::load_assembly(file);
    {
      vfkit::Controller controller(assembly, registry);
      run_cycles(controller);
    }
    if (!vfkit::scenario_section(assembly).is_null()) {
      try {
        const vfkit::Scenario s = vfkit::parse_scenario(assembly);
        VFKIT_FUZZ_CHECK(s.duration > 0.0 && std::isfinite(s.duration), "scenario duration %g",
                         s.duration);
        VFKIT_FUZZ_CHECK(!s.force.knots().empty(), "a scenario without force knots");
        for (double t : {-1.0, 0.0, 0.5 * s.duration, s.duration, 1e9}) {
          VFKIT_FUZZ_CHECK(s.force.at(t).allFinite(), "force at t = %g is not finite", t);
        }
      } catch (const vfkit::InputError& e) {
        check_input_error(e, text, true);
        VFKIT_FUZZ_CHECK(e.path().rfind("scenario", 0) == 0,
                         "a scenario error whose path is not under scenario: %s", e.what());
      }
    }
  } catch (const vfkit::InputError& e) {
    check_input_error(e, text, true);
  } catch (const vfkit::PluginError& e) {
    VFKIT_FUZZ_CHECK(std::string(e.what()).find("vfkit_") != std::string::npos,
                     "PluginError that names no library: %s", e.what());
  } catch (const std::exception& e) {
    VFKIT_FUZZ_CHECK(false, "an exception that is not a vfkit error: %s", e.what());
  }
  return 0;
}
