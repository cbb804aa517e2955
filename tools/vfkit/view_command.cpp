// vfkit view: the robot, its fixtures and a run in 3D, in a browser (tools/view).

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <thread>

#include <vfkit/controller.h>
#include <vfkit/sdk/errors.h>

#include "../view/http_server.h"
#include "../view/page.h"
#include "../view/scene.h"
#include "cli.h"

namespace vfkit::cli {
namespace {

namespace fs = std::filesystem;

std::atomic<bool> stop_requested{false};

extern "C" void request_stop(int) { stop_requested.store(true); }

void write_file(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw InputError("", "cannot write the file").in_file(file.string());
}

int run(const Args& args) {
  if (args.positional.empty() || args.positional.size() > 2) {
    usage_error("view", "expected FIXTURE.json and at most one RUN_DIR");
  }
  PluginRegistry registry;
  const Assembly assembly = load_assembly(args.positional[0]);
  {
    // What `vfkit validate` checks: a file that views is one that runs.
    Controller controller(assembly, registry);
    controller.check_initial_configuration();
  }
  std::optional<fs::path> run_dir;
  if (args.positional.size() == 2) {
    run_dir = args.positional[1];
    std::error_code ec;
    if (!fs::is_regular_file(*run_dir / "trace.csv", ec)) {
      throw InputError("", "no trace.csv (expected the output folder of `vfkit run`)")
          .in_file(run_dir->string());
    }
  }
  view::SceneOptions options;
  if (const auto samples = args.value("samples")) {
    const std::vector<double> n = parse_numbers("--samples", *samples, 1);
    if (!(n[0] >= 1 && n[0] <= 100000)) {
      throw InputError("--samples", "expected a count in [1, 100000]");
    }
    options.max_samples = static_cast<int>(n[0]);
  }
  const Json scene = view::build_scene(assembly, registry, run_dir, options);

  bool wrote = false;
  if (const auto file = args.value("scene")) {
    write_file(*file, scene.dump());
    std::cout << "vfkit view: wrote " << *file << "\n";
    wrote = true;
  }
  if (const auto file = args.value("export")) {
    write_file(*file, view::standalone_html(scene));
    std::cout << "vfkit view: wrote " << *file << " (one self-contained page)\n";
    wrote = true;
  }
  if (wrote) return kExitOk;

  const std::string address = args.value("bind").value_or("127.0.0.1");
  int port = 8765;
  if (const auto p = args.value("port")) {
    const std::vector<double> n = parse_numbers("--port", *p, 1);
    if (!(n[0] >= 0 && n[0] <= 65535) || n[0] != static_cast<int>(n[0])) {
      throw InputError("--port", "expected a port in [0, 65535]");
    }
    port = static_cast<int>(n[0]);
  }
  std::optional<double> duration;
  if (const auto d = args.value("duration")) {
    duration = parse_numbers("--duration", *d, 1)[0];
    if (!(*duration > 0)) throw InputError("--duration", "expected a positive number of seconds");
  }
  std::unique_ptr<view::HttpServer> server;
  try {
    server =
        std::make_unique<view::HttpServer>(address, static_cast<std::uint16_t>(port), scene.dump());
  } catch (const std::runtime_error& e) {
    std::cerr << "vfkit view: " << e.what() << "\n";
    return kExitFailure;
  }
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  std::cout << "vfkit view: http://" << address << ":" << server->port() << "/ ("
            << scene["samples"].size() << " cycles drawn; Ctrl-C to stop)" << std::endl;
  std::thread timer;
  if (duration) {
    timer = std::thread([d = *duration] {
      const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(d);
      while (!stop_requested.load() && std::chrono::steady_clock::now() < end) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      stop_requested.store(true);
    });
  }
  server->run(stop_requested);
  if (timer.joinable()) timer.join();
  return kExitOk;
}

const bool registered = register_command({
    "view",
    "show the robot, its fixtures and a run in 3D, in a browser (three.js)",
    "usage: vfkit view FIXTURE.json [RUN_DIR] [--port P] [--bind ADDR] [--duration S]\n"
    "                  [--export FILE.html] [--scene FILE.json] [--samples N]\n\n"
    "Serves a page on http://127.0.0.1:P/ (default 8765; 0 picks a free port, printed) that\n"
    "draws, in 3D, the robot (segments between its link origins), the task frames and every\n"
    "fixture's preferred (green), limit (red) and enforced (orange wireframe: the actual\n"
    "polygon or polyhedron of the linear form) regions, placed by the fixture's linearisation\n"
    "at each drawn cycle, and the locus of each fixture's target (the curve, the port, the\n"
    "plane). With RUN_DIR (`vfkit run --out RUN_DIR`), the frames' trajectories (red where a\n"
    "cycle failed) and a timeline of N cycles (--samples, default 400) to scrub and play,\n"
    "with each fixture's error and slack. Drag to orbit, scroll to zoom. The page and\n"
    "three.js are inside the program: nothing is fetched from the network.\n"
    "  --export FILE.html  write one self-contained HTML file instead of serving\n"
    "  --scene FILE.json   write the scene document instead of serving (tools/view/scene.h)\n"
    "  --bind ADDR         listen on ADDR (default 127.0.0.1, this machine only)\n"
    "  --duration S        stop after S seconds (default: at Ctrl-C)\n"
    "Exit status: 0, 2 bad input, 1 the port cannot be bound.\n\n"
    "example: vfkit run configs/port_and_path.json --out build/demo\n"
    "         vfkit view configs/port_and_path.json build/demo\n",
    {"port", "bind", "duration", "export", "scene", "samples"},
    {},
    &run,
});

}  // namespace
}  // namespace vfkit::cli
