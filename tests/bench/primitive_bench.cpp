// One control cycle's work of each primitive plugin, through the real plugins: update() (the
// geometry: for follow_curve the warm-started closest point), objective(), and error() with
// its derivative at one dx (what the linear form needs; the nonlinear form calls error() once
// per solver iterate). The frame moves a little every iteration, as in a running loop.
//
//   build/bin/primitive_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <cmath>

#include <benchmark/benchmark.h>

#include "vfkit/plugin_registry.h"

namespace {

using vfkit::Json;

const vfkit::PluginRegistry& registry() {
  static const vfkit::PluginRegistry r;
  return r;
}

void run(benchmark::State& state, const char* plugin, const Json& params) {
  vfkit::PluginPtr<vfkit::Primitive> primitive;
  try {
    primitive = registry().create_primitive(plugin, params, {});
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  const int rows = primitive->objective_rows();
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(rows, 6), vfkit::VectorX::Zero(rows)};
  vfkit::ErrorValue value;
  vfkit::FrameState frame;
  frame.R_base = Eigen::AngleAxisd(0.3, vfkit::Vector3(1, 2, 3).normalized()).toRotationMatrix();
  vfkit::UserCommand user;
  user.dx_desired << 1e-4, 2e-4, -1e-4, 1e-3, 0, 0;
  vfkit::Vector6 dx;
  dx << 1e-4, -1e-4, 2e-4, 1e-3, 2e-3, -1e-3;
  double t = 0.0;
  for (auto _ : state) {
    t += 1e-4;
    frame.p_base = vfkit::Vector3(0.01 * std::sin(t), 0.02 * std::sin(2.0 * t), 0.001);
    if (!primitive->update(frame, user)) state.SkipWithError("update failed");
    primitive->objective(block);
    primitive->error(dx, value);
    benchmark::DoNotOptimize(value);
    benchmark::DoNotOptimize(block.target.data());
  }
}

Json polyline(int n) {
  Json points = Json::array();
  for (int k = 0; k < n; ++k) {
    const double x = -0.02 + 0.04 * k / (n - 1);
    points.push_back({x, 0.02 * std::sin(2.0 * M_PI * x / 0.015), 0.0});
  }
  return {{"polyline", {{"points", points}}}};
}

}  // namespace

BENCHMARK_CAPTURE(run, stay_on_point, "stay_on_point", Json{{"point", {0, 0, 0}}});
BENCHMARK_CAPTURE(run, maintain_direction, "maintain_direction", Json{{"direction", {0, 0, 1}}});
BENCHMARK_CAPTURE(run, move_along_line, "move_along_line",
                  Json{{"point", {0, 0, 0}}, {"direction", {1, 0, 0}}});
BENCHMARK_CAPTURE(run, rotate_around_line, "rotate_around_line", Json{{"direction", {0, 0, 1}}});
BENCHMARK_CAPTURE(run, stay_above_plane, "stay_above_plane",
                  Json{{"point", {0, 0, 0}}, {"normal", {0, 0, 1}}});
BENCHMARK_CAPTURE(run, port, "port", Json{{"port", {0, 0, 0.03}}});
BENCHMARK_CAPTURE(run, follow_input, "follow_input", Json::object());
BENCHMARK_CAPTURE(
    run, follow_curve_sinusoid, "follow_curve",
    Json{{"sinusoid",
          {{"amplitude", 0.02}, {"wavelength", 0.015}, {"start", -0.02}, {"end", 0.02}}}});
BENCHMARK_CAPTURE(run, follow_curve_polyline_1000, "follow_curve", polyline(1000));

BENCHMARK_MAIN();
